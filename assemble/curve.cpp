#include "assemble/curve.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace shimmy::assemble {

namespace {
/// Points so close that the slopes or the spline's second derivatives overflow (x = [0,
/// 1e-300, 2e-300]) give a curve that evaluates to infinity and NaN.
void check_finite_spline(const Curve& c) {
  for (std::size_t k = 0; k + 1 < c.x.size(); ++k) {
    const double h = c.x[k + 1] - c.x[k];
    const double slope = (c.y[k + 1] - c.y[k]) / h;
    if (!std::isfinite(slope) || !std::isfinite(c.second[k] * h * h) || !std::isfinite(c.second[k + 1] * h * h))
      throw std::invalid_argument("curve: points " + std::to_string(k + 1) + " and " + std::to_string(k + 2) +
                                  " are too close for their values (the spline through them is not finite)");
  }
}
}  // namespace

void fit(Curve& c) {
  const std::size_t n = c.x.size();
  if (n < 2 || c.y.size() != n) throw std::invalid_argument("curve: need at least two (x, y) points");
  // Bounded so that the spline's cubic terms stay finite (x = [-1e300, 0, 1e300] overflowed
  // into a NaN model that passed assembly).
  constexpr double k_largest = 1e15;
  for (std::size_t k = 0; k < n; ++k)
    if (!(std::abs(c.x[k]) <= k_largest && std::abs(c.y[k]) <= k_largest))
      throw std::invalid_argument("curve: point " + std::to_string(k + 1) +
                                  " is beyond 1e15 in x or y; expected values within 1e15");
  for (std::size_t k = 1; k < n; ++k)
    if (!(c.x[k] > c.x[k - 1])) throw std::invalid_argument("curve: x must be strictly increasing");
  // Natural spline: tridiagonal system for the second derivatives, zero at both ends.
  c.second.assign(n, 0.0);
  if (n == 2) {
    check_finite_spline(c);
    return;
  }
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
  check_finite_spline(c);
}

SlopeAt smallest_slope(const Curve& c) {
  SlopeAt out{std::numeric_limits<double>::infinity(), c.x.empty() ? 0.0 : c.x.front()};
  for (std::size_t k = 0; k + 1 < c.x.size(); ++k) {
    // With b = (x - x_k) / h and a = 1 - b: S' = (y_k+1 - y_k) / h + h / 6 ((3 b^2 - 1) M_k+1 -
    // (3 a^2 - 1) M_k), whose extremum inside is where S'' = a M_k + b M_k+1 vanishes.
    const double h = c.x[k + 1] - c.x[k], mk = c.second[k], mk1 = c.second[k + 1];
    auto slope = [&](double b) {
      const double a = 1.0 - b;
      return (c.y[k + 1] - c.y[k]) / h + h / 6.0 * ((3.0 * b * b - 1.0) * mk1 - (3.0 * a * a - 1.0) * mk);
    };
    std::vector<double> at{0.0, 1.0};
    if (mk != mk1) {
      const double b = mk / (mk - mk1);
      if (b > 0.0 && b < 1.0) at.push_back(b);
    }
    for (const double b : at)
      if (const double s = slope(b); s < out.slope) out = {s, c.x[k] + b * h};
  }
  return out;
}

}  // namespace shimmy::assemble
