#pragma once
/// \file Equilibrium branches with stability, detection and location of Hopf, fold and
/// branch points, first Lyapunov coefficients, and two-parameter continuation of Hopf and
/// fold curves with their codimension-two points.
///
/// Detection counts the unstable finite eigenvalues of (F_u, B) at both ends of every step
/// and bisects the step until each sub-interval holds one event, so no crossing is skipped
/// however large the step. Each point is then refined by Newton on a minimally augmented
/// system: for a Hopf point the complex bordered matrix
///     M = [ F_u - i w B   b ]        M [v; g] = [0; 1],   g(u, p, w) = 0 (2 real equations),
///         [ c^H           0 ]
/// and for a fold the real bordered matrix [F_u b; c^T 0]. Their Newton matrices are exact:
/// g_z = -w^H (dM/dz) v with w from the adjoint bordered system, and the second derivatives
/// come from the same templated residual (System::second_derivatives).

#include "analyse/continuation.h"

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

namespace shimmy::analyse {

class HopfProblem;

enum class PointType { hopf, fold, branch_point, bogdanov_takens, bautin, zero_hopf, cusp_or_unclassified };
[[nodiscard]] const char* label(PointType type);     // "HB", "LP", "BP", "BT", "GH", "ZH", "??"
[[nodiscard]] const char* describe(PointType type);  // "Hopf", "fold", ...

/// Why a branch or curve ended.
enum class StopReason {
  none,                      // still running, or not continued
  parameter_bound,           // landed on a bound of a free parameter
  maximum_points,            // ContinuationOptions::max_points reached
  step_below_minimum,        // the step fell below its minimum (a fold of the curve, a failure)
  user_event,                // BranchOptions::stop returned true
  bogdanov_takens,           // a Hopf curve's frequency vanished at a located BT point
  bogdanov_takens_unlocated  // the frequency vanished; the BT point could not be located
};
/// The words for it ("parameter bound", ...): what logs and branch files say.
[[nodiscard]] const char* describe(StopReason reason);
/// The reason these words describe; StopReason::none for words no reason has.
[[nodiscard]] StopReason stop_reason_from(std::string_view words);

/// A located special point.
struct SpecialPoint {
  PointType type = PointType::hopf;
  int index = 0;  // index of the branch point just before it
  Vector u;
  Vector p;                                                 // full parameter vector
  double omega = std::numeric_limits<double>::quiet_NaN();  // Hopf: angular frequency
  double l1 = std::numeric_limits<double>::quiet_NaN();     // Hopf: first Lyapunov coefficient
  int newton_iterations = 0;
  std::vector<double> newton_updates;  // scaled |dx| per Newton iteration of the refinement
  double scaled_residual = std::numeric_limits<double>::quiet_NaN();  // of the refinement's last iterate
  bool located = false;  // refined on the augmented system (false: detected only)
  /// The detecting step: the continued parameter lies in [bracket_lo, bracket_hi]. An
  /// unlocated point is known only by this bracket (its u and p are those of the nearer
  /// end of the step, not a location).
  double bracket_lo = std::numeric_limits<double>::quiet_NaN();
  double bracket_hi = std::numeric_limits<double>::quiet_NaN();
  CVector mode;  // critical eigenvector (Hopf: q with F_u q = i w B q)
  /// Hopf, as located: the left null vector p (p^H (F_u - i w B) = 0), for the curves
  /// through the point (their borders); empty otherwise. Not written to files.
  CVector adjoint_mode;
  std::string note;
};

/// A scalar recorded along a branch.
struct Monitor {
  std::string name;
  std::function<double(const Vector& u, const Vector& p)> function;
};

/// A continued branch: equilibria in one parameter, or a Hopf / fold curve in two.
struct Branch {
  std::string kind;  // "equilibrium", "hopf_curve", "fold_curve"
  std::vector<std::string> parameter_names;
  std::vector<int> free_parameters;  // indices into the parameter vector
  std::vector<Vector> u;
  std::vector<Vector> p;                // full parameter vector per point
  std::vector<double> omega;            // Hopf curves
  std::vector<double> l1;               // Hopf curves
  std::vector<CVector> eigenvalues;     // finite eigenvalues per point (possibly partial)
  std::vector<CVector> critical_modes;  // on request: eigenvector of the rightmost eigenvalue
  std::vector<int> unstable;
  std::vector<double> step;
  std::vector<int> newton_iterations;
  std::vector<std::string> monitor_names;
  std::vector<std::vector<double>> monitors;  // [point][monitor]
  std::vector<SpecialPoint> special;
  /// Eigenvalue-count changes seen only at the edge of an incomplete (sparse) spectrum,
  /// with no pair crossing the axis: not bifurcations, counted here.
  int discarded_events = 0;
  /// Curves: requested points (CurveOptions::second_values) that Newton could not locate.
  int unlocated_requests = 0;
  StopReason stop_reason = StopReason::none;
  double seconds = 0.0;
  int eigen_solves = 0;
};

struct BranchOptions {
  ContinuationOptions continuation;
  EigenOptions eigen;
  bool detect_hopf = true;
  bool detect_fold = true;
  bool detect_branch_points = true;
  bool lyapunov = true;
  bool store_eigenvalues = true;
  /// Also store, at every point, the eigenvector of the rightmost eigenvalue (the mode that
  /// loses or is closest to losing stability), for mode-shape views along the branch.
  bool store_critical_modes = false;
  int bisection_depth = 14;
  NewtonOptions locate{.max_iterations = 20, .tolerance = 1e-12, .residual_tolerance = 1e-10};
  std::vector<Monitor> monitors;
  /// User event: stop when it returns true for an accepted point.
  std::function<bool(const Vector& u, const Vector& p)> stop;
  /// Called after every accepted point with (point index, continued parameter value).
  std::function<void(int, double)> progress;
  /// Called with every special point as it is recorded (the point is final then: the
  /// branch keeps it as it is): on the branch's thread, or for a Hopf point located by a
  /// `defer`red task on the thread that ran it.
  std::function<void(const SpecialPoint&)> located;
  /// Hands a task to another thread: the location of a Hopf point (Newton on the Hopf
  /// system and l1), then `located`, while the branch goes on. A task no thread has started
  /// when the branch ends runs on the branch's thread; the branch returns after all of
  /// them, with its special points in the order they were detected. Empty: every location
  /// on the branch's thread.
  std::function<void(std::function<void()>)> defer;
  /// Initial direction in (u, parameter) space (n + 1 entries), e.g. from switch_branch;
  /// empty: along the parameter, in `continuation.direction`.
  Vector start_direction;
  /// InputError naming the first field out of its range (continue_equilibria checks).
  void validate() const;
};

/// Steady state for fixed parameters by damped Newton (dense or sparse LU).
NewtonResult solve_equilibrium(const System& system, Vector& u, const Vector& p, const NewtonOptions& options,
                               bool sparse);

/// Continues equilibria in parameter `parameter` from (u0, p), detecting and locating
/// Hopf, fold and branch points, with the spectrum at every point.
[[nodiscard]] Branch continue_equilibria(const System& system, const Vector& u0, const Vector& p, int parameter,
                                         const BranchOptions& options);

/// Where the other branch through a branch point starts: (u, p) displaced by `distance`
/// along the second kernel direction, and that direction (pass it as
/// BranchOptions::start_direction; its sign picks which half of the branch is followed).
struct BranchStart {
  Vector u, p, direction;
};
[[nodiscard]] BranchStart switch_branch(const System& system, const SpecialPoint& bp, int parameter,
                                        const Vector& tangent_here, double distance);

/// Refines a Hopf point in one free parameter from a guess (u, p) with eigenvalue
/// lambda ~ i w and eigenvector q. With `lyapunov`, also its first Lyapunov coefficient
/// (sp.l1, NaN with a note when it cannot be computed), from F_u and the null vectors of
/// Newton's last evaluation.
[[nodiscard]] SpecialPoint locate_hopf(const System& system, const Vector& u, const Vector& p, int parameter,
                                       Complex lambda, const CVector& q, const NewtonOptions& options,
                                       const EigenOptions& eigen, bool lyapunov = false);
/// Refines a fold in one free parameter from a guess with approximate null vector v.
[[nodiscard]] SpecialPoint locate_fold(const System& system, const Vector& u, const Vector& p, int parameter,
                                       const Vector& v, const NewtonOptions& options, const EigenOptions& eigen);

/// First Lyapunov coefficient at a Hopf point, F_u q = i w B q, with |q| = 1 and
/// p^H B q = 1 (negative: supercritical, positive: subcritical). B is taken at the point;
/// its dependence on u does not enter the normal form here.
[[nodiscard]] double first_lyapunov(const System& system, const Vector& u, const Vector& p, double omega,
                                    const CVector& q, const CVector& w, bool sparse);

/// Steps on curves are scaled arclengths in which each free parameter weighs by its range
/// (both bounds finite; else by its magnitude) and the states together by their
/// root-mean-square relative change (each by its magnitude, divided by sqrt(n)): a step of
/// 0.05 moves about 5 % of the ranges, whatever the units and however many states. The
/// curve is clipped exactly at the bound it leaves through (one Newton solve on the bound).
/// The largest step, a fifth of the ranges, is a cap rather than the control: where the
/// curve bends, the turn angle between tangents (max_turn) and the corrector's iterations
/// set the step, and the cubic predictor keeps a step of that size to one or two Newton
/// iterations. The first step, a tenth, is predicted along the tangent alone (and lands on
/// a requested value a tenth away). On the nose gear's map (--at-second every tenth of the
/// load range) the curves step from one requested load to the next where they are straight
/// and follow the bend of the boundary at light loads: 35 points instead of 74 with steps
/// of 0.02 to 0.05, the same points at the requested loads to 7e-10 (Newton's tolerance).
/// The turn allowed per step, 0.3 rad, is half as much again as an equilibrium branch's:
/// from the cubic predictor Broyden's corrector still converges on the Jacobian of the
/// point stepped from, and the gear's map takes 29 points instead of 35 (its longest curve
/// 11 instead of 16), the requested points the same to 1e-10; with steps that aim at 0.7
/// of the turn (Continuation::step), 28 and none rejected. The price is in the chords
/// between points where the boundary bends: at most 0.46 m/s in V from the curve (0.6 % of
/// the speed range; 0.14 m/s with 0.2 rad and the earlier steps), measured against a curve
/// of 1,790 points (--max-step 0.1 m/s).
[[nodiscard]] inline ContinuationOptions curve_steps() {
  ContinuationOptions o;
  o.initial_step = 0.1;
  o.max_step = 0.2;
  o.max_turn = 0.3;
  o.max_points = 2000;
  return o;
}
struct CurveOptions {
  ContinuationOptions continuation = curve_steps();
  // bounds apply to the first free parameter
  double second_min = -INFINITY;  // bounds of the second free parameter
  double second_max = INFINITY;
  /// Values of the second parameter at which the curve also gets a point located exactly
  /// (one Newton solve on that hyperplane each time a step passes one): the curve's own
  /// value there, to compare with a one-parameter run at that value, not an interpolation.
  std::vector<double> second_values;
  EigenOptions eigen;
  bool detect = true;  // BT, GH, ZH on Hopf curves; BT on fold curves
  NewtonOptions locate{.max_iterations = 20, .tolerance = 1e-12, .residual_tolerance = 1e-10};
  std::function<void(int, double, double)> progress;
  /// Called after every point, on the curve's thread: where the caller runs work that
  /// others wait for (JobPool::run_urgent: a branch's spectra while its curves go on).
  std::function<void()> after_point;
  /// InputError naming the first field out of its range (the curve drivers check).
  void validate() const;
};

/// What both curves through a located Hopf point or fold start from, computed once: the
/// point corrected onto the curve, its tangent, its tests and the curve problem's borders
/// there. Each direction builds its own problem from the borders (a Hopf curve's from the
/// start's problem, with F and its derivatives there: HopfProblem::linearised_at) and takes
/// the rest as it is: both then run as they would from their own start, without repeating
/// its solves (the null vectors, the start's Newton, the AD passes of F_u, l1), and on any
/// thread alike.
struct CurveStart {
  PointType type = PointType::hopf;  // of the point: the curve is of its kind
  int first = 0, second = 0;         // the free parameters
  Vector parameters;                 // the full parameter vector at the start
  Vector x;                          // the curve problem's unknowns (u, p_first, p_second[, w])
  Vector tangent;                    // oriented to increase p_first (direction +1)
  int newton_iterations = 0;
  CVector b, c;  // the borders (real for folds)
  // The tests at the start: w, l1 and the sign of det F_u (Hopf), w^T B v (folds).
  double omega = 0.0, l1 = std::numeric_limits<double>::quiet_NaN(), bt = 0.0;
  int det_sign = 0;
  /// A Hopf curve's problem as the start left it, linearised at x (read only, by both
  /// directions' threads); empty for folds.
  std::shared_ptr<const HopfProblem> linearised;
};
/// The start of the curves through a located Hopf point or fold (InputError for another
/// point; NumericalError or NoConvergence when the curve cannot start there). A Hopf point
/// with its adjoint mode gives the borders at once, and its l1 when the start does not move.
[[nodiscard]] CurveStart curve_start(const System& system, const SpecialPoint& point, int first, int second,
                                     const CurveOptions& options);
/// Continues the curve of `start` in the direction of options.continuation.direction.
[[nodiscard]] Branch continue_curve(const System& system, const CurveStart& start, const CurveOptions& options);

/// Continues a Hopf point in two parameters (the point's own and `second`).
[[nodiscard]] Branch continue_hopf_curve(const System& system, const SpecialPoint& hopf, int first, int second,
                                         const CurveOptions& options);
/// Continues a fold point in two parameters.
[[nodiscard]] Branch continue_fold_curve(const System& system, const SpecialPoint& fold, int first, int second,
                                         const CurveOptions& options);

/// How far the curves from a located Hopf point or fold run, in directions +1 and -1,
/// before they leave the box of `options`, extrapolated along the start tangent (scaled
/// arclength as the curves step it; +inf when no bound is ahead): a cost estimate to
/// continue the longest curves first, not a prediction of where they go.
[[nodiscard]] std::pair<double, double> curve_reach(const CurveStart& start, const CurveOptions& options);

}  // namespace shimmy::analyse
