#include "analyse/continuation.h"

#include "io/error.h"

#include <cmath>

namespace shimmy::analyse {
namespace {

/// [jac; t^T] as one square sparse matrix.
SparseMatrix bordered_with_row(const SparseMatrix& jac, const Vector& t) {
  const int m = static_cast<int>(jac.rows());
  const int k = static_cast<int>(jac.cols());
  std::vector<Eigen::Triplet<double, int>> triplets;
  triplets.reserve(jac.nonZeros() + k);
  for (int j = 0; j < k; ++j) {
    for (SparseMatrix::InnerIterator it(jac, j); it; ++it) triplets.emplace_back(it.row(), j, it.value());
    triplets.emplace_back(m, j, t[j]);
  }
  SparseMatrix a(m + 1, k);
  a.setFromTriplets(triplets.begin(), triplets.end());
  a.makeCompressed();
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

NewtonResult newton(Problem& problem, Vector& x, const NewtonOptions& options, const Vector* t, const Vector* x0) {
  NewtonResult result;
  LuSolver<double> lu;
  SparseMatrix jac;
  Vector r = extended_residual(problem, x, t, x0);
  if (!r.allFinite()) return result;
  result.residual_norm = r.norm();
  if (result.residual_norm <= options.residual_tolerance * 1e-3) {
    result.converged = true;  // already a solution (e.g. a located point handed on)
    return result;
  }
  for (int it = 0; it < options.max_iterations; ++it) {
    problem.jacobian(x, jac);
    const SparseMatrix a = t ? bordered_with_row(jac, *t) : jac;
    if (a.rows() != a.cols()) throw std::logic_error("newton: the problem is not square");
    if (!lu.factor(a, problem.sparse())) return result;
    Vector dx = lu.solve(Vector(-r));
    if (!dx.allFinite()) return result;
    double lambda = 1.0;
    Vector trial = x + dx;
    Vector rt = extended_residual(problem, trial, t, x0);
    if (options.damping) {
      // Halve the step while the residual grows (but accept a full step near convergence).
      while ((!rt.allFinite() || rt.norm() > r.norm() * (1.0 - 1e-4 * lambda)) && lambda > 1.0 / 64 &&
             r.norm() > options.residual_tolerance) {
        lambda *= 0.5;
        trial = x + lambda * dx;
        rt = extended_residual(problem, trial, t, x0);
      }
    }
    if (!rt.allFinite()) return result;
    x = trial;
    r = rt;
    ++result.iterations;
    const double step = lambda * dx.norm();
    result.update_norms.push_back(step);
    result.residual_norm = r.norm();
    const double scale = 1.0 + x.norm();
    if (step <= options.tolerance * scale && result.residual_norm <= options.residual_tolerance * 10.0) {
      result.converged = true;
      return result;
    }
    // Round-off floor: the residual is met and the last update was already tiny.
    if (result.residual_norm <= options.residual_tolerance && step <= 1e-6 * scale) {
      result.converged = true;
      return result;
    }
  }
  return result;
}

Vector curve_tangent(Problem& problem, const Vector& x, const Vector* previous, int component, int direction) {
  SparseMatrix jac;
  problem.jacobian(x, jac);
  const int k = problem.unknowns();
  Vector seed;
  if (previous) {
    seed = *previous;
  } else {
    seed = Vector::Zero(k);
    seed[component] = 1.0;
  }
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
  if (tangent.size() == 0) throw numerical_error("continuation: the Jacobian has no one-dimensional kernel here");
  tangent.normalize();
  if (previous) {
    if (tangent.dot(*previous) < 0) tangent = -tangent;
  } else if (tangent[component] * direction < 0) {
    tangent = -tangent;
  }
  return tangent;
}

Continuation::Continuation(Problem& problem, ContinuationOptions options, int parameter_component)
    : problem_(problem), options_(options), component_(parameter_component), h_(options.initial_step) {
  if (problem.unknowns() != problem.equations() + 1)
    throw std::logic_error("continuation: a curve problem needs one more unknown than equations");
}

bool Continuation::out_of_bounds(const Vector& x) const {
  return x[component_] < options_.parameter_min || x[component_] > options_.parameter_max;
}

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
      axis = curve_tangent(problem_, x0, nullptr, component_, options_.direction);
      r = newton(problem_, x, options_.newton, &axis, &x0);
    } catch (const NumericalError&) {
    }
  }
  if (!r.converged)
    throw numerical_error("continuation: Newton did not converge at the starting point (residual {:.3g})",
                          r.residual_norm);
  problem_.accept(x);
  CurvePoint p;
  p.tangent = curve_tangent(problem_, x, direction ? &axis : nullptr, component_, options_.direction);
  p.x = std::move(x);
  p.newton_iterations = r.iterations;
  return p;
}

std::optional<CurvePoint> Continuation::point_at(const CurvePoint& from, double s) {
  const Vector predicted = from.x + s * from.tangent;
  Vector x = predicted;
  const NewtonResult r = newton(problem_, x, options_.newton, &from.tangent, &predicted);
  if (!r.converged) return std::nullopt;
  CurvePoint p;
  p.tangent = curve_tangent(problem_, x, &from.tangent, component_, options_.direction);
  p.x = std::move(x);
  p.step = s;
  p.newton_iterations = r.iterations;
  return p;
}

std::optional<CurvePoint> Continuation::step(const CurvePoint& from) {
  while (h_ >= options_.min_step) {
    auto p = point_at(from, h_);
    // Reject corrections that jumped: the new tangent must not reverse or turn sharply.
    if (p && p->tangent.dot(from.tangent) > 0.5 && (p->x - from.x).norm() < 2.0 * h_) {
      problem_.accept(p->x);
      const double used = h_;
      if (p->newton_iterations <= options_.fast_iterations)
        h_ = std::min(options_.max_step, 1.5 * h_);
      else if (p->newton_iterations >= options_.slow_iterations)
        h_ = std::max(options_.min_step, 0.5 * h_);
      p->step = used;
      return p;
    }
    h_ *= 0.5;
  }
  return std::nullopt;
}

}  // namespace shimmy::analyse
