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
  /// Whether a residual costs a small fraction of a Jacobian (an equilibrium's F against
  /// its AD Jacobian, 18 passes on the nose gear; a Hopf system's residual by iterative
  /// refinement, a few F_u v against F_u, its factors and second derivatives). Newton then
  /// keeps its factors while the iterates contract fast (the simplified, or chord, Newton
  /// method, with Broyden's updates), and continuation corrects with the Jacobian of the
  /// point it steps from, which the problem should keep (`jacobian` at the same x a second
  /// time costs nothing).
  [[nodiscard]] virtual bool residual_is_cheap() const { return false; }
  /// The Jacobian at x extrapolated to first order along the step from `previous`:
  /// J(x) + ahead (J(x) - J(previous)), for a corrector that keeps its factors for a point
  /// `ahead` steps further on; the Jacobian at x where the problem does not keep both.
  virtual void jacobian_ahead(const Vector& x, const Vector& /*previous*/, double /*ahead*/, SparseMatrix& jac) {
    jacobian(x, jac);
  }
};

namespace detail {
/// InputError "<options> options: <field> = <value>: expected <expected>" unless ok.
void require_option(bool ok, const char* options, const char* field, double value, const char* expected);
}  // namespace detail

/// Newton's convergence tests are scaled, so that they hold on models whose unknowns span
/// many orders of magnitude (rotations of 1e-4 rad beside multipliers of 1e5 N):
/// - the update, component by component: max_j |dx_j| / (|x_j| + 1) <= tolerance;
/// - the residual, equation by equation, against the size of its own terms:
///   max_i |r_i| / s_i <= residual_tolerance with s_i = sum_j |J_ij| (|x_j| + 1) (the
///   row scale; see `row_scales`). A force balance of 1e5 N is then met to 1e-10 of its
///   terms, not to 1e-10 N, which round-off cannot reach.
struct NewtonOptions {
  int max_iterations = 12;           // Jacobians; the simplified method's iterations: four times as many
  double tolerance = 1e-10;          // scaled update
  double residual_tolerance = 1e-9;  // scaled residual
  bool damping = true;               // halve the step while the scaled residual grows
  /// The simplified method (kept factors, Broyden-updated) where the problem's residual is
  /// cheap; false: a Jacobian at every iterate (quadratic convergence, for checking one).
  bool simplified = true;
  /// InputError naming the first field out of its range (newton() checks its options).
  void validate() const;
};

struct NewtonResult {
  bool converged = false;
  int iterations = 0;
  int jacobians = 0;                 // Jacobians factored (fewer than iterations in the simplified method)
  bool frozen_factors = false;       // the factors handed back are of a Jacobian older than the last iterate but one
  double residual_norm = 0.0;        // |r| (2-norm, unscaled) at the last iterate
  double scaled_residual = 0.0;      // max_i |r_i| / s_i at the last iterate
  std::vector<double> update_norms;  // scaled update per iteration, for convergence-rate checks
};

/// Row scales s_i = sum_j |A_ij| (|x_j| + 1) of a Jacobian A at x: the size of the terms
/// of equation i (1 for an empty row).
[[nodiscard]] Vector row_scales(const SparseMatrix& a, const Vector& x);
/// max_i |r_i| / s_i.
[[nodiscard]] double scaled_norm(const Vector& r, const Vector& scales);

/// Damped Newton on a square problem, or on a curve problem closed by one extra linear
/// equation t^T (x - x0) = 0 when `t` is given (the pseudo-arclength corrector).
/// With `last_factors`, the factors of the last Newton matrix are handed back (valid when
/// at least one iteration was taken): continuation takes the new tangent from them.
///
/// For a problem whose residual is cheap (`Problem::residual_is_cheap`), Newton is
/// simplified: the factors are kept while each update is less than half the previous one
/// and the residual falls, and refreshed at the current iterate otherwise. The steps with
/// kept factors are Broyden's (rank-one updates of the kept inverse, from the steps taken
/// with it), which contract superlinearly where the plain chord step contracts linearly,
/// and the iterate is accepted when Broyden's next step is below the tolerance. `frozen_at`
/// then names the point whose Jacobian serves first (the point a continuation steps from,
/// which the problem holds already); without it, the first Jacobian is at x.
/// With `frozen_behind` as well (the point `frozen_at` was stepped from) and `frozen_ahead`
/// > 0, the first Jacobian is extrapolated that far along the step (Problem::jacobian_ahead):
/// the chord iterations then contract about as the square of the step, not as the step.
NewtonResult newton(Problem& problem, Vector& x, const NewtonOptions& options, const Vector* t = nullptr,
                    const Vector* x0 = nullptr, LuSolver<double>* last_factors = nullptr,
                    const Vector* frozen_at = nullptr, const Vector* frozen_behind = nullptr,
                    double frozen_ahead = 0.0);

/// Steps are arclengths in scaled unknowns y_j = x_j / d_j, with d = `scale` (empty: all
/// ones). Giving each unknown its natural size (a parameter its range, a multiplier its
/// magnitude) makes the steps follow the curve in the quantities that matter instead of
/// in the largest raw numbers.
struct ContinuationOptions {
  double initial_step = 0.01;
  double min_step = 1e-8;
  double max_step = 0.1;
  /// Largest angle [rad] between successive (scaled) tangents. Steps aim at 0.7 of it (a
  /// step that turns more is shortened, one that turns less and converges fast grows).
  double max_turn = 0.2;
  Vector scale;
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
  /// InputError naming the first field out of its range (Continuation checks its options).
  void validate() const;
};

/// A point on a curve with its unit tangent.
struct CurvePoint {
  Vector x;
  Vector tangent;     // unit in the scaled unknowns: |t / d| = 1
  double step = 0.0;  // scaled arclength from the previous point
  int newton_iterations = 0;
  int jacobians = 0;        // the corrector's Jacobians (simplified Newton: 1 unless it refreshed)
  bool simplified = false;  // corrected by the simplified Newton method
  /// The Taylor coefficients here of the Hermite cubic through this point and the one it
  /// was stepped from (empty at a curve's start): steps from here predict along
  /// x + s t + s^2 c2 + s^3 c3.
  Vector c2, c3;
  Vector previous;  // the point stepped from (empty at a curve's start)
  /// The sign of det [J; tangent^T] at x when the tangent's own factorisation gave it
  /// (curve_tangent); 0 when not known (a tangent from the corrector's factors).
  int det_sign = 0;
};

/// Unit tangent of the curve at x (kernel of the m x (m+1) Jacobian), oriented along `previous`
/// (or with positive component `component` when no previous tangent is given).
/// With `scale` (d), the kernel is normalised in the scaled unknowns: |t / d| = 1.
/// With `det_sign`, the sign of det [J; t^T] at x, from the same factors: det [J; q^T] is
/// c (q . k) for the kernel direction k, so its sign for the seed q the tangent was solved
/// with, times the sign of q . t, is that for t (a branch's branch-point test).
[[nodiscard]] Vector curve_tangent(Problem& problem, const Vector& x, const Vector* previous, int component,
                                   int direction, const Vector* scale = nullptr, int* det_sign = nullptr);

/// Pseudo-arclength stepper: predicts along the tangent, corrects with Newton, adapts the step.
class Continuation {
 public:
  Continuation(Problem& problem, ContinuationOptions options, int parameter_component);

  /// Starts from a point that satisfies H(x) ~ 0. It is corrected on the hyperplane through
  /// x orthogonal to `direction` (default: the continued parameter's axis), and the first
  /// tangent is oriented along `direction` (default: the options' parameter direction).
  CurvePoint start(Vector x, const Vector* direction = nullptr);
  /// Starts from a point `start` already gave (its x, tangent and Newton count), for
  /// another direction: the tangent is oriented as `start` orients it for this one.
  [[nodiscard]] CurvePoint start_at(CurvePoint p) const;
  /// One step from `from`; empty when the step fell below min_step. A step whose cubic
  /// predictor turns more than max_turn is shortened to the one that would turn 0.7 of it
  /// before its correction; a corrected step that turns more than max_turn is shortened
  /// likewise, to at most half of it; a correction that fails or jumps halves the step.
  /// At min_step a sharp step is accepted.
  std::optional<CurvePoint> step(const CurvePoint& from);
  /// A corrected point at arclength `s` along the tangent of `from` (for locating events
  /// between two points); no step adaptation.
  std::optional<CurvePoint> point_at(const CurvePoint& from, double s);
  /// The corrected point where component `c` equals `value`, predicted along the tangent of
  /// `from` and corrected by Newton on the hyperplane x_c = value (one solve, where a
  /// search along the arclength takes several); empty when Newton fails there or the curve
  /// is tangent to the hyperplane. Without `tangent` the point's tangent is left empty (a
  /// point only recorded, not stepped from: one Jacobian less).
  std::optional<CurvePoint> point_where(const CurvePoint& from, int c, double value, bool tangent = true);
  /// The predictor from `from` at scaled arclength s: along the tangent, or along the cubic
  /// through `from` and its predecessor when it has one.
  [[nodiscard]] Vector predict(const CurvePoint& from, double s) const;
  [[nodiscard]] double current_step() const { return h_; }
  /// The angle [rad] the curve turns over the arclength s from `from`, by the tangent of its
  /// cubic predictor (0 at a curve's start, where there is no cubic yet).
  [[nodiscard]] double predicted_turn(const CurvePoint& from, double s) const;
  /// The angle [rad] between the (scaled) tangents of two points.
  [[nodiscard]] double turn(const CurvePoint& a, const CurvePoint& b) const;
  /// Adapts the step after `to`, reached from `from` over the arclength `used` (by `step`,
  /// or by `point_where` onto a requested hyperplane): halved after a slow correction;
  /// after a fast one that turned less than 0.7 of max_turn, grown towards the step that
  /// would turn that much (the turn taken as proportional to the step), by half at most.
  void adapt_step(const CurvePoint& from, const CurvePoint& to, double used);
  [[nodiscard]] const ContinuationOptions& options() const { return options_; }
  [[nodiscard]] bool out_of_bounds(const Vector& x) const;
  /// Scaled distance |(a - b) / d| between two points.
  [[nodiscard]] double distance(const Vector& a, const Vector& b) const;
  /// The row r of the corrector's hyperplane r^T (x - x_pred) = 0 that is orthogonal to
  /// the tangent t in the scaled unknowns: r = t / d^2.
  [[nodiscard]] Vector arclength_row(const Vector& t) const;
  /// Scale d of the unknowns (all ones when none was given).
  [[nodiscard]] const Vector& scale() const { return d_; }

 private:
  /// How far ahead of `from` (in its own step) a corrector's frozen Jacobian is wanted at
  /// arclength s: 0 where `from` has no predecessor.
  [[nodiscard]] double ahead(const CurvePoint& from, double s) const;
  /// The unit tangent at a corrected x, oriented along `previous`: from the factors of the
  /// corrector's last matrix when it took a step, else from a fresh Jacobian (throws
  /// NumericalError at a singular point of the curve).
  Vector corrected_tangent(const LuSolver<double>& factors, int iterations, const Vector& x, const Vector& previous,
                           int* det_sign);

  Problem& problem_;
  ContinuationOptions options_;
  int component_;
  double h_;
  Vector d_;
};

}  // namespace shimmy::analyse
