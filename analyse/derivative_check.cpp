#include "analyse/derivative_check.h"

#include "io/check.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace shimmy::analyse {

std::string DerivativeCheck::describe() const {
  if (row < 0) return "no entries";
  return fmt::format("entry ({}, {}): analytic {:.10g}, central differences {:.10g}, error {:.3g} of its row's scale",
                     row, col, analytic, numeric, max_error);
}

DerivativeCheck check_derivatives(const std::function<Vector(const Vector&)>& f, const Vector& x,
                                  const Matrix& analytic, const DerivativeCheckOptions& options) {
  const Index m = x.size();
  DerivativeCheck out;
  out.numeric_jacobian.resize(analytic.rows(), m);
  for (Index j = 0; j < m; ++j) {
    const double typical = options.typical.size() == m ? options.typical[j] : 1.0;
    const double h = options.relative_step * (std::abs(x[j]) + typical);
    Vector a = x, b = x;
    a[j] += h;
    b[j] -= h;
    const Vector fa = f(a), fb = f(b);
    SHIMMY_CHECK(fa.size() == analytic.rows() && fb.size() == analytic.rows(),
                 "check_derivatives: f has {} values, the analytic Jacobian {} rows", fa.size(), analytic.rows());
    out.numeric_jacobian.col(j) = (fa - fb) / (a[j] - b[j]);
  }
  // No variables (a model without parameters): nothing to check, and nothing wrong.
  for (Index i = 0; i < analytic.rows() && m > 0; ++i) {
    const double scale =
        std::max({analytic.row(i).cwiseAbs().maxCoeff(), out.numeric_jacobian.row(i).cwiseAbs().maxCoeff(),
                  std::numeric_limits<double>::min()});
    for (Index j = 0; j < m; ++j) {
      const double e = std::abs(analytic(i, j) - out.numeric_jacobian(i, j)) / scale;
      if (!(e <= out.max_error)) {  // NaN counts as the worst
        out.max_error = std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
        out.row = i;
        out.col = j;
        out.analytic = analytic(i, j);
        out.numeric = out.numeric_jacobian(i, j);
      }
    }
  }
  out.ok = out.max_error <= options.tolerance;
  return out;
}

JacobianCheck check_jacobian(const System& system, const Vector& u, const Vector& p,
                             const DerivativeCheckOptions& options) {
  SparseMatrix fu;
  Matrix fp;
  system.jacobian(u, p, fu, &fp);
  JacobianCheck out;
  out.fu = check_derivatives(
      [&](const Vector& x) {
        Vector f;
        system.residual(x, p, f);
        return f;
      },
      u, Matrix(fu), options);
  DerivativeCheckOptions po = options;
  po.typical = Vector();  // parameters: their own magnitude plus one
  out.fp = check_derivatives(
      [&](const Vector& q) {
        Vector f;
        system.residual(u, q, f);
        return f;
      },
      p, fp, po);
  return out;
}

}  // namespace shimmy::analyse
