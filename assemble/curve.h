#pragma once
/// \file A tabulated curve y(x) (a spring's force against deflection, a damper's force against
/// rate) as a natural cubic spline, C2 inside and extrapolated linearly (C1) at the ends,
/// evaluated on any number type.

#include "assemble/kinematics.h"

#include <vector>

namespace shimmy::assemble {

struct Curve {
  std::vector<double> x, y;
  std::vector<double> second;  // spline second derivatives at the knots
  [[nodiscard]] bool empty() const { return x.empty(); }
};

/// Fits the natural spline; x must be strictly increasing with at least 2 points (otherwise
/// std::invalid_argument, which the model reader turns into an input error at the curve's key).
void fit(Curve& curve);

/// The smallest slope of a fitted curve's spline and where it is: over the points' range,
/// where the slope is quadratic between two points, and beyond it, where the spline goes on
/// at its end slopes. Points that rise can give a spline that falls between them (a damper
/// of rising forces then has a negative damping near zero rate).
struct SlopeAt {
  double slope = 0.0, x = 0.0;
};
[[nodiscard]] SlopeAt smallest_slope(const Curve& curve);

template <typename T>
T spline(const Curve& c, const T& x) {
  const std::size_t n = c.x.size();
  const double xv = mb::plain(x);
  if (xv <= c.x.front()) {
    const double h = c.x[1] - c.x[0];
    const double slope = (c.y[1] - c.y[0]) / h - h * (2 * c.second[0] + c.second[1]) / 6.0;
    return c.y.front() + slope * (x - c.x.front());
  }
  if (xv >= c.x.back()) {
    const double h = c.x[n - 1] - c.x[n - 2];
    const double slope = (c.y[n - 1] - c.y[n - 2]) / h + h * (2 * c.second[n - 1] + c.second[n - 2]) / 6.0;
    return c.y.back() + slope * (x - c.x.back());
  }
  std::size_t k = 0;
  while (k + 2 < n && c.x[k + 1] <= xv) ++k;
  const double h = c.x[k + 1] - c.x[k];
  const T a = (c.x[k + 1] - x) / h, b = (x - c.x[k]) / h;
  return a * c.y[k] + b * c.y[k + 1] +
         ((a * a * a - a) * c.second[k] + (b * b * b - b) * c.second[k + 1]) * (h * h / 6.0);
}

}  // namespace shimmy::assemble
