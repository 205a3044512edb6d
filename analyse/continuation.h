#pragma once
/// \file Newton's method and pseudo-arclength continuation for generic problems.
///
/// A `Problem` is H: R^k -> R^m with an exact Jacobian. With k = m it is a point problem
/// (an equilibrium, a Hopf or fold point) solved by damped Newton; with k = m + 1 it defines
/// a curve (an equilibrium branch, a Hopf or fold curve) followed by pseudo-arclength
/// continuation. Equilibria, minimally augmented Hopf and fold systems all implement it.

#include "analyse/linear_algebra.h"

#include <functional>

namespace shimmy::analyse {

class Problem {
 public:
  virtual ~Problem() = default;
  [[nodiscard]] virtual int equations() const = 0;
  [[nodiscard]] virtual int unknowns() const = 0;
  virtual void residual(const Vector& x, Vector& r) = 0;
  /// m x k Jacobian.
  virtual void jacobian(const Vector& x, SparseMatrix& jac) = 0;
  [[nodiscard]] virtual bool sparse() const = 0;
  /// Called after a point is accepted (minimally augmented systems refresh their borders).
  virtual void accept(const Vector& /*x*/) {}
};

struct NewtonOptions {
  int max_iterations = 12;
  double tolerance = 1e-10;      // on the scaled update |dx| / (1 + |x|)
  double residual_tolerance = 1e-9;
  bool damping = true;           // halve the step while the residual grows
};

struct NewtonResult {
  bool converged = false;
  int iterations = 0;
  double residual_norm = 0.0;
  std::vector<double> update_norms;  // |dx| per iteration, for convergence-rate checks
};

/// Damped Newton on a square problem, or on a curve problem closed by one extra linear
/// equation t^T (x - x0) = 0 when `t` is given (the pseudo-arclength corrector).
NewtonResult newton(Problem& problem, Vector& x, const NewtonOptions& options, const Vector* t = nullptr,
                    const Vector* x0 = nullptr);

struct ContinuationOptions {
  double initial_step = 0.01;
  double min_step = 1e-8;
  double max_step = 0.1;
  int max_points = 500;
  /// Stop when the continued parameter (component `parameter_component` of x) leaves
  /// [min, max].
  double parameter_min = -INFINITY;
  double parameter_max = INFINITY;
  /// Initial direction: +1 increases the parameter, -1 decreases it.
  int direction = +1;
  NewtonOptions newton;
  /// Newton iterations below which the step grows, above which it shrinks.
  int fast_iterations = 3;
  int slow_iterations = 6;
};

/// A point on a curve with its unit tangent.
struct CurvePoint {
  Vector x;
  Vector tangent;
  double step = 0.0;   // arclength from the previous point
  int newton_iterations = 0;
};

/// Unit tangent of the curve at x (kernel of the m x (m+1) Jacobian), oriented along `previous`
/// (or with positive component `component` when no previous tangent is given).
[[nodiscard]] Vector curve_tangent(Problem& problem, const Vector& x, const Vector* previous, int component,
                                   int direction);

/// Pseudo-arclength stepper: predicts along the tangent, corrects with Newton, adapts the step.
class Continuation {
 public:
  Continuation(Problem& problem, ContinuationOptions options, int parameter_component);

  /// Starts from a point that satisfies H(x) ~ 0. It is corrected on the hyperplane through
  /// x orthogonal to `direction` (default: the continued parameter's axis), and the first
  /// tangent is oriented along `direction` (default: the options' parameter direction).
  CurvePoint start(Vector x, const Vector* direction = nullptr);
  /// One step from `from`; empty when the step fell below min_step.
  std::optional<CurvePoint> step(const CurvePoint& from);
  /// A corrected point at arclength `s` along the tangent of `from` (for locating events
  /// between two points); no step adaptation.
  std::optional<CurvePoint> point_at(const CurvePoint& from, double s);
  [[nodiscard]] double current_step() const { return h_; }
  [[nodiscard]] const ContinuationOptions& options() const { return options_; }
  [[nodiscard]] bool out_of_bounds(const Vector& x) const;

 private:
  Problem& problem_;
  ContinuationOptions options_;
  int component_;
  double h_;
};

}  // namespace shimmy::analyse
