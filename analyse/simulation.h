#pragma once
/// \file Time simulation of B(u, p) u' = F(u, p) with SUNDIALS IDA (variable-order,
/// variable-step BDF with error control), and the classification of a run as decaying,
/// growing, settling on a limit cycle, or marginal.
///
/// The algebraic components (zero columns of B: Lagrange and Euler multipliers) are
/// excluded from IDA's error test, the standard treatment of index-2 and index-3
/// mechanical systems in BDF codes; positions and velocities are error-controlled. The
/// Newton matrix is exact: dF/du from the AD Jacobian, factored by KLU (sparse LU).

#include "analyse/system.h"

#include <cmath>
#include <cstddef>
#include <functional>
#include <string>

namespace shimmy::analyse {

struct SimulationOptions {
  double t_end = 1.0;
  double output_interval = 0.01;
  double rtol = 1e-7;
  double atol = 1e-9;
  double algebraic_atol = 1.0;  // relative to 1 + |u0| for multipliers (not error-tested)
  double max_step = 0.0;        // 0: IDA's choice
  long max_steps = 1000000;
  /// Highest BDF order (0: IDA's 5). Orders above 2 are not A-stable: lightly damped
  /// high-frequency modes (a flexible body's kHz modes) then force tiny steps; BDF2 steps
  /// over them, damping them numerically.
  int max_order = 0;
  std::function<void(double)> progress;  // called with t at every output
  /// Called with (t, u) at t = 0 and at every output; with `keep_states` false the
  /// trajectory then stores nothing but the counts, so that memory does not grow with t_end.
  std::function<void(double, const Vector&)> on_output;
  bool keep_states = true;
  /// InputError naming the first field out of its range (simulate checks its options).
  void validate() const;
};

/// The number of outputs of a run, t = 0 included: what `on_output` will be called with.
[[nodiscard]] std::size_t output_count(const SimulationOptions& options);

struct Trajectory {
  std::vector<double> t;
  std::vector<Vector> u;
  long steps = 0;
  long residual_evaluations = 0;
  long jacobian_evaluations = 0;
  double seconds = 0.0;
};

/// Integrates from (u0, u0') at t = 0. u0' must be consistent to first order (for a start
/// along an eigenvector q with eigenvalue lambda: u0 = u* + eps Re q, u0' = eps Re(lambda q)).
[[nodiscard]] Trajectory simulate(const System& system, const Vector& u0, const Vector& up0, const Vector& p,
                                  const SimulationOptions& options);

/// Moves u onto the system's algebraic equations (the zero rows of B: a mechanical model's
/// constraints, at position and velocity level in the stabilised form) by the least change
/// of its differential components, each weighed by |u_j| + 1 (Gauss-Newton, minimum norm).
/// A start along a mode, u* + a Re q, meets the constraints to first order only: IDA failed
/// at t = 0 on the O(a^2) remainder from a = 3e-3 rad on. With `reference` (the
/// equilibrium the start perturbs), the algebraic equations are met as well as there: their
/// residual at the reference, Newton's tolerance, is kept rather than removed, which would
/// move the stiff modal coordinates by that much (a nose gear run took twice the steps).
/// A start that meets them to 1e-8 of their terms already is left as it is (0 iterations).
/// Returns the iterations taken; NumericalError when the equations cannot be met (redundant
/// constraints).
int project_onto_constraints(const System& system, Vector& u, const Vector& p, const Vector* reference = nullptr);

/// u' for a state whose multipliers are consistent: B_dd u'_d = F_d on the differential
/// components, zero on the algebraic ones.
[[nodiscard]] Vector derivative_guess(const System& system, const Vector& u, const Vector& p);

/// Whether a component is differential (a nonzero column of B at (u, p)).
[[nodiscard]] std::vector<bool> differential_components(const System& system, const Vector& u, const Vector& p);

enum class Behaviour { decaying, growing, limit_cycle, marginal };
[[nodiscard]] const char* describe(Behaviour b);

struct Classification {
  Behaviour behaviour = Behaviour::marginal;
  double growth = 1.0;        // peak amplitude in the last fifth / in the first fifth
  double amplitude = 0.0;     // peak amplitude in the last fifth
  double frequency_hz = NAN;  // from zero crossings in the last fifth; NaN: fewer than three there (not measured)
  bool settled = false;       // the last two fifths' peaks within 5 % of each other
};

/// Classifies the deviation s(t) = u_k(t) - reference (one component).
[[nodiscard]] Classification classify(const Trajectory& run, int component, double reference);

/// The same classification from samples given one at a time, of a run whose sample count
/// is known in advance (output_count): peaks of the first, fourth and last fifths and the
/// zero crossings of the last, in constant memory.
class StreamingClassifier {
 public:
  StreamingClassifier(std::size_t n_samples, double reference);
  void add(double t, double value);
  [[nodiscard]] Classification result() const;

 private:
  std::size_t samples_;
  double reference_;
  std::size_t window_;
  std::size_t seen_ = 0;
  double first_ = 0.0, fourth_ = 0.0, last_ = 0.0;
  int crossings_ = 0;
  double t_first_ = NAN, t_last_ = NAN;
  double previous_t_ = 0.0, previous_ = 0.0;
};

}  // namespace shimmy::analyse
