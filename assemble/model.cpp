#include "assemble/model.h"

#include "io/error.h"

namespace shimmy::assemble {

int Joint::equations() const {
  switch (type) {
    case JointType::fixed: return 6;
    case JointType::revolute: return 5;
    case JointType::cylindrical: return 4;
    case JointType::translational: return 5;
    case JointType::spherical: return 3;
    case JointType::universal: return 4;
    case JointType::driver: return 1;
    case JointType::point_on_curve: return 3;
  }
  return 0;
}

const char* name_of(JointType type) {
  switch (type) {
    case JointType::fixed: return "fixed";
    case JointType::revolute: return "revolute";
    case JointType::cylindrical: return "cylindrical";
    case JointType::translational: return "translational";
    case JointType::spherical: return "spherical";
    case JointType::universal: return "universal";
    case JointType::driver: return "driver";
    case JointType::point_on_curve: return "point_on_curve";
  }
  return "?";
}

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

std::vector<std::string> Model::parameter_names() const {
  std::vector<std::string> r;
  for (const auto& p : parameters) r.push_back(p.name);
  return r;
}

std::vector<double> Model::parameter_values() const {
  std::vector<double> r;
  for (const auto& p : parameters) r.push_back(p.value);
  return r;
}

}  // namespace shimmy::assemble
