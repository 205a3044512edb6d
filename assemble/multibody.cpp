#include "assemble/multibody.h"

#include <Eigen/Geometry>
#include <Eigen/QR>

#include "io/error.h"

#include <fmt/format.h>

namespace shimmy::assemble {

Multibody::Multibody(Model model, bool stabilized) : model_(std::move(model)) {
  layout_.stabilized = stabilized;
  layout_.bodies = static_cast<int>(model_.bodies.size());
  layout_.tires = static_cast<int>(model_.tires.size());
  for (const Joint& j : model_.joints) {
    layout_.joint_equations += j.equations();
    if (j.type == JointType::point_on_curve) ++layout_.curve_coordinates;
  }

  for (const Body& b : model_.bodies) layout_.modes.push_back(b.flexible ? b.flexible->modes() : 0);
  layout_.finalize();
}

Multibody::PointReport Multibody::check_point(std::span<const double> u, std::span<const double> p) const {
  using namespace mb;
  PointReport r;
  std::vector<Frame<double>> fr(layout_.bodies + 1);
  fr[0] = frame<double>(u, -1);
  for (int b = 0; b < layout_.bodies; ++b) fr[b + 1] = frame<double>(u, b);
  auto position = [&](const Point<double>& pt) { return add(fr[pt.body + 1].r, mul(fr[pt.body + 1].a, pt.s)); };
  for (const ForceElement& fe : model_.forces) {
    if (fe.spring.empty()) continue;
    const Point<double> pi = point<double>(fe.marker_i, p, fr), pj = point<double>(fe.marker_j, p, fr);
    const V3<double> rest{};
    const double x = stretch<double>(fe, p, fr, pi, pj, position(pi), rest, position(pj), rest).x;
    if (x < fe.spring.x.front() || x > fe.spring.x.back())
      r.errors.push_back(fmt::format("{}: force element '{}': the deflection {:.6g} is outside its spring curve "
                                     "[{:.6g}, {:.6g}] at this equilibrium",
                                     fe.source, fe.name, x, fe.spring.x.front(), fe.spring.x.back()));
  }
  for (const Tire& ty : model_.tires) {
    if (ty.prescribed_load) continue;
    const Point<double> pt = point<double>(ty.marker, p, fr);
    const double clearance = position(pt)[2] - ty.runway_height.eval<double>(p);
    if (clearance >= 0)
      r.warnings.push_back(fmt::format("{}: tire '{}' does not reach its runway at this equilibrium (its contact "
                                       "point is {:.4g} m above it): it carries no load",
                                       ty.source, ty.name, clearance));
  }
  return r;
}

int Multibody::finite_eigenvalue_count() const {
  return 2 * (6 * layout_.bodies + layout_.modal_coordinates() + layout_.curve_coordinates - layout_.joint_equations) +
         2 * layout_.tires;
}

std::vector<double> Multibody::initial_state() const {
  std::vector<double> u(layout_.size(), 0.0);
  for (int b = 0; b < layout_.bodies; ++b) {
    const Body& body = model_.bodies[b];
    const int q = layout_.q(b);
    for (int k = 0; k < 3; ++k) u[q + k] = body.position[k];
    Eigen::Quaterniond e(body.orientation);
    e.normalize();
    if (e.w() < 0) e.coeffs() = -e.coeffs();
    u[q + 3] = e.w();
    u[q + 4] = e.x();
    u[q + 5] = e.y();
    u[q + 6] = e.z();
  }
  // Curve coordinates: the projection of each point on its segment.
  {
    std::vector<Frame<double>> fr(layout_.bodies + 1);
    fr[0] = frame<double>(std::span<const double>(u), -1);
    for (int b = 0; b < layout_.bodies; ++b) fr[b + 1] = frame<double>(std::span<const double>(u), b);
    const auto p = model_.parameter_values();
    int k = 0;
    for (const Joint& j : model_.joints) {
      if (j.type != JointType::point_on_curve) continue;
      auto at = [&](int m) {
        const Point<double> pt = point<double>(m, std::span<const double>(p), fr);
        const Frame<double>& f = fr[pt.body + 1];
        const V3<double> g = mb::add(f.r, mb::mul(f.a, pt.s));
        return Vector3(g[0], g[1], g[2]);
      };
      const Vector3 a = at(j.marker_i), b = at(j.marker_i2), c = at(j.marker_j);
      u[layout_.curve(k++)] = (c - a).dot(b - a) / (b - a).squaredNorm();
    }
  }
  // Multipliers that balance the applied forces at rest (least squares): with lambda = 0
  // the Jacobian would miss every stiffness that acts through a reaction (a pendulum's).
  if (layout_.joint_equations > 0) {
    const auto p = model_.parameter_values();
    std::vector<double> f(u.size());
    rhs<double>(std::span<const double>(u), std::span<const double>(p), std::span<double>(f));
    std::vector<double> loads;
    for (int b = 0; b < layout_.bodies; ++b)
      for (int k = 0; k < layout_.velocities(b); ++k) loads.push_back(f[layout_.v(b) + k]);
    for (int k = 0; k < layout_.curve_coordinates; ++k) loads.push_back(0.0);  // t . lambda = 0
    Matrix phi_v;
    constraint_jacobian(u, p, phi_v);
    const Vector lambda =
        phi_v.transpose().colPivHouseholderQr().solve(Eigen::Map<const Vector>(loads.data(), loads.size()));
    for (int k = 0; k < layout_.joint_equations; ++k) u[layout_.lambda(k)] = lambda[k];
  }
  return u;
}

std::vector<std::pair<int, int>> Multibody::sparsity() const {
  std::vector<std::pair<int, int>> e;
  auto body_states = [&](int b, std::vector<int>& out) {
    if (b < 0) return;
    for (int k = 0; k < 7 + layout_.modes[b]; ++k) out.push_back(layout_.q(b) + k);
    for (int k = 0; k < layout_.velocities(b); ++k) out.push_back(layout_.v(b) + k);
    out.push_back(layout_.euler(b));
  };
  auto block = [&](const std::vector<int>& s) {
    for (int i : s)
      for (int j : s) e.emplace_back(i, j);
  };
  for (int b = 0; b < layout_.bodies; ++b) {
    std::vector<int> s;
    body_states(b, s);
    block(s);
  }
  int row = 0, curve = 0;
  for (const Joint& j : model_.joints) {
    std::vector<int> s;
    body_states(model_.markers[j.marker_i].body, s);
    body_states(model_.markers[j.marker_j].body, s);
    if (j.type == JointType::point_on_curve) {
      if (layout_.stabilized) s.push_back(layout_.curve_rate(curve));
      s.push_back(layout_.curve(curve++));
    }
    for (int k = 0; k < j.equations(); ++k) {
      s.push_back(layout_.lambda(row + k));
      if (layout_.stabilized) s.push_back(layout_.nu(row + k));
    }
    row += j.equations();
    block(s);
  }
  for (const ForceElement& f : model_.forces) {
    std::vector<int> s;
    body_states(model_.markers[f.marker_i].body, s);
    if (f.marker_j >= 0) body_states(model_.markers[f.marker_j].body, s);
    block(s);
  }
  for (int t = 0; t < layout_.tires; ++t) {
    std::vector<int> s;
    body_states(model_.markers[model_.tires[t].marker].body, s);
    s.push_back(layout_.tire(t));
    s.push_back(layout_.tire(t) + 1);
    block(s);
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

std::vector<std::string> Multibody::state_names() const {
  std::vector<std::string> n(layout_.size());
  const char* qn[7] = {"r_x", "r_y", "r_z", "e0", "e1", "e2", "e3"};
  const char* vn[6] = {"v_x", "v_y", "v_z", "w_x", "w_y", "w_z"};
  for (int b = 0; b < layout_.bodies; ++b) {
    const std::string& name = model_.bodies[b].name;
    for (int k = 0; k < 7; ++k) n[layout_.q(b) + k] = name + "." + qn[k];
    for (int k = 0; k < 6; ++k) n[layout_.v(b) + k] = name + "." + vn[k];
    for (int k = 0; k < layout_.modes[b]; ++k) {
      n[layout_.eta(b) + k] = name + ".eta" + std::to_string(k + 1);
      n[layout_.eta_dot(b) + k] = name + ".eta_dot" + std::to_string(k + 1);
    }
    n[layout_.euler(b)] = name + ".mu_euler";
  }
  int row = 0;
  for (const Joint& j : model_.joints)
    for (int k = 0; k < j.equations(); ++k) n[layout_.lambda(row++)] = j.name + ".lambda" + std::to_string(k + 1);
  for (int t = 0; t < layout_.tires; ++t) {
    n[layout_.tire(t)] = model_.tires[t].name + ".Y";
    n[layout_.tire(t) + 1] = model_.tires[t].name + ".M";
  }
  {
    int k = 0;
    for (const Joint& j : model_.joints)
      if (j.type == JointType::point_on_curve) {
        if (layout_.stabilized) n[layout_.curve_rate(k)] = j.name + ".s_rate";
        n[layout_.curve(k++)] = j.name + ".s";
      }
  }
  if (layout_.stabilized) {
    row = 0;
    for (const Joint& j : model_.joints)
      for (int k = 0; k < j.equations(); ++k) n[layout_.nu(row++)] = j.name + ".nu" + std::to_string(k + 1);
  }
  return n;
}

void Multibody::constraint_jacobian(std::span<const double> u, std::span<const double> p, Matrix& phi_v) const {
  // The reactions of unit multipliers are the rows of -Phi_v; the curve coordinates add
  // columns dPhi/ds = -(P_b - P_a) for their joint's three equations.
  const int m = layout_.joint_equations, nb = layout_.bodies;
  int cols = 0;
  for (int b = 0; b < nb; ++b) cols += layout_.velocities(b);
  phi_v.setZero(m, cols + layout_.curve_coordinates);
  std::vector<Frame<double>> fr(nb + 1);
  fr[0] = frame<double>(u, -1);
  for (int b = 0; b < nb; ++b) fr[b + 1] = frame<double>(u, b);
  const auto cs = u.subspan(layout_.curve(0), layout_.curve_coordinates);
  std::vector<double> phi(m), unit(m, 0.0), rows(layout_.curve_coordinates);
  for (int k = 0; k < m; ++k) {
    unit[k] = 1.0;
    std::vector<Load<double>> loads = zero_loads<double>();
    constraints_with<double>(p, fr, loads, std::span<double>(phi), true, std::span<const double>(unit), cs,
                             std::span<double>(rows));
    unit[k] = 0.0;
    int col = 0;
    for (int b = 0; b < nb; ++b) {
      for (int c = 0; c < 3; ++c) {
        phi_v(k, col + c) = -loads[b + 1].f[c];
        phi_v(k, col + 3 + c) = -loads[b + 1].n[c];
      }
      for (int i = 0; i < layout_.modes[b]; ++i) phi_v(k, col + 6 + i) = -loads[b + 1].q[i];
      col += layout_.velocities(b);
    }
    // t . e_k is row k's derivative with respect to s, up to the sign: dPhi/ds = -t.
    for (int c = 0; c < layout_.curve_coordinates; ++c) phi_v(k, cols + c) = -rows[c];
  }
}

}  // namespace shimmy::assemble
