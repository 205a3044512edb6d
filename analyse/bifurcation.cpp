#include "analyse/bifurcation.h"

#include "analyse/augmented.h"
#include "io/error.h"

#include <algorithm>
#include <memory>

#include <Eigen/SVD>

#include <chrono>
#include <cmath>

namespace shimmy::analyse {

const char* label(PointType type) {
  switch (type) {
    case PointType::hopf: return "HB";
    case PointType::fold: return "LP";
    case PointType::branch_point: return "BP";
    case PointType::bogdanov_takens: return "BT";
    case PointType::bautin: return "GH";
    case PointType::zero_hopf: return "ZH";
    case PointType::cusp_or_unclassified: return "??";
  }
  return "??";
}

const char* describe(StopReason reason) {
  switch (reason) {
    case StopReason::none: return "not stopped";
    case StopReason::parameter_bound: return "parameter bound";
    case StopReason::maximum_points: return "maximum number of points";
    case StopReason::step_below_minimum: return "step size below the minimum";
    case StopReason::user_event: return "user event";
    case StopReason::bogdanov_takens: return "Bogdanov-Takens point";
    case StopReason::bogdanov_takens_unlocated: return "Hopf frequency vanished; Bogdanov-Takens point not located";
  }
  return "not stopped";
}

StopReason stop_reason_from(std::string_view words) {
  for (StopReason r : {StopReason::parameter_bound, StopReason::maximum_points, StopReason::step_below_minimum,
                       StopReason::user_event, StopReason::bogdanov_takens, StopReason::bogdanov_takens_unlocated})
    if (words == describe(r)) return r;
  return StopReason::none;
}

const char* describe(PointType type) {
  switch (type) {
    case PointType::hopf: return "Hopf";
    case PointType::fold: return "fold";
    case PointType::branch_point: return "branch point";
    case PointType::bogdanov_takens: return "Bogdanov-Takens";
    case PointType::bautin: return "Bautin (generalized Hopf)";
    case PointType::zero_hopf: return "zero-Hopf";
    case PointType::cusp_or_unclassified: return "unclassified";
  }
  return "unclassified";
}

namespace {

using Clock = std::chrono::steady_clock;
using CSparse = Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>;

/// A real bilinear form f(x, y) applied to complex arguments, by parts.
template <typename F>
CVector complexified(F f, const CVector& x, const CVector& y) {
  const Vector xr = x.real(), xi = x.imag(), yr = y.real(), yi = y.imag();
  CVector r(x.size());
  r.real() = f(xr, yr) - f(xi, yi);
  r.imag() = f(xr, yi) + f(xi, yr);
  return r;
}

/// A real trilinear form f(x, y, z) applied to complex arguments: 8 real evaluations.
template <typename F>
CVector complexified(F f, const CVector& x, const CVector& y, const CVector& z) {
  const Vector xs[2] = {x.real(), x.imag()}, ys[2] = {y.real(), y.imag()}, zs[2] = {z.real(), z.imag()};
  CVector r = CVector::Zero(x.size());
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        Complex factor = 1.0;
        for (int k = 0; k < a + b + c; ++k) factor *= Complex(0.0, 1.0);
        r += factor * f(xs[a], ys[b], zs[c]).template cast<Complex>();
      }
  return r;
}

CVector complex_bilinear(const System& s, const Vector& u, const Vector& p, const CVector& x, const CVector& y) {
  return complexified([&](const Vector& a, const Vector& b) { return s.bilinear(u, p, a, b); }, x, y);
}

CVector complex_trilinear(const System& s, const Vector& u, const Vector& p, const CVector& x, const CVector& y,
                          const CVector& z) {
  return complexified([&](const Vector& a, const Vector& b, const Vector& c) { return s.trilinear(u, p, a, b, c); },
                      x, y, z);
}

/// Sign of det of the Jacobian [F_u F_p] bordered with the tangent: changes at branch points.
int augmented_det_sign(Problem& problem, const Vector& x, const Vector& tangent) {
  SparseMatrix jac;
  problem.jacobian(x, jac);
  std::vector<Eigen::Triplet<double, int>> t;
  for (int j = 0; j < jac.cols(); ++j) {
    for (SparseMatrix::InnerIterator it(jac, j); it; ++it) t.emplace_back(it.row(), j, it.value());
    t.emplace_back(jac.rows(), j, tangent[j]);
  }
  SparseMatrix a(jac.rows() + 1, jac.cols());
  a.setFromTriplets(t.begin(), t.end());
  LuSolver<double> lu;
  lu.factor(a, problem.sparse());
  return lu.sign_log_determinant().first;
}

int jacobian_det_sign(const System& system, const Vector& u, const Vector& p, bool sparse) {
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  LuSolver<double> lu;
  lu.factor(fu, sparse);
  return lu.sign_log_determinant().first;
}

/// Point-wise data an equilibrium branch tracks to detect events between steps.
struct Sample {
  CurvePoint point;
  Spectrum spectrum;
  int det_sign = 0;  // augmented Jacobian
};

/// Illinois (modified regula falsi) on a scalar test along the curve, s in [0, h] from `a`.
template <typename Test>
std::optional<CurvePoint> locate_zero(Continuation& cont, const CurvePoint& a, double fa, double fb, double h,
                                      Test test, double tolerance) {
  double s0 = 0.0, s1 = h;
  double f0 = fa, f1 = fb;
  std::optional<CurvePoint> best;
  int side = 0;
  for (int it = 0; it < 60; ++it) {
    const double s = (f1 * s0 - f0 * s1) / (f1 - f0);
    auto p = cont.point_at(a, s);
    if (!p) return best;
    const double f = test(*p);
    best = p;
    if (std::abs(s1 - s0) < tolerance || f == 0.0) return best;
    if ((f > 0) == (f1 > 0)) {
      s1 = s;
      f1 = f;
      if (side == -1) f0 *= 0.5;
      side = -1;
    } else {
      s0 = s;
      f0 = f;
      if (side == +1) f1 *= 0.5;
      side = +1;
    }
    if (std::abs(s1 - s0) < tolerance) return best;
  }
  return best;
}

/// Bisection on a sign that changes between `a` (sign `sign_a`) and arclength h along its
/// tangent (determinant signs have no useful magnitude for regula falsi); returns the last
/// corrected point, within `tolerance` (relative to |x|) of the change.
template <typename SignAt>
std::optional<CurvePoint> bisect_sign(Continuation& cont, const CurvePoint& a, double h, int sign_a, SignAt sign_at,
                                      double tolerance) {
  double s0 = 0.0, s1 = h;
  std::optional<CurvePoint> at;
  const double size = cont.distance(a.x, Vector::Zero(a.x.size()));
  for (int it = 0; it < 60 && s1 - s0 > tolerance * (1.0 + size); ++it) {
    const double s = 0.5 * (s0 + s1);
    auto q = cont.point_at(a, s);
    if (!q) break;
    (sign_at(*q) == sign_a ? s0 : s1) = s;
    at = std::move(q);
  }
  return at;
}

/// The corrected point where component `c` of the curve equals `bound`, between `from`
/// and `past` (which lies beyond it); empty when it cannot be located to round-off.
std::optional<CurvePoint> land_on_bound(Continuation& cont, const CurvePoint& from, const CurvePoint& past, int c,
                                        double bound) {
  const double fa = from.x[c] - bound, fb = past.x[c] - bound;
  if (!(fa * fb < 0)) return std::nullopt;
  // Directly on the hyperplane x_c = bound; a search along the arclength if that fails.
  if (auto at = cont.point_where(from, c, bound);
      at && at->tangent.dot(from.tangent.cwiseQuotient(cont.scale()).cwiseQuotient(cont.scale())) > 0 &&
      cont.distance(at->x, from.x) <= 1.5 * past.step)
    return at;
  // The bound's fraction of the step, widened a little: the corrector moves the points.
  const double h = std::min(1.0, 1.05 * fa / (fa - fb)) * past.step + 1e-300;
  auto at = locate_zero(cont, from, fa, fb, h, [&](const CurvePoint& q) { return q.x[c] - bound; }, 1e-13);
  if (!at || std::abs(at->x[c] - bound) > 1e-8 * (std::abs(bound) + cont.scale()[c])) return std::nullopt;
  return at;
}

/// The complex eigenvalue (Im > 0) nearest the imaginary axis.
std::optional<int> critical_complex(const Spectrum& s) {
  std::optional<int> best;
  for (int k = 0; k < s.values.size(); ++k) {
    const Complex l = s.values[k];
    if (l.imag() <= 1e-10 * std::max(1.0, std::abs(l))) continue;
    if (!best || std::abs(l.real()) < std::abs(s.values[*best].real())) best = k;
  }
  return best;
}
/// The unknowns' natural sizes for the arclength: max(|x_j|, 1) at the start (a multiplier
/// of 2e4 N and a rotation of 1e-4 rad then weigh by their relative changes), unless the
/// options give a scale.
ContinuationOptions with_scale(ContinuationOptions o, const Vector& x0, const std::vector<double>& fixed) {
  if (o.scale.size() == x0.size()) return o;
  o.scale = x0.cwiseAbs().cwiseMax(1.0);
  const int free = static_cast<int>(fixed.size());
  for (int k = 0; k < free; ++k)
    if (fixed[k] > 0) o.scale[x0.size() - free + k] = fixed[k];
  return o;
}

class EquilibriumDriver {
 public:
  /// Steps are in the continued parameter's units (its scale is 1), the states' scales
  /// their starting magnitudes.
  EquilibriumDriver(const System& system, const Vector& u0, const Vector& p, int parameter,
                    const BranchOptions& options)
      : system_(system),
        options_(options),
        parameter_(parameter),
        n_(system.dimension()),
        sparse_(use_sparse(system, options.eigen)),
        problem_(system, p, {parameter}, sparse_),
        cont_(problem_, with_scale(options.continuation, start_point(u0, p[parameter]), {1.0}), n_),
        p_(p) {}

  static Vector start_point(const Vector& u0, double parameter) {
    Vector x(u0.size() + 1);
    x << u0, parameter;
    return x;
  }

  Branch run(const Vector& u0) {
    const auto t0 = Clock::now();
    branch_.kind = "equilibrium";
    branch_.parameter_names = system_.parameter_names();
    branch_.free_parameters = {parameter_};
    for (const auto& m : options_.monitors) branch_.monitor_names.push_back(m.name);
    Vector x(n_ + 1);
    x.head(n_) = u0;
    x[n_] = p_[parameter_];
    Sample current = sample(cont_.start(x, options_.start_direction.size() == n_ + 1 ? &options_.start_direction : nullptr));
    record(current);
    for (;;) {
      if (static_cast<int>(branch_.u.size()) >= options_.continuation.max_points) {
        branch_.stop_reason = StopReason::maximum_points;
        break;
      }
      auto next = cont_.step(current.point);
      if (!next) {
        branch_.stop_reason = StopReason::step_below_minimum;
        break;
      }
      Sample s = sample(std::move(*next));
      bool leaving = cont_.out_of_bounds(s.point.x);
      if (leaving) {
        // Land exactly on the bound.
        const double bound = s.point.x[n_] > options_.continuation.parameter_max ? options_.continuation.parameter_max
                                                                                  : options_.continuation.parameter_min;
        if (auto clipped = land_on_bound(cont_, current.point, s.point, n_, bound)) s = sample(std::move(*clipped));
      }
      detect(current, s, 0);
      record(s);
      if (options_.progress) options_.progress(static_cast<int>(branch_.u.size()) - 1, s.point.x[n_]);
      current = std::move(s);
      if (leaving) {
        branch_.stop_reason = StopReason::parameter_bound;
        break;
      }
      if (options_.stop && options_.stop(current.point.x.head(n_), parameters(current.point.x))) {
        branch_.stop_reason = StopReason::user_event;
        break;
      }
    }
    branch_.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return std::move(branch_);
  }

 private:
  Vector parameters(const Vector& x) const { return with_free(p_, {parameter_}, x.data() + n_); }

  Spectrum spectrum_at(const Vector& x, bool vectors) {
    SparseMatrix fu;
    const Vector u = x.head(n_), p = parameters(x);
    system_.jacobian(u, p, fu, nullptr);
    EigenOptions eo = options_.eigen;
    eo.vectors = vectors;
    if (sparse_ && eo.method == EigenMethod::automatic) eo.method = EigenMethod::sparse;
    if (!sparse_) eo.method = EigenMethod::dense;
    ++branch_.eigen_solves;
    return pencil_spectrum(fu, system_.mass(u, p), system_.identity_mass(), system_.finite_eigenvalue_count(), eo);
  }

  Sample sample(CurvePoint point) {
    Sample s;
    s.spectrum = spectrum_at(point.x, options_.store_critical_modes);
    s.det_sign = options_.detect_branch_points ? augmented_det_sign(problem_, point.x, point.tangent) : 0;
    s.point = std::move(point);
    return s;
  }

  void record(const Sample& s) {
    const Vector u = s.point.x.head(n_), p = parameters(s.point.x);
    branch_.u.push_back(u);
    branch_.p.push_back(p);
    if (options_.store_eigenvalues) branch_.eigenvalues.push_back(s.spectrum.values);
    if (options_.store_critical_modes) {
      CVector mode = CVector::Zero(n_);
      if (s.spectrum.vectors.cols() > 0) mode = s.spectrum.vectors.col(0).normalized();
      branch_.critical_modes.push_back(mode);
    }
    branch_.unstable.push_back(s.spectrum.unstable);
    branch_.step.push_back(s.point.step);
    branch_.newton_iterations.push_back(s.point.newton_iterations);
    std::vector<double> m;
    for (const auto& mon : options_.monitors) m.push_back(mon.function(u, p));
    branch_.monitors.push_back(std::move(m));
  }

  /// Classifies what happened between a and b; bisects until each piece holds one event.
  void detect(const Sample& a, const Sample& b, int depth) {
    // The counts leave out the neutral band (EigenOptions::neutral_tolerance).
    const int delta = b.spectrum.unstable - a.spectrum.unstable;
    const int delta_complex = b.spectrum.unstable_complex - a.spectrum.unstable_complex;
    const bool fold = options_.detect_fold && a.point.tangent[n_] * b.point.tangent[n_] < 0;
    const bool bp = options_.detect_branch_points && a.det_sign != b.det_sign && a.det_sign != 0 && b.det_sign != 0;
    if (delta == 0 && !fold && !bp) return;
    const bool single_real = std::abs(delta) == 1 && (fold != bp) && delta_complex == 0;
    const bool single_hopf = std::abs(delta) == 2 && std::abs(delta_complex) == 2 && !fold && !bp;
    const bool real_without_count = (fold != bp) && delta == 0;  // e.g. an incomplete sparse spectrum
    if (single_real || real_without_count) {
      if (fold) record_fold(a, b);
      if (bp) record_branch_point(a, b);
      return;
    }
    const auto pair = single_hopf && options_.detect_hopf ? crossing(a, b) : std::nullopt;
    const bool separated = pair && same_pair_crossed(a, *pair);
    if (single_hopf && (!options_.detect_hopf || separated || depth >= options_.bisection_depth)) {
      if (!options_.detect_hopf) return;
      if (!pair && (!a.spectrum.complete || !b.spectrum.complete)) {
        // Bisected to the end and still no pair crossing the axis in the computed part of
        // the spectrum: the count changed at its edge (an eigenvalue entered or left the
        // disk around the shift), which is not a bifurcation.
        ++branch_.discarded_events;
        return;
      }
      record_hopf(a, b, pair);
      return;
    }
    if (depth < options_.bisection_depth) {
      const double h = cont_.distance(b.point.x, a.point.x);
      auto mid = cont_.point_at(a.point, 0.5 * h);
      if (mid) {
        Sample m = sample(std::move(*mid));
        detect(a, m, depth + 1);
        detect(m, b, depth + 1);
        return;
      }
    }
    SpecialPoint sp;
    sp.type = PointType::cusp_or_unclassified;
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    sp.u = b.point.x.head(n_);
    sp.p = parameters(b.point.x);
    sp.bracket_lo = std::min(a.point.x[n_], b.point.x[n_]);
    sp.bracket_hi = std::max(a.point.x[n_], b.point.x[n_]);
    sp.note = fmt::format("{} unstable eigenvalue(s) appeared ({} complex) that bisection could not separate",
                          delta, delta_complex);
    branch_.special.push_back(std::move(sp));
  }

  /// The eigenvalue (Im > 0) that crossed between a and b: on different sides of the axis
  /// at the two ends (the neutral band counting as a side of its own, so that a neutral
  /// pair at both ends never qualifies), within both ends' computed disks, and the best
  /// matched such pair (the smallest move relative to its size, at most 1/4).
  std::optional<std::pair<Complex, Complex>> crossing(const Sample& a, const Sample& b) const {
    constexpr double all = std::numeric_limits<double>::infinity();
    // The disk's edge holds the farthest computed eigenvalue: it counts as inside.
    const double radius = (1.0 + 1e-9) * std::min(a.spectrum.complete ? all : a.spectrum.radius,
                                                  b.spectrum.complete ? all : b.spectrum.radius);
    const Complex centre = options_.eigen.shift;
    const double nt = options_.eigen.neutral_tolerance;
    auto side = [&](const Spectrum& s, Complex l) { return is_neutral(s, l, nt) ? 0 : l.real() > 0 ? 1 : -1; };
    std::optional<std::pair<Complex, Complex>> best;
    double best_move = 0.25;
    for (const Complex& la : a.spectrum.values) {
      if (la.imag() <= 0 || std::abs(la - centre) > radius) continue;
      for (const Complex& lb : b.spectrum.values) {
        if (lb.imag() <= 0 || std::abs(lb - centre) > radius) continue;
        if (side(a.spectrum, la) == side(b.spectrum, lb)) continue;
        const double move = std::abs(la - lb) / std::max(std::abs(la), std::abs(lb));
        if (move <= best_move) {
          best_move = move;
          best = std::make_pair(la, lb);
        }
      }
    }
    return best;
  }

  /// The crossing pair moved less than half its distance to the other pairs at a: then
  /// Newton from either end converges to this crossing and not to a neighbouring one.
  static bool same_pair_crossed(const Sample& a, const std::pair<Complex, Complex>& pair) {
    const auto [la, lb] = pair;
    double gap = INFINITY;
    for (const Complex& l : a.spectrum.values)
      if (l != la && l.imag() > 0) gap = std::min(gap, std::abs(l - la));
    return std::abs(la - lb) < 0.5 * gap;
  }

  void record_hopf(const Sample& a, const Sample& b, const std::optional<std::pair<Complex, Complex>>& c) {
    // Start from the end where the crossing pair is nearer the axis (without a matched
    // pair, the complex eigenvalue nearest the axis).
    std::optional<int> k;
    const Sample* s = &a;
    Spectrum with_vectors;
    if (c) {
      const bool use_b = std::abs(c->second.real()) < std::abs(c->first.real());
      s = use_b ? &b : &a;
      const Complex target = use_b ? c->second : c->first;
      with_vectors = spectrum_at(s->point.x, true);
      for (int i = 0; i < with_vectors.values.size(); ++i)
        if (!k || std::abs(with_vectors.values[i] - target) < std::abs(with_vectors.values[*k] - target)) k = i;
    } else {
      const auto ka = critical_complex(a.spectrum), kb = critical_complex(b.spectrum);
      const bool use_b =
          kb && (!ka || std::abs(b.spectrum.values[*kb].real()) < std::abs(a.spectrum.values[*ka].real()));
      s = use_b ? &b : &a;
      with_vectors = spectrum_at(s->point.x, true);
      k = critical_complex(with_vectors);
    }
    SpecialPoint sp;
    if (k) {
      try {
        sp = locate_hopf(system_, s->point.x.head(n_), parameters(s->point.x), parameter_, with_vectors.values[*k],
                         with_vectors.vectors.col(*k), options_.locate, options_.eigen);
      } catch (const NumericalError& e) {
        sp.note = e.what();
      }
    }
    const double lo = std::min(a.point.x[n_], b.point.x[n_]), hi = std::max(a.point.x[n_], b.point.x[n_]);
    if (sp.located) {
      // A point is located only inside the step that detected it (and inside the range):
      // Newton may converge to another Hopf point of the same branch, far away.
      confirm_in_step(sp, lo, hi, "Hopf");
    }
    sp.bracket_lo = lo;
    sp.bracket_hi = hi;
    if (!sp.located) {
      sp.type = PointType::hopf;
      sp.u = s->point.x.head(n_);
      sp.p = parameters(s->point.x);
      if (k) sp.omega = with_vectors.values[*k].imag();
      sp.l1 = NAN;
      if (sp.note.empty()) sp.note = "detected; Newton on the Hopf system did not converge";
    } else {
      if (options_.lyapunov) {
        try {
          HopfProblem hp(system_, sp.p, {parameter_}, sp.mode, sp.mode, sparse_);
          Vector x(n_ + 2);
          x << sp.u, sp.p[parameter_], sp.omega;
          auto [v, w] = hp.null_vectors(x);
          // Borders from the located mode make the null vectors exact.
          sp.l1 = first_lyapunov(system_, sp.u, sp.p, sp.omega, v, w, sparse_);
        } catch (const NumericalError& e) {
          sp.note += std::string(sp.note.empty() ? "" : "; ") + "no Lyapunov coefficient: " + e.what();
        }
      }
    }
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    branch_.special.push_back(std::move(sp));
  }

  /// A point is located only inside the step that detected it and inside the requested
  /// range: Newton may converge to another point of the same kind, far away. The margin
  /// (2 % of the step) covers the neutral band, in which the count does not change.
  void confirm_in_step(SpecialPoint& sp, double lo, double hi, const char* what) const {
    const double tol = 0.02 * (hi - lo) + 1e-9 * (std::abs(lo) + std::abs(hi)) + 1e-300;
    const double at = sp.p[parameter_];
    const auto& co = options_.continuation;
    if (!(at >= lo - tol && at <= hi + tol) || at < co.parameter_min || at > co.parameter_max) {
      sp.located = false;
      sp.note = fmt::format("Newton on the {} system converged to {} = {:.10g}, outside the detecting step "
                            "[{:.10g}, {:.10g}]",
                            what, system_.parameter_names()[parameter_], at, lo, hi);
    }
  }

  void record_fold(const Sample& a, const Sample& b) {
    const Sample& s = std::abs(a.point.tangent[n_]) < std::abs(b.point.tangent[n_]) ? a : b;
    SpecialPoint sp;
    try {
      sp = locate_fold(system_, s.point.x.head(n_), parameters(s.point.x), parameter_, s.point.tangent.head(n_),
                       options_.locate, options_.eigen);
    } catch (const NumericalError& e) {
      sp.note = e.what();
    }
    // The fold's parameter lies beyond both ends of its step (it is the extremum): judge
    // the located point by its distance from them instead.
    const double lo = std::min(a.point.x[n_], b.point.x[n_]), hi = std::max(a.point.x[n_], b.point.x[n_]);
    if (sp.located) {
      Vector x(n_ + 1);
      x << sp.u, sp.p[parameter_];
      const double h = cont_.distance(a.point.x, b.point.x);
      const auto& co = options_.continuation;
      if (cont_.distance(x, a.point.x) > 1.5 * h || cont_.distance(x, b.point.x) > 1.5 * h ||
          sp.p[parameter_] < co.parameter_min || sp.p[parameter_] > co.parameter_max) {
        sp.located = false;
        sp.note = fmt::format("Newton on the fold system converged to {} = {:.10g}, away from the detecting step "
                              "[{:.10g}, {:.10g}]",
                              system_.parameter_names()[parameter_], sp.p[parameter_], lo, hi);
      }
    }
    sp.bracket_lo = lo;
    sp.bracket_hi = hi;
    if (!sp.located) {
      sp.type = PointType::fold;
      sp.u = s.point.x.head(n_);
      sp.p = parameters(s.point.x);
      if (sp.note.empty()) sp.note = "detected; Newton on the fold system did not converge";
    }
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    branch_.special.push_back(std::move(sp));
  }

  void record_branch_point(const Sample& a, const Sample& b) {
    const double h = cont_.distance(b.point.x, a.point.x);
    auto test = [&](const CurvePoint& q) { return augmented_det_sign(problem_, q.x, q.tangent); };
    // The sign alone brackets; bisect on it to the locate tolerance in arclength.
    const auto at = bisect_sign(cont_, a.point, h, a.det_sign, test, options_.locate.tolerance);
    SpecialPoint sp;
    sp.type = PointType::branch_point;
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    const CurvePoint& q = at ? *at : b.point;
    sp.u = q.x.head(n_);
    sp.p = parameters(q.x);
    sp.mode = q.tangent.cast<Complex>();  // the branch's own tangent, for branch switching
    sp.located = at.has_value();
    branch_.special.push_back(std::move(sp));
  }

  const System& system_;
  const BranchOptions& options_;
  int parameter_;
  int n_;
  bool sparse_;
  EquilibriumProblem problem_;
  Continuation cont_;
  Vector p_;
  Branch branch_;
};

}  // namespace

NewtonResult solve_equilibrium(const System& system, Vector& u, const Vector& p, const NewtonOptions& options,
                               bool sparse) {
  EquilibriumProblem problem(system, p, {}, sparse);
  return newton(problem, u, options);
}

Branch continue_equilibria(const System& system, const Vector& u0, const Vector& p, int parameter,
                           const BranchOptions& options) {
  if (parameter < 0 || parameter >= system.parameter_count())
    throw input_error("continuation: parameter index {} out of range (the system has {} parameters)", parameter,
                      system.parameter_count());
  if (u0.size() != system.dimension())
    throw input_error("continuation: the starting state has {} entries, the system {}", u0.size(),
                      system.dimension());
  EquilibriumDriver driver(system, u0, p, parameter, options);
  return driver.run(u0);
}

BranchStart switch_branch(const System& system, const SpecialPoint& bp, int parameter, const Vector& tangent_here,
                          double distance) {
  const int n = system.dimension();
  EquilibriumProblem problem(system, bp.p, {parameter}, false);
  Vector x(n + 1);
  x << bp.u, bp.p[parameter];
  SparseMatrix jac;
  problem.jacobian(x, jac);
  // The kernel of the n x (n+1) Jacobian is two-dimensional at a branch point: take the
  // right singular vectors of the two smallest singular values, and the direction in their
  // span orthogonal to the branch we came along.
  Eigen::JacobiSVD<Matrix> svd(Matrix(jac), Eigen::ComputeFullV);
  const Matrix& v = svd.matrixV();
  Vector k1 = v.col(n), k2 = v.col(n - 1);
  Vector t = tangent_here.normalized();
  Vector other = k1 - k1.dot(t) * t;
  if (other.norm() < 0.5) other = k2 - k2.dot(t) * t;
  other.normalize();
  const Vector y = x + distance * other;
  return {y.head(n), with_free(bp.p, {parameter}, y.data() + n), other};
}

SpecialPoint locate_hopf(const System& system, const Vector& u, const Vector& p, int parameter, Complex lambda,
                         const CVector& q, const NewtonOptions& options, const EigenOptions& eigen) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, eigen);
  // Left vector by one inverse-iteration step with the approximate eigenvalue.
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  const SparseMatrix b = system.mass(u, p);
  const CSparse a = fu.cast<Complex>() - lambda * b.cast<Complex>();
  const CSparse ah = a.adjoint();
  LuSolver<Complex> lu;
  CVector w;
  if (lu.factor(ah, sparse)) w = lu.solve(CVector(b.cast<Complex>().adjoint() * q));
  if (w.size() == 0 || !w.allFinite() || w.norm() == 0) w = q;
  HopfProblem hp(system, p, {parameter}, w.normalized(), q.normalized(), sparse);
  Vector x(n + 2);
  x << u, p[parameter], std::abs(lambda.imag());
  const NewtonResult r = newton(hp, x, options);
  SpecialPoint sp;
  sp.type = PointType::hopf;
  sp.newton_iterations = r.iterations;
  sp.newton_updates = r.update_norms;
  sp.scaled_residual = r.scaled_residual;
  if (!r.converged) {
    sp.note = fmt::format("Newton on the Hopf system did not converge ({} iterations, scaled residual {:.3g}, "
                          "last scaled update {:.3g})",
                          r.iterations, r.scaled_residual, r.update_norms.empty() ? std::numeric_limits<double>::quiet_NaN() : r.update_norms.back());
    return sp;
  }
  sp.located = true;
  sp.u = x.head(n);
  sp.p = hp.parameters(x);
  sp.omega = hp.omega(x);
  if (sp.omega < 0) sp.omega = -sp.omega;
  auto [v, wl] = hp.null_vectors(x);
  sp.mode = v.normalized();
  if (hp.omega(x) < 0) sp.mode = sp.mode.conjugate().eval();
  return sp;
}

SpecialPoint locate_fold(const System& system, const Vector& u, const Vector& p, int parameter, const Vector& v,
                         const NewtonOptions& options, const EigenOptions& eigen) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, eigen);
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  Vector c = v.norm() > 0 ? Vector(v.normalized()) : Vector(Vector::Ones(n).normalized());
  LuSolver<double> lu;
  Vector b;
  const SparseMatrix ft = fu.transpose();
  if (lu.factor(ft, sparse)) b = lu.solve(c);
  if (b.size() == 0 || !b.allFinite() || b.norm() == 0) b = c;
  FoldProblem fp(system, p, {parameter}, b.normalized(), c, sparse);
  Vector x(n + 1);
  x << u, p[parameter];
  const NewtonResult r = newton(fp, x, options);
  SpecialPoint sp;
  sp.type = PointType::fold;
  sp.newton_iterations = r.iterations;
  sp.newton_updates = r.update_norms;
  sp.scaled_residual = r.scaled_residual;
  if (!r.converged) {
    sp.note = fmt::format("Newton on the fold system did not converge ({} iterations, scaled residual {:.3g}, "
                          "last scaled update {:.3g})",
                          r.iterations, r.scaled_residual, r.update_norms.empty() ? std::numeric_limits<double>::quiet_NaN() : r.update_norms.back());
    return sp;
  }
  sp.located = true;
  sp.u = x.head(n);
  sp.p = fp.parameters(x);
  sp.mode = fp.null_vectors(x).first.head(n).normalized().cast<Complex>();
  return sp;
}

namespace {
/// The first Lyapunov coefficient from F_u at the point and its factors.
double first_lyapunov_with(const System& system, const Vector& u, const Vector& p, double omega, const CVector& v,
                           const CVector& w, const SparseMatrix& fu, const SparseMatrix& b, const LuSolver<double>& lu,
                           bool sparse) {
  const CSparse bc = b.cast<Complex>();
  const CVector q = v / v.norm();
  const Complex alpha = w.dot(bc * q);  // w^H B q
  if (std::abs(alpha) == 0.0) throw numerical_error("Lyapunov coefficient: the left and right modes are B-orthogonal");
  const CVector pl = w / std::conj(alpha);  // pl^H B q = 1
  const CVector qb = q.conjugate();
  const Complex iw(0.0, omega);
  // With B(u0 + x) = B0 + B1[x] + B2[x, x] / 2, the terms B1[x] x' and B2[x, x] x' / 2 of
  // B(u) u' enter the normal form through the centre manifold's velocities
  // (x' = i w z q - i w zb qb + i w w20 z^2 - i w w02 zb^2 + ...): the quadratic forms become
  //   B~(q, q)  = F2(q, q)  - 2 i w B1[q] q,
  //   B~(q, qb) = F2(q, qb) + i w (B1[q] qb - B1[qb] q),
  // and the cubic coefficient gains
  //   - 2 i w B1[qb] w20 + i w B1[w20] qb - 2 i w B1[w11] q + i w B2[q, q] qb - 2 i w B2[q, qb] q.
  // Constant B: all of these vanish and the classical formula remains.
  const auto b1 = [&](const CVector& x, const CVector& z) {  // B1[x] z
    return complexified([&](const Vector& a, const Vector& c) { return system.mass_derivative(u, p, a, c); }, x, z);
  };
  const auto b2 = [&](const CVector& x, const CVector& y, const CVector& z) {  // B2[x, y] z
    return complexified(
        [&](const Vector& a, const Vector& y2, const Vector& c) { return system.mass_second_derivative(u, p, a, y2, c); },
        x, y, z);
  };
  CVector b_qqb = complex_bilinear(system, u, p, q, qb);
  CVector b_qq = complex_bilinear(system, u, p, q, q);
  b_qqb += iw * (b1(q, qb) - b1(qb, q));
  b_qq -= 2.0 * iw * b1(q, q);
  const Vector h11 = -lu.solve(Vector(b_qqb.real()));  // B~(q, qb) is real
  const CVector h11c = h11.cast<Complex>();
  LuSolver<Complex> lc;
  const CSparse a2 = Complex(0.0, 2.0 * omega) * bc - fu.cast<Complex>();
  if (!lc.factor(a2, sparse))
    throw Singular("Lyapunov coefficient: 2 i w B - F_u is singular (1:2 resonance)", "2 i w B - F_u");
  const CVector h20 = lc.solve(b_qq);
  CVector cubic = complex_trilinear(system, u, p, q, q, qb) + 2.0 * complex_bilinear(system, u, p, q, h11c) +
                  complex_bilinear(system, u, p, qb, h20);
  cubic += iw * (-2.0 * b1(qb, h20) + b1(h20, qb) - 2.0 * b1(h11c, q) + b2(q, q, qb) - 2.0 * b2(q, qb, q));
  const Complex value = pl.dot(cubic);
  return value.real() / (2.0 * omega);
}
}  // namespace

double first_lyapunov(const System& system, const Vector& u, const Vector& p, double omega, const CVector& v,
                      const CVector& w, bool sparse) {
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  LuSolver<double> lu;
  if (!lu.factor(fu, sparse)) throw Singular("Lyapunov coefficient: F_u is singular at the Hopf point", "F_u");
  return first_lyapunov_with(system, u, p, omega, v, w, fu, system.mass(u, p), lu, sparse);
}

// --- two-parameter curves --------------------------------------------------------------------

namespace {

/// Bogdanov-Takens near a Hopf-curve point whose frequency is going to zero: follow the
/// fold curve through (u, p) a short way in both directions and locate w^T B v = 0.
std::optional<SpecialPoint> bogdanov_takens_near(const System& system, HopfProblem& hopf, const CurvePoint& near,
                                                 int first, int second, double h, const CurveOptions& options) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, options.eigen);
  const Vector p = hopf.parameters(near.x);
  const auto [v, w] = hopf.null_vectors(near.x);
  const Vector c = v.real().norm() > v.imag().norm() ? Vector(v.real().normalized()) : Vector(v.imag().normalized());
  const Vector b = w.real().norm() > w.imag().norm() ? Vector(w.real().normalized()) : Vector(w.imag().normalized());
  FoldProblem fold(system, p, {first, second}, b, c, sparse);
  Vector x(n + 2);
  x << near.x.head(n), p[first], p[second];
  auto psi = [&](const CurvePoint& q) {
    auto [vg, wh] = fold.null_vectors(q.x);
    const Vector vv = vg.head(n).normalized(), ww = wh.head(n).normalized();
    return ww.dot(system.mass(q.x.head(n), fold.parameters(q.x)) * vv);
  };
  ContinuationOptions co = options.continuation;
  co.initial_step = co.max_step = std::max(h, 1e-6);
  co.parameter_min = -INFINITY;
  co.parameter_max = INFINITY;
  for (int direction : {+1, -1}) {
    co.direction = direction;
    Continuation cont(fold, co, n);
    CurvePoint a;
    try {
      a = cont.start(x);
    } catch (const NumericalError&) {
      return std::nullopt;
    }
    double fa = psi(a);
    for (int k = 0; k < 8; ++k) {
      auto bnext = cont.step(a);
      if (!bnext) break;
      const double fb = psi(*bnext);
      if (fa * fb <= 0) {
        auto at = locate_zero(cont, a, fa, fb, bnext->step, psi, options.locate.tolerance);
        if (!at) return std::nullopt;
        SpecialPoint sp;
        sp.type = PointType::bogdanov_takens;
        sp.u = at->x.head(n);
        sp.p = fold.parameters(at->x);
        sp.omega = 0.0;
        sp.located = true;
        sp.note = "located on the fold curve through the end of the Hopf curve (w^T B v = 0)";
        return sp;
      }
      a = std::move(*bnext);
      fa = fb;
    }
  }
  return std::nullopt;
}

/// The continuation options of a curve through x: each parameter weighs by its requested
/// range, so that a step moves a fraction of the ranges whatever their units (V in m/s
/// beside Fz in N), and the states together by their root-mean-square relative change
/// (otherwise a gear's 50 constraint forces, all scaling with the load, would make the
/// arclength sqrt(50) times the parameters' and the steps that much shorter in (V, Fz)).
ContinuationOptions curve_continuation(const Vector& x, int n, const CurveOptions& options, bool hopf) {
  auto range_of = [](double lo, double hi, double at) {
    return std::isfinite(lo) && std::isfinite(hi) && hi > lo ? hi - lo : std::max(std::abs(at), 1.0);
  };
  std::vector<double> fixed = {
      range_of(options.continuation.parameter_min, options.continuation.parameter_max, x[n]),
      range_of(options.second_min, options.second_max, x[n + 1])};
  if (hopf) fixed.push_back(std::max(std::abs(x[x.size() - 1]), 1.0));
  ContinuationOptions steps = with_scale(options.continuation, x, fixed);
  if (options.continuation.scale.size() != x.size()) steps.scale.head(n) *= std::sqrt(double(n));
  return steps;
}

/// The two-parameter Hopf problem through a located Hopf point, with its borders from the
/// point's null vectors, and its unknowns (u, p_first, p_second, w).
std::pair<std::unique_ptr<HopfProblem>, Vector> hopf_curve_problem(const System& system, const SpecialPoint& hopf,
                                                                   int first, int second, bool sparse) {
  if (hopf.type != PointType::hopf || !hopf.located)
    throw input_error("Hopf curve: the starting point is not a located Hopf point");
  const int n = system.dimension();
  HopfProblem start(system, hopf.p, {first}, hopf.mode, hopf.mode, sparse);
  Vector x1(n + 2);
  x1 << hopf.u, hopf.p[first], hopf.omega;
  auto [v, w] = start.null_vectors(x1);
  auto hp = std::make_unique<HopfProblem>(system, hopf.p, std::vector<int>{first, second}, w.normalized(),
                                          v.normalized(), sparse);
  Vector x(n + 3);
  x << hopf.u, hopf.p[first], hopf.p[second], hopf.omega;
  return {std::move(hp), std::move(x)};
}

/// The two-parameter fold problem through a located fold, and its unknowns (u, p_first, p_second).
std::pair<std::unique_ptr<FoldProblem>, Vector> fold_curve_problem(const System& system, const SpecialPoint& fold,
                                                                   int first, int second, bool sparse) {
  if (fold.type != PointType::fold || !fold.located)
    throw input_error("fold curve: the starting point is not a located fold");
  const int n = system.dimension();
  const Vector v = fold.mode.real().normalized();
  auto fp = std::make_unique<FoldProblem>(system, fold.p, std::vector<int>{first, second}, v, v, sparse);
  Vector x(n + 2);
  x << fold.u, fold.p[first], fold.p[second];
  fp->accept(x);
  return {std::move(fp), std::move(x)};
}

template <typename ProblemT>
Branch run_curve(const System& system, ProblemT& problem, Vector x, int first, int second, const CurveOptions& options,
                 const char* kind) {
  constexpr bool hopf = std::is_same_v<ProblemT, HopfProblem>;
  const auto t0 = Clock::now();
  const int n = system.dimension();
  const bool sparse = use_sparse(system, options.eigen);
  Branch br;
  br.kind = kind;
  br.parameter_names = system.parameter_names();
  br.free_parameters = {first, second};
  Continuation cont(problem, curve_continuation(x, n, options, hopf), n);
  struct Tests {
    double omega = 0.0, l1 = NAN;
    int det_sign = 0;
    double bt = 0.0;  // fold curves: w^T B v
  };
  auto tests_at = [&](const CurvePoint& c) {
    Tests t;
    const Vector u = c.x.head(n), p = problem.parameters(c.x);
    if constexpr (std::is_same_v<ProblemT, HopfProblem>) {
      t.omega = problem.omega(c.x);
      auto [v, w] = problem.null_vectors(c.x);
      // F_u and B as the Hopf system evaluated them; one factorisation of F_u gives both
      // the sign of det F_u (zero-Hopf) and l1.
      const auto [fu, b] = problem.linearisation(c.x);
      LuSolver<double> lu;
      const bool regular = lu.factor(fu, sparse);
      t.det_sign = lu.sign_log_determinant().first;
      try {
        if (!regular) throw Singular("Lyapunov coefficient: F_u is singular at the Hopf point", "F_u");
        t.l1 = first_lyapunov_with(system, u, p, std::abs(t.omega), t.omega >= 0 ? v : CVector(v.conjugate()),
                                   t.omega >= 0 ? w : CVector(w.conjugate()), fu, b, lu, sparse);
      } catch (const NumericalError&) {
        t.l1 = NAN;
      }
    } else {
      auto [vg, wh] = problem.null_vectors(c.x);
      const Vector v = vg.head(n).normalized(), w = wh.head(n).normalized();
      t.bt = w.dot(system.mass(u, p) * v);
    }
    return t;
  };
  auto record = [&](const CurvePoint& c, const Tests& t) {
    br.u.push_back(c.x.head(n));
    br.p.push_back(problem.parameters(c.x));
    if (hopf) {
      br.omega.push_back(std::abs(t.omega));
      br.l1.push_back(t.l1);
    }
    br.step.push_back(c.step);
    br.newton_iterations.push_back(c.newton_iterations);
    br.unstable.push_back(-1);
  };
  auto special = [&](PointType type, const CurvePoint& c, const std::string& note) {
    const Vector pc = problem.parameters(c.x);
    if (pc[first] < options.continuation.parameter_min || pc[first] > options.continuation.parameter_max ||
        pc[second] < options.second_min || pc[second] > options.second_max)
      return;  // found in the step that left the range
    SpecialPoint sp;
    sp.type = type;
    sp.index = static_cast<int>(br.u.size()) - 1;
    sp.u = c.x.head(n);
    sp.p = problem.parameters(c.x);
    sp.located = true;
    sp.note = note;
    if constexpr (hopf) {
      sp.omega = std::abs(problem.omega(c.x));
      sp.l1 = tests_at(c).l1;
    }
    br.special.push_back(std::move(sp));
  };
  CurvePoint current = cont.start(std::move(x));
  Tests tc = tests_at(current);
  record(current, tc);
  bool stop = false;
  while (!stop) {
    if (static_cast<int>(br.u.size()) >= options.continuation.max_points) {
      br.stop_reason = StopReason::maximum_points;
      break;
    }
    auto next = cont.step(current);
    if (!next) {
      br.stop_reason = StopReason::step_below_minimum;
      break;
    }
    // Land exactly on the bound the step crossed.
    bool leaving = false;
    {
      const Vector pn = problem.parameters(next->x);
      struct Bound {
        int component;
        double value;
      };
      std::optional<Bound> crossed;
      if (pn[first] > options.continuation.parameter_max) crossed = Bound{n, options.continuation.parameter_max};
      else if (pn[first] < options.continuation.parameter_min) crossed = Bound{n, options.continuation.parameter_min};
      else if (pn[second] > options.second_max) crossed = Bound{n + 1, options.second_max};
      else if (pn[second] < options.second_min) crossed = Bound{n + 1, options.second_min};
      if (crossed) {
        leaving = true;
        if (auto at = land_on_bound(cont, current, *next, crossed->component, crossed->value)) next = std::move(at);
      }
    }
    Tests tn = tests_at(*next);
    const double h = next->step;
    const double tol = options.locate.tolerance;
    if (options.detect) {
      if constexpr (hopf) {
        // Approaching Bogdanov-Takens the frequency goes to zero. There the Hopf system has
        // a branch point (it meets the w = 0 solutions of the fold curve), so the curve
        // may cross to w < 0 or land on w = 0: either way, locate BT on the fold curve
        // through the last Hopf point, where w^T B v changes sign smoothly.
        if (tc.omega * tn.omega < 0 || std::abs(tn.omega) < 1e-6 * std::abs(tc.omega)) {
          stop = true;
          br.stop_reason = StopReason::bogdanov_takens;
          if (auto bt = bogdanov_takens_near(system, problem, current, first, second, h, options)) {
            bt->index = static_cast<int>(br.u.size()) - 1;
            br.special.push_back(std::move(*bt));
          } else {
            br.stop_reason = StopReason::bogdanov_takens_unlocated;
          }
          break;
        }
        if (!stop && std::isfinite(tc.l1) && std::isfinite(tn.l1) && tc.l1 * tn.l1 < 0) {
          auto at = locate_zero(cont, current, tc.l1, tn.l1, h, [&](const CurvePoint& c) { return tests_at(c).l1; },
                                tol);
          if (at) special(PointType::bautin, *at, "the first Lyapunov coefficient vanishes");
        }
        if (!stop && tc.det_sign != tn.det_sign && tc.det_sign != 0 && tn.det_sign != 0) {
          // A real eigenvalue crosses zero while the pair stays on the axis; bisect on the sign.
          const auto at = bisect_sign(
              cont, current, h, tc.det_sign,
              [&](const CurvePoint& q) { return jacobian_det_sign(system, q.x.head(n), problem.parameters(q.x), sparse); },
              tol);
          if (at) special(PointType::zero_hopf, *at, "a real eigenvalue crosses zero on the Hopf curve");
        }
      } else {
        if (tc.bt * tn.bt < 0) {
          auto at = locate_zero(cont, current, tc.bt, tn.bt, h, [&](const CurvePoint& c) { return tests_at(c).bt; },
                                tol);
          if (at) special(PointType::bogdanov_takens, *at, "w^T B v vanishes on the fold curve");
        }
      }
    }
    if (stop) break;
    const Vector pn = problem.parameters(next->x);
    // Requested values of the second parameter passed in this step, nearest first.
    if (!options.second_values.empty()) {
      const double a = problem.parameters(current.x)[second], b = pn[second];
      std::vector<double> passed;
      for (double v : options.second_values)
        if ((v - a) * (v - b) < 0) passed.push_back(v);
      std::sort(passed.begin(), passed.end(), [a](double l, double r) { return std::abs(l - a) < std::abs(r - a); });
      for (double v : passed) {
        auto at = cont.point_where(current, n + 1, v, /*tangent=*/false);
        if (at && cont.distance(at->x, current.x) <= 1.5 * h) {
          record(*at, tests_at(*at));
        } else {
          ++br.unlocated_requests;
        }
      }
    }
    record(*next, tn);
    if (options.progress) options.progress(static_cast<int>(br.u.size()) - 1, pn[first], pn[second]);
    if (leaving) {
      br.stop_reason = StopReason::parameter_bound;
      break;
    }
    current = std::move(*next);
    tc = tn;
  }
  br.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return br;
}

}  // namespace

Branch continue_hopf_curve(const System& system, const SpecialPoint& hopf, int first, int second,
                           const CurveOptions& options) {
  auto [problem, x] = hopf_curve_problem(system, hopf, first, second, use_sparse(system, options.eigen));
  return run_curve(system, *problem, std::move(x), first, second, options, "hopf_curve");
}

Branch continue_fold_curve(const System& system, const SpecialPoint& fold, int first, int second,
                           const CurveOptions& options) {
  auto [problem, x] = fold_curve_problem(system, fold, first, second, use_sparse(system, options.eigen));
  return run_curve(system, *problem, std::move(x), first, second, options, "fold_curve");
}

std::pair<double, double> curve_reach(const System& system, const SpecialPoint& start, int first, int second,
                                      const CurveOptions& options) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, options.eigen);
  auto reach = [&](auto& problem, const Vector& x, bool hopf) {
    const ContinuationOptions co = curve_continuation(x, n, options, hopf);
    const Vector t = curve_tangent(problem, x, nullptr, n, +1, &co.scale);  // |t / d| = 1
    const double lo[2] = {options.continuation.parameter_min, options.second_min};
    const double hi[2] = {options.continuation.parameter_max, options.second_max};
    std::pair<double, double> r{INFINITY, INFINITY};
    for (int sigma : {+1, -1}) {
      double& out = sigma > 0 ? r.first : r.second;
      for (int k = 0; k < 2; ++k) {
        const double rate = sigma * t[n + k];
        if (rate > 0 && std::isfinite(hi[k])) out = std::min(out, (hi[k] - x[n + k]) / rate);
        if (rate < 0 && std::isfinite(lo[k])) out = std::min(out, (lo[k] - x[n + k]) / rate);
      }
    }
    return r;
  };
  if (start.type == PointType::hopf) {
    auto [problem, x] = hopf_curve_problem(system, start, first, second, sparse);
    return reach(*problem, x, true);
  }
  auto [problem, x] = fold_curve_problem(system, start, first, second, sparse);
  return reach(*problem, x, false);
}

}  // namespace shimmy::analyse
