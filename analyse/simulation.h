#pragma once
/// \file Time simulation of B(u, p) u' = F(u, p) with SUNDIALS IDA (variable-order,
/// variable-step BDF with error control), and the classification of a run as decaying,
/// growing, settling on a limit cycle, or marginal.
///
/// The algebraic components (zero columns of B: Lagrange and Euler multipliers) are
/// excluded from IDA's error test, the standard treatment of index-2 and index-3
/// mechanical systems in BDF codes; positions and velocities are error-controlled. The
/// Newton matrix is exact: dF/du from the AD Jacobian.

#include "analyse/system.h"

#include <functional>
#include <string>

namespace shimmy::analyse {

struct SimulationOptions {
  double t_end = 1.0;
  double output_interval = 0.01;
  double rtol = 1e-7;
  double atol = 1e-9;
  double algebraic_atol = 1.0;  // relative to 1 + |u0| for multipliers (not error-tested)
  double max_step = 0.0;  // 0: IDA's choice
  long max_steps = 1000000;
  /// Highest BDF order (0: IDA's 5). Orders above 2 are not A-stable: lightly damped
  /// high-frequency modes (a flexible body's kHz modes) then force tiny steps; BDF2 steps
  /// over them, damping them numerically.
  int max_order = 0;
  std::function<void(double)> progress;  // called with t at every output
};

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
  double frequency_hz = 0.0;  // from zero crossings in the last fifth
};

/// Classifies the deviation s(t) = u_k(t) - reference (one component).
[[nodiscard]] Classification classify(const Trajectory& run, int component, double reference);

}  // namespace shimmy::analyse
