#include "analyse/continuation.h"

#include "io/check.h"
#include "io/error.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shimmy::analyse {
namespace {

/// [jac; t^T] as one square sparse matrix, written column by column into the compressed
/// storage: the new row is the last, so it ends each column of `jac` (whose row indices are
/// ascending, as every Jacobian the problems build). Through triplets, the sort took a
/// twentieth of a Hopf curve's time.
SparseMatrix bordered_with_row(const SparseMatrix& jac, const Vector& t) {
  const int m = static_cast<int>(jac.rows());
  const int k = static_cast<int>(jac.cols());
  SparseMatrix a(m + 1, k);
  a.resizeNonZeros(static_cast<Eigen::Index>(jac.nonZeros()) + k);
  int* outer = a.outerIndexPtr();
  int* inner = a.innerIndexPtr();
  double* value = a.valuePtr();
  int q = 0;
  for (int j = 0; j < k; ++j) {
    outer[j] = q;
    for (SparseMatrix::InnerIterator it(jac, j); it; ++it, ++q) {
      inner[q] = static_cast<int>(it.row());
      value[q] = it.value();
    }
    inner[q] = m;
    value[q++] = t[j];
  }
  outer[k] = q;
  return a;
}

Vector extended_residual(Problem& problem, const Vector& x, const Vector* t, const Vector* x0) {
  Vector r;
  problem.residual(x, r);
  if (!t) return r;
  Vector re(r.size() + 1);
  re.head(r.size()) = r;
  re[r.size()] = t->dot(x - *x0);
  return re;
}

}  // namespace

Vector row_scales(const SparseMatrix& a, const Vector& x) {
  Vector s = Vector::Zero(a.rows());
  for (int j = 0; j < a.cols(); ++j) {
    const double xj = std::abs(x[j]) + 1.0;
    for (SparseMatrix::InnerIterator it(a, j); it; ++it) s[it.row()] += std::abs(it.value()) * xj;
  }
  for (int i = 0; i < s.size(); ++i)
    if (!(s[i] > 0.0)) s[i] = 1.0;
  return s;
}

double scaled_norm(const Vector& r, const Vector& scales) {
  double m = 0.0;
  for (int i = 0; i < r.size(); ++i) m = std::max(m, std::abs(r[i]) / scales[i]);
  return m;
}

namespace {
/// A scaled residual (max_i |r_i| / s_i, s_i the size of equation i's terms) at which every
/// equation holds to the round-off of its own terms: 64 eps.
constexpr double k_residual_round_off = 64.0 * std::numeric_limits<double>::epsilon();

/// max_j |dx_j| / (|x_j| + 1).
double scaled_update(const Vector& dx, const Vector& x) {
  double m = 0.0;
  for (int j = 0; j < dx.size(); ++j) m = std::max(m, std::abs(dx[j]) / (std::abs(x[j]) + 1.0));
  return m;
}

/// Broyden's method on kept factors (Kelley, "Iterative Methods for Linear and Nonlinear
/// Equations", SIAM 1995, algorithm brsol): the steps s_0..s_n taken with the factors of
/// B_0 define the rank-one updates of its inverse, so the next step is
///   z = -B_0^-1 r, z += s_{j+1} (s_j, z) / (s_j, s_j) for j < n, s_{n+1} = z / (1 - (s_n, z) / (s_n, s_n)),
/// with the inner product (a, b) = sum_j a_j b_j w_j of the scaled unknowns. Empty when the
/// update degenerates (the denominator near zero: B_0 is too far off for it).
Vector broyden_step(Vector z, const std::vector<Vector>& steps, const Vector& w) {
  auto dot = [&w](const Vector& a, const Vector& b) { return (a.array() * b.array() * w.array()).sum(); };
  const std::size_t n = steps.size();
  for (std::size_t j = 0; j + 1 < n; ++j) z += steps[j + 1] * (dot(steps[j], z) / dot(steps[j], steps[j]));
  const double denominator = 1.0 - dot(steps[n - 1], z) / dot(steps[n - 1], steps[n - 1]);
  if (!(std::abs(denominator) > 0.1)) return Vector();
  z /= denominator;
  return z.allFinite() ? z : Vector();
}
}  // namespace

namespace detail {
void require_option(bool ok, const char* options, const char* field, double value, const char* expected) {
  if (!ok) throw input_error("{} options: {} = {}: expected {}", options, field, value, expected);
}
}  // namespace detail

void NewtonOptions::validate() const {
  using detail::require_option;
  require_option(max_iterations >= 1, "Newton", "max_iterations", max_iterations, "at least 1");
  require_option(tolerance > 0 && std::isfinite(tolerance), "Newton", "tolerance", tolerance, "a positive number");
  require_option(residual_tolerance > 0 && std::isfinite(residual_tolerance), "Newton", "residual_tolerance",
                 residual_tolerance, "a positive number");
}

void ContinuationOptions::validate() const {
  using detail::require_option;
  const char* what = "continuation";
  for (const auto& [name, v] :
       {std::pair{"initial_step", initial_step}, {"min_step", min_step}, {"max_step", max_step}})
    require_option(v > 0 && std::isfinite(v), what, name, v, "a positive number");
  require_option(min_step <= max_step, what, "min_step", min_step, "at most max_step");
  require_option(max_turn > 0 && max_turn <= M_PI, what, "max_turn", max_turn, "an angle in (0, pi] rad");
  require_option(max_points >= 1, what, "max_points", max_points, "at least 1");
  require_option(!std::isnan(parameter_min) && !std::isnan(parameter_max) && parameter_min <= parameter_max, what,
                 "parameter_min", parameter_min, "a number at most parameter_max");
  require_option(direction == 1 || direction == -1, what, "direction", direction, "+1 or -1");
  require_option(fast_iterations >= 1 && fast_iterations <= slow_iterations, what, "fast_iterations", fast_iterations,
                 "from 1 to slow_iterations");
  newton.validate();
}

NewtonResult newton(Problem& problem, Vector& x, const NewtonOptions& options, const Vector* t, const Vector* x0,
                    LuSolver<double>* last_factors, const Vector* frozen_at, const Vector* frozen_behind,
                    double frozen_ahead) {
  options.validate();
  NewtonResult result;
  LuSolver<double> local;
  LuSolver<double>& lu = last_factors ? *last_factors : local;
  // The simplified method keeps its factors while the iterates contract, so it takes more
  // iterations, each a residual and a back-substitution: max_iterations bounds its
  // Jacobians, and its iterations are at most four times as many.
  const bool simplified = options.simplified && problem.residual_is_cheap();
  const int budget = simplified ? 4 * options.max_iterations : options.max_iterations;
  // A simplified step leaves an error of the order of its update, where a Newton step
  // leaves about its square: the simplified method goes on to a hundredth of the tolerance
  // (a few residuals more), so that its points are as accurate as Newton's.
  const double tolerance = simplified ? 1e-2 * options.tolerance : options.tolerance;
  SparseMatrix jac;
  Vector scales;
  bool factored = false;  // lu holds the factors of a Newton matrix
  bool fresh = false;     // ... of the Jacobian at the current iterate
  double last_update = std::numeric_limits<double>::infinity();
  // The simplified method's steps with the kept factors, Broyden-updated: a chord
  // iteration contracts linearly (by 0.2-0.4 per step on the nose gear's Hopf curves),
  // Broyden's superlinearly, for a few vector operations per step.
  constexpr std::size_t k_broyden_steps = 16;  // then a restart from B_0
  std::vector<Vector> steps;
  Vector weights;  // of the scaled unknowns: 1 / (|x_j| + 1)^2 where the factors were taken
  Vector pending;  // the next step, from the end of the last iteration
  Vector r = extended_residual(problem, x, t, x0);
  if (!r.allFinite()) return result;
  result.residual_norm = r.norm();
  for (int it = 0; it < budget; ++it) {
    if (!factored && result.jacobians >= options.max_iterations) break;
    if (!factored) {
      const bool frozen = simplified && frozen_at != nullptr && result.jacobians == 0;
      if (frozen && frozen_behind != nullptr && frozen_ahead > 0.0)
        problem.jacobian_ahead(*frozen_at, *frozen_behind, frozen_ahead, jac);
      else
        problem.jacobian(frozen ? *frozen_at : x, jac);
      const SparseMatrix a = t ? bordered_with_row(jac, *t) : jac;
      SHIMMY_CHECK(a.rows() == a.cols(), "newton: the problem is {} x {}, not square", a.rows(), a.cols());
      // The row scales of this Jacobian also judge the residual after the update (they
      // change little within one step), so convergence costs no extra Jacobian.
      scales = row_scales(a, x);
      if (it == 0) {
        result.scaled_residual = scaled_norm(r, scales);
        if (result.scaled_residual <= options.residual_tolerance * 1e-3) {
          result.converged = true;  // already a solution (e.g. a located point handed on)
          return result;
        }
      }
      if (!lu.factor(a, problem.sparse())) return result;
      ++result.jacobians;
      factored = true;
      fresh = !frozen;
      result.frozen_factors = frozen;
      steps.clear();
      pending.resize(0);
      weights = (x.cwiseAbs().array() + 1.0).square().inverse().matrix();
    }
    const double now = scaled_norm(r, scales);
    Vector dx = pending.size() == x.size() ? std::move(pending) : Vector(lu.solve(Vector(-r)));
    pending.resize(0);
    if (!dx.allFinite()) return result;
    double lambda = 1.0;
    Vector trial = x + dx;
    Vector rt = extended_residual(problem, trial, t, x0);
    const bool grows = !rt.allFinite() || scaled_norm(rt, scales) > now * (1.0 - 1e-4);
    if (!fresh && grows && now > options.residual_tolerance) {
      // A step with old factors that does not lower the residual: refresh them here.
      factored = false;
      continue;
    }
    if (simplified) steps.push_back(dx);  // (a damped step refactors: the list restarts)
    if (options.damping && fresh) {
      // Halve the step while the scaled residual grows (but accept a full step near
      // convergence).
      while ((!rt.allFinite() || scaled_norm(rt, scales) > now * (1.0 - 1e-4 * lambda)) && lambda > 1.0 / 64 &&
             now > options.residual_tolerance) {
        lambda *= 0.5;
        trial = x + lambda * dx;
        rt = extended_residual(problem, trial, t, x0);
      }
    }
    if (!rt.allFinite()) return result;
    const double update = scaled_update(lambda * dx, trial);
    x = trial;
    r = rt;
    ++result.iterations;
    result.update_norms.push_back(update);
    result.residual_norm = r.norm();
    result.scaled_residual = scaled_norm(r, scales);
    if (update <= tolerance && result.scaled_residual <= options.residual_tolerance * 10.0) {
      result.converged = true;
      return result;
    }
    // The simplified method at round-off: the update is within Newton's own tolerance and
    // stopped contracting (at a hundredth of it, the Hopf systems' round-off can set it).
    if (simplified && update <= options.tolerance && update > 0.5 * last_update &&
        result.scaled_residual <= options.residual_tolerance) {
      result.converged = true;
      return result;
    }
    // ... or at the round-off of the residual itself, where a tolerance below what the
    // problem's round-off allows was asked for: the Hopf locations' 1e-12 (their simplified
    // steps stall at 1e-12 to 2e-12 on the nose gear, with the scaled residual at 4e-17,
    // and one or two fresh Jacobians only confirmed it, 3 ms of each location). A stalled
    // update within twice the tolerance, with every equation met to the round-off of its
    // own terms, is as good as a Newton step from there gives.
    if (simplified && update <= 2.0 * options.tolerance && update > 0.5 * last_update &&
        result.scaled_residual <= k_residual_round_off) {
      result.converged = true;
      return result;
    }
    // Full Newton refactors at every iterate; the simplified method when the update is not
    // below half the last one (a contraction too slow to be worth its cheap iterations) or
    // the step was damped.
    if (!simplified || lambda < 1.0 || update > 0.5 * last_update) factored = false;
    const bool newton_step = fresh;  // taken with the Jacobian of its own start
    fresh = false;                   // kept factors are of an earlier iterate now
    last_update = update;
    // The simplified Newton correction -J(x_k)^-1 r(x_{k+1}), from the factors at hand (one
    // back-substitution), estimates the update Newton would take next, that is the error
    // of x_{k+1} (Deuflhard's termination test). When it is below the tolerance, x_{k+1}
    // is accepted without the iteration that would only confirm it (one more residual and
    // Jacobian, each an F_u on a minimally augmented system).
    // With kept factors, the next step is Broyden's, and it is the estimate.
    double predicted = std::numeric_limits<double>::quiet_NaN();
    if (simplified && factored) {
      if (steps.size() >= k_broyden_steps) steps.clear();
      Vector next = lu.solve(Vector(-r));
      if (!steps.empty()) {
        Vector corrected = broyden_step(next, steps, weights);
        if (corrected.size() == 0) {
          steps.clear();  // degenerate update: restart from the plain chord step
        } else {
          next = std::move(corrected);
        }
      }
      if (next.allFinite()) {
        predicted = scaled_update(next, x);
        pending = std::move(next);
      }
    } else if (result.scaled_residual <= options.residual_tolerance) {
      const Vector next = lu.solve(Vector(-r));
      if (next.allFinite()) predicted = scaled_update(next, x);
    }
    if (result.scaled_residual <= options.residual_tolerance && lambda == 1.0 && predicted <= tolerance) {
      result.converged = true;
      return result;
    }
    // Round-off floor: the residual is met, the update was already tiny, and Newton no
    // longer contracts (the next update would not be much smaller: round-off, not the
    // iteration, sets it). While it still contracts, it goes on to the tolerance. Only
    // after a Newton step: a simplified one that contracts slowly is slow, not at round-off.
    if (newton_step && result.scaled_residual <= options.residual_tolerance && update <= 1e-6 &&
        !(predicted < 0.5 * update)) {
      result.converged = true;
      return result;
    }
  }
  return result;
}

Vector curve_tangent(Problem& problem, const Vector& x, const Vector* previous, int component, int direction,
                     const Vector* scale, int* det_sign) {
  SparseMatrix jac;
  problem.jacobian(x, jac);
  const int k = problem.unknowns();
  // In the scaled unknowns y = x / d the Jacobian is J diag(d): column j times d_j.
  if (scale)
    for (int j = 0; j < k; ++j)
      for (SparseMatrix::InnerIterator it(jac, j); it; ++it) it.valueRef() *= (*scale)[j];
  Vector seed;
  if (previous) {
    seed = scale ? Vector(previous->cwiseQuotient(*scale)) : *previous;
  } else {
    seed = Vector::Zero(k);
    seed[component] = 1.0;
  }
  const Vector orient = seed;
  LuSolver<double> lu;
  Vector tangent;
  // Solve [J; seed^T] t = e_{m+1}; if the seed happens to be (nearly) in the row space,
  // try the coordinate axes.
  for (int attempt = 0; attempt <= k; ++attempt) {
    if (lu.factor(bordered_with_row(jac, seed), problem.sparse())) {
      Vector rhs = Vector::Zero(k);
      rhs[k - 1] = 1.0;
      tangent = lu.solve(rhs);
      if (tangent.allFinite() && tangent.norm() > 0) break;
    }
    seed = Vector::Zero(k);
    seed[(component + attempt + 1) % k] = 1.0;
    tangent.resize(0);
  }
  if (tangent.size() == 0)
    throw numerical_error(
        "continuation: the Jacobian has no one-dimensional kernel here (a singular point of the "
        "curve, or a parameter the equations do not depend on)");
  tangent.normalize();
  if (previous) {
    if (tangent.dot(orient) < 0) tangent = -tangent;
  } else if (tangent[component] * direction < 0) {
    tangent = -tangent;
  }
  // [J D; q^T] = [J; (q / d)^T] D, and t = D y is along the kernel: the sign for the
  // seed q times that of q . y (in the scaled unknowns, as both were solved).
  if (det_sign) {
    const double along = seed.dot(tangent);
    *det_sign = along == 0.0 ? 0 : lu.sign_log_determinant().first * (along > 0.0 ? 1 : -1);
  }
  if (scale) tangent = tangent.cwiseProduct(*scale);
  return tangent;
}

Continuation::Continuation(Problem& problem, ContinuationOptions options, int parameter_component)
    : problem_(problem), options_(std::move(options)), component_(parameter_component), h_(options_.initial_step) {
  options_.validate();
  if (problem.unknowns() != problem.equations() + 1)
    SHIMMY_FAIL("continuation: a curve problem needs one more unknown than equations");
  d_ = Vector::Ones(problem.unknowns());
  if (options_.scale.size() == problem.unknowns()) {
    for (int j = 0; j < d_.size(); ++j)
      if (std::isfinite(options_.scale[j]) && options_.scale[j] > 0.0) d_[j] = options_.scale[j];
  } else if (options_.scale.size() != 0) {
    SHIMMY_FAIL("continuation: the scale has the wrong size");
  }
}

bool Continuation::out_of_bounds(const Vector& x) const {
  return x[component_] < options_.parameter_min || x[component_] > options_.parameter_max;
}

double Continuation::distance(const Vector& a, const Vector& b) const { return (a - b).cwiseQuotient(d_).norm(); }

Vector Continuation::arclength_row(const Vector& t) const { return t.cwiseQuotient(d_).cwiseQuotient(d_); }

CurvePoint Continuation::start(Vector x, const Vector* direction) {
  Vector axis = Vector::Zero(x.size());
  axis[component_] = 1.0;
  if (direction) axis = direction->normalized();
  const Vector x0 = x;
  NewtonResult r = newton(problem_, x, options_.newton, &axis, &x0);
  if (!r.converged && !direction) {
    // The curve may be tangent to the parameter's hyperplane here (a vertical curve):
    // correct orthogonally to the estimated tangent instead.
    x = x0;
    try {
      axis = curve_tangent(problem_, x0, nullptr, component_, options_.direction, &d_);
      const Vector row = arclength_row(axis);
      r = newton(problem_, x, options_.newton, &row, &x0);
    } catch (const NumericalError&) {
    }
  }
  if (!r.converged)
    throw NoConvergence(fmt::format("continuation: Newton did not converge at the starting point (scaled residual "
                                    "{:.3g} after {} iterations)",
                                    r.scaled_residual, r.iterations),
                        r.iterations, r.scaled_residual);
  problem_.accept(x);
  CurvePoint p;
  p.tangent = curve_tangent(problem_, x, direction ? &axis : nullptr, component_, options_.direction, &d_, &p.det_sign);
  p.x = std::move(x);
  p.newton_iterations = r.iterations;
  return p;
}

CurvePoint Continuation::start_at(CurvePoint p) const {
  if (p.tangent[component_] * options_.direction < 0) {
    p.tangent = -p.tangent;
    p.det_sign = -p.det_sign;  // det [J; -t^T] = -det [J; t^T]
  }
  return p;
}

namespace {
/// The fraction of max_turn a step aims at when its length follows the curve's curvature
/// (after a step that turned too much, and when one that turned little grows): below 1,
/// so that a curvature growing along the step still leaves it under max_turn.
constexpr double k_turn_aim = 0.7;
/// The Taylor coefficients c2, c3 at (x1, t1) of the Hermite cubic through (x0, t0) and
/// (x1, t1) in the arclength: x(s1 + s) ~ x1 + s t1 + s^2 c2 + s^3 c3. `chord` is the scaled
/// distance of the points, and `d` the scale (the tangents are unit in x / d). Empty when the
/// points coincide.
void hermite_extrapolation(const CurvePoint& from, const Vector& x1, const Vector& t1, double chord, const Vector& d,
                           double min_chord, CurvePoint& out) {
  out.c2.resize(0);
  out.c3.resize(0);
  out.previous = from.x;
  // A chord at the round-off of the points (a requested value a hair from the point
  // before) gives a secant of noise, and a cubic that extrapolates it far; and the
  // corrector's Jacobian, extrapolated along it by the step over the chord, would be
  // J(x1) + 1e9 (J(x1) - J(x0)). Neither then: the next step starts as from a start.
  if (chord < min_chord) {
    out.previous.resize(0);
    return;
  }
  if (!(chord > 0.0) || from.tangent.size() != t1.size()) return;
  // The arclength from the chord and the angle between the tangents (a circular arc).
  const double c = std::clamp(from.tangent.cwiseQuotient(d).dot(t1.cwiseQuotient(d)), -1.0, 1.0);
  const double angle = std::acos(c);
  const double h = chord * (1.0 + angle * angle / 24.0);
  const Vector secant = (x1 - from.x) / h;
  Vector c2 = (from.tangent + 2.0 * t1 - 3.0 * secant) / h;
  Vector c3 = (from.tangent + t1 - 2.0 * secant) / (h * h);
  if (!c2.allFinite() || !c3.allFinite()) return;
  out.c2 = std::move(c2);
  out.c3 = std::move(c3);
}
}  // namespace

double Continuation::ahead(const CurvePoint& from, double s) const {
  // Only forward: a point behind `from` (a search stepping back) takes the plain Jacobian.
  const double behind = from.previous.size() == from.x.size() ? distance(from.x, from.previous) : 0.0;
  return behind > 0.0 && s > 0.0 ? s / behind : 0.0;
}

Vector Continuation::predict(const CurvePoint& from, double s) const {
  // The cubic through this point and the last: the first-order predictor's error of
  // O(s^2) is an iteration of Newton more (two F_u on a minimally augmented system).
  if (from.c2.size() == from.x.size() && from.c3.size() == from.x.size())
    return from.x + s * from.tangent + (s * s) * from.c2 + (s * s * s) * from.c3;
  return from.x + s * from.tangent;
}

double Continuation::predicted_turn(const CurvePoint& from, double s) const {
  if (from.c2.size() != from.x.size() || from.c3.size() != from.x.size()) return 0.0;  // no cubic yet
  const Vector t1 = (from.tangent + (2.0 * s) * from.c2 + (3.0 * s * s) * from.c3).cwiseQuotient(d_);
  const double c = from.tangent.cwiseQuotient(d_).dot(t1) / t1.norm();
  return std::acos(std::clamp(c, -1.0, 1.0));
}

Vector Continuation::corrected_tangent(const LuSolver<double>& factors, int iterations, const Vector& x,
                                       const Vector& previous, int* det_sign) {
  // From the corrector's last matrix [J; row^T] (J at the last iterate but one, within
  // Newton's tolerance of x): its kernel direction y solves [J; row^T] y = e_last. A fresh
  // Jacobian at x only when Newton took no step or y is unusable.
  if (iterations > 0) {
    Vector rhs = Vector::Zero(x.size());
    rhs[x.size() - 1] = 1.0;
    Vector y = factors.solve(rhs);
    const double size = y.cwiseQuotient(d_).norm();
    if (y.allFinite() && size > 0.0) {
      y /= size;
      if (y.cwiseQuotient(d_).dot(previous.cwiseQuotient(d_)) < 0) y = -y;
      return y;
    }
  }
  return curve_tangent(problem_, x, &previous, component_, options_.direction, &d_, det_sign);
}

std::optional<CurvePoint> Continuation::point_at(const CurvePoint& from, double s) {
  const Vector predicted = predict(from, s);
  Vector x = predicted;
  // The corrector's hyperplane is orthogonal to the tangent in the scaled unknowns.
  const Vector row = arclength_row(from.tangent);
  LuSolver<double> factors;
  NewtonResult r;
  try {
    r = newton(problem_, x, options_.newton, &row, &predicted, &factors, &from.x, &from.previous, ahead(from, s));
  } catch (const NumericalError&) {
    // A singular system at an iterate (a bordered matrix that lost its null space): the
    // step fails, and a shorter one follows.
    return std::nullopt;
  }
  if (!r.converged) return std::nullopt;
  CurvePoint p;
  try {
    p.tangent = corrected_tangent(factors, r.frozen_factors ? 0 : r.iterations, x, from.tangent, &p.det_sign);
  } catch (const NumericalError&) {
    return std::nullopt;  // corrected onto a singular point of the curve: a smaller step
  }
  hermite_extrapolation(from, x, p.tangent, distance(x, from.x), d_, options_.min_step, p);
  p.x = std::move(x);
  p.step = s;
  p.newton_iterations = r.iterations;
  p.jacobians = r.jacobians;
  p.simplified = options_.newton.simplified && problem_.residual_is_cheap();
  return p;
}

std::optional<CurvePoint> Continuation::point_where(const CurvePoint& from, int c, double value, bool tangent) {
  const double rate = from.tangent[c];
  if (!(std::abs(rate) > 1e-12 * d_[c])) return std::nullopt;  // tangent to the hyperplane
  double s = (value - from.x[c]) / rate;
  if (from.c2.size() == from.x.size() && from.c3.size() == from.x.size()) {
    // Where the cubic predictor itself reaches the hyperplane: Newton on its component c,
    // from the tangent's estimate (kept when it does not settle).
    double t = s;
    bool settled = false;
    for (int k = 0; k < 8 && !settled; ++k) {
      const double f = from.x[c] + t * (rate + t * (from.c2[c] + t * from.c3[c])) - value;
      const double df = rate + t * (2.0 * from.c2[c] + 3.0 * t * from.c3[c]);
      if (!(std::abs(df) > 0.5 * std::abs(rate))) break;  // the cubic turns: keep the tangent's
      const double dt = f / df;
      t -= dt;
      settled = std::abs(dt) <= 1e-14 * (std::abs(t) + 1e-300);
    }
    if (settled && std::isfinite(t) && t * s > 0.0) s = t;
  }
  Vector x = predict(from, s);
  x[c] = value;
  const Vector target = x;
  Vector axis = Vector::Zero(x.size());
  axis[c] = 1.0;
  LuSolver<double> factors;
  NewtonResult r;
  try {
    r = newton(problem_, x, options_.newton, &axis, &target, &factors, &from.x, &from.previous, ahead(from, s));
  } catch (const NumericalError&) {
    return std::nullopt;
  }
  if (!r.converged) return std::nullopt;
  x[c] = value;  // the hyperplane row keeps it to round-off of the solves: exactly on it
  CurvePoint p;
  if (tangent) {
    // The corrector's last matrix is [J; e_c^T] here: y with J y = 0, y_c = 1 is the
    // tangent (the curve crosses the hyperplane, so t_c is not zero).
    try {
      p.tangent = corrected_tangent(factors, r.frozen_factors ? 0 : r.iterations, x, from.tangent, &p.det_sign);
    } catch (const NumericalError&) {
      return std::nullopt;
    }
  }
  p.step = distance(x, from.x);
  if (tangent) hermite_extrapolation(from, x, p.tangent, p.step, d_, options_.min_step, p);
  p.x = std::move(x);
  p.newton_iterations = r.iterations;
  p.jacobians = r.jacobians;
  p.simplified = options_.newton.simplified && problem_.residual_is_cheap();
  return p;
}

double Continuation::turn(const CurvePoint& a, const CurvePoint& b) const {
  const double c = a.tangent.cwiseQuotient(d_).dot(b.tangent.cwiseQuotient(d_));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

void Continuation::adapt_step(const CurvePoint& from, const CurvePoint& to, double used) {
  // The simplified method's iterations are cheap and many (to a hundredth of the
  // tolerance at a contraction of up to a half); what its effort shows is whether the
  // Jacobian of the point stepped from served the whole correction (fast), or had to be
  // refreshed more than once (slow: a step too long for it).
  const bool slow = to.simplified ? to.jacobians > 2 || to.newton_iterations >= 4 * options_.slow_iterations
                                  : to.newton_iterations >= options_.slow_iterations;
  const bool fast = to.simplified ? to.jacobians <= 1 : to.newton_iterations <= options_.fast_iterations;
  if (slow)
    h_ = std::max(options_.min_step, 0.5 * std::min(h_, used));
  else if (fast) {
    // Towards the step that would turn k_turn_aim of max_turn (the turn grows about in
    // proportion to the step), by half at most: the turn over `used` scaled to the longer
    // of `used` and the current step (a short landing on a requested value says little).
    const double base = std::max(h_, used);
    const double turned = turn(from, to) * (used > 0.0 ? base / used : 1.0);
    if (turned < k_turn_aim * options_.max_turn)
      h_ = std::min(options_.max_step, base * std::min(1.5, k_turn_aim * options_.max_turn / std::max(turned, 1e-300)));
  }
}

std::optional<CurvePoint> Continuation::step(const CurvePoint& from) {
  const double cos_jump = 0.5, cos_turn = std::cos(options_.max_turn);
  // A step that the cubic predictor already sees turning more than max_turn is shortened
  // before any correction (the turn grows about in proportion to the step): each rejected
  // step costs a corrector and a Jacobian. The cubic's turn ahead is capped by twice the
  // turn it interpolates over its own chord, scaled to the step: beyond its chord the
  // cubic extrapolates the corrector's error too (about that error over the chord cubed
  // in its last coefficient), and a noisy cubic would shorten the steps without end.
  if (from.step > 0.0 && h_ >= options_.min_step) {
    const double predicted =
        std::min(predicted_turn(from, h_), 2.0 * (h_ / from.step) * predicted_turn(from, -from.step));
    if (predicted > options_.max_turn)
      h_ = std::max(options_.min_step, h_ * k_turn_aim * options_.max_turn / predicted);
  }
  while (h_ >= options_.min_step) {
    auto p = point_at(from, h_);
    if (p) {
      const double c = p->tangent.cwiseQuotient(d_).dot(from.tangent.cwiseQuotient(d_));
      // Reject corrections that jumped (the tangent reversed or turned sharply, or the
      // point is far from the prediction) and steps that turn more than max_turn while
      // a smaller step is still allowed: the steps follow the curve's curvature.
      const bool jumped = c <= cos_jump || distance(p->x, from.x) >= 2.0 * h_;
      const bool too_sharp = c < cos_turn && 0.5 * h_ >= options_.min_step;
      if (!jumped && !too_sharp) {
        problem_.accept(p->x);
        p->step = h_;
        adapt_step(from, *p, h_);
        return p;
      }
      if (!jumped) {
        // Too sharp: the step that would turn k_turn_aim of max_turn, at most half this one
        // (c > cos_jump here: the turn is below 60 degrees).
        h_ = std::max(options_.min_step, h_ * std::clamp(k_turn_aim * options_.max_turn / std::acos(c), 0.1, 0.5));
        continue;
      }
    }
    h_ *= 0.5;
  }
  return std::nullopt;
}

}  // namespace shimmy::analyse
