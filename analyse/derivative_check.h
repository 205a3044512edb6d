#pragma once
/// \file Derivatives checked against central differences (after Ceres' GradientChecker):
/// the one tool every Jacobian test uses, so that each states what it checks and how well,
/// and a failure names the entry, both values and the error.
///
/// Each column j is differenced with the step h_j = relative_step (|x_j| + typical_j), and
/// each entry's error is measured against the scale of its row, max_k |J_ik| (the largest
/// of the analytic and the differenced row): a gear's residual rows span 1e-4 to 1e5, and an
/// error relative to the whole matrix would hide the small rows, one relative to the entry
/// would flag round-off in entries that are zero up to it.

#include "analyse/system.h"

#include <functional>
#include <string>

namespace shimmy::analyse {

struct DerivativeCheckOptions {
  double relative_step = 1e-6;
  double tolerance = 1e-7;    ///< on the row-relative error of every entry
  Vector typical = Vector();  ///< per variable, added to |x_j| in its step (empty: 1)
};

struct DerivativeCheck {
  bool ok = true;
  double max_error = 0.0;    ///< the worst row-relative error
  Index row = -1, col = -1;  ///< where it is
  double analytic = 0.0, numeric = 0.0;
  Matrix numeric_jacobian;
  /// "entry (i, j): analytic a, central differences n, error e of its row's scale s (tolerance t)".
  [[nodiscard]] std::string describe() const;
};

/// Compares `analytic` (n x m) with central differences of f: R^m -> R^n at x.
[[nodiscard]] DerivativeCheck check_derivatives(const std::function<Vector(const Vector&)>& f, const Vector& x,
                                                const Matrix& analytic, const DerivativeCheckOptions& options = {});

/// A system's F_u and F_p at (u, p), each against differences of its residual.
struct JacobianCheck {
  DerivativeCheck fu;
  DerivativeCheck fp;
  [[nodiscard]] bool ok() const { return fu.ok && fp.ok; }
};
[[nodiscard]] JacobianCheck check_jacobian(const System& system, const Vector& u, const Vector& p,
                                           const DerivativeCheckOptions& options = {});

}  // namespace shimmy::analyse
