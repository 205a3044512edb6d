#include "assemble/curve.h"

#include <stdexcept>

namespace shimmy::assemble {

void fit(Curve& c) {
  const std::size_t n = c.x.size();
  if (n < 2 || c.y.size() != n) throw std::invalid_argument("curve: need at least two (x, y) points");
  for (std::size_t k = 1; k < n; ++k)
    if (!(c.x[k] > c.x[k - 1])) throw std::invalid_argument("curve: x must be strictly increasing");
  // Natural spline: tridiagonal system for the second derivatives, zero at both ends.
  c.second.assign(n, 0.0);
  if (n == 2) return;
  std::vector<double> sub(n, 0.0), diag(n, 1.0), sup(n, 0.0), rhs(n, 0.0);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = c.x[k] - c.x[k - 1], h1 = c.x[k + 1] - c.x[k];
    sub[k] = h0 / 6.0;
    diag[k] = (h0 + h1) / 3.0;
    sup[k] = h1 / 6.0;
    rhs[k] = (c.y[k + 1] - c.y[k]) / h1 - (c.y[k] - c.y[k - 1]) / h0;
  }
  for (std::size_t k = 1; k < n; ++k) {  // Thomas algorithm
    const double m = sub[k] / diag[k - 1];
    diag[k] -= m * sup[k - 1];
    rhs[k] -= m * rhs[k - 1];
  }
  c.second[n - 1] = rhs[n - 1] / diag[n - 1];
  for (std::size_t k = n - 1; k-- > 0;) c.second[k] = (rhs[k] - sup[k] * c.second[k + 1]) / diag[k];
}

}  // namespace shimmy::assemble
