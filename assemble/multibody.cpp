#include "assemble/multibody.h"

#include <Eigen/Geometry>
#include <Eigen/QR>

#include "io/error.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdint>

namespace shimmy::assemble {

Multibody::Multibody(Model model, bool stabilized) : model_(std::move(model)) {
  layout_.stabilized = stabilized;
  layout_.bodies = static_cast<int>(model_.bodies.size());
  layout_.tires = static_cast<int>(model_.tires.size());
  for (const Joint& j : model_.joints) {
    layout_.joint_equations += j.equations();
    layout_.curve_coordinates += j.coordinates();
  }

  for (const Body& b : model_.bodies) layout_.modes.push_back(b.flexible ? b.flexible->modes() : 0);
  layout_.finalize();
}

Multibody::PointReport Multibody::check_point(std::span<const double> u, std::span<const double> p) const {
  PointReport r;
  const Configuration<double> cfg(model_, layout_, u, p);
  for (const ForceElement& fe : model_.forces)
    ForceKinds::visit(fe.kind, [&](auto kind) {
      using Kind = typename decltype(kind)::type;
      if constexpr (requires { Kind::check(cfg, fe, r.errors); }) Kind::check(cfg, fe, r.errors);
    });
  for (const Tire& ty : model_.tires) {
    if (ty.prescribed_load) continue;
    const double clearance = cfg.position(cfg.point(ty.marker))[2] - ty.runway_height.eval<double>(p);
    if (clearance >= 0)
      r.warnings.push_back(
          fmt::format("{}: tire '{}' does not reach its runway at this equilibrium (its contact "
                      "point is {:.4g} m above it): it carries no load",
                      ty.source, ty.name, clearance));
  }
  return r;
}

std::vector<std::string> Multibody::tires_at_zero_slip(std::span<const double> u, std::span<const double> p) const {
  std::vector<std::string> names;
  for (std::size_t t = 0; t < model_.tires.size(); ++t) {
    const Tire& ty = model_.tires[t];
    // At an equilibrium the relaxed force is the steady one, Y = Y(alpha) ~ C alpha. With
    // |alpha| rounded to sqrt(alpha^2 + d^2) - d (d = 1e-6 rad, tires/contact.h), the law's
    // term -0.8 C alpha |alpha| / alpha_s gets the third derivative 2.4 C d^4 / (alpha_s r^5),
    // r^2 = alpha^2 + d^2, where its term 0.2 C alpha^3 / alpha_s^2 has 1.2 C / alpha_s^2:
    // the ratio is 2 d^4 alpha_s / r^5. At 1 % (alpha_s at most 1 rad) that is
    // r = (200 d^4)^(1/5) = 4.6e-5 rad; beyond, l1 is the tire's (the nose gear's at 8 kN,
    // 7.6e-5 rad, lies on the smooth l1 of its Hopf curve; a threshold of 1e-4 rad had
    // flagged it).
    static const double zero_slip = std::pow(200.0 * std::pow(1e-6, 4), 0.2);
    const double y = u[static_cast<std::size_t>(layout_.tire(static_cast<int>(t)))];
    if (std::abs(y) < zero_slip * std::abs(ty.cornering_stiffness.eval<double>(p))) names.push_back(ty.name);
  }
  return names;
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
  // The joints' own coordinates at the initial pose (a point-on-curve's projection).
  {
    const auto p = model_.parameter_values();
    const Configuration<double> cfg(model_, layout_, std::span<const double>(u), std::span<const double>(p));
    int k = 0;
    for (const Joint& j : model_.joints) {
      JointKinds::visit(j.kind, [&](auto kind) {
        using Kind = typename decltype(kind)::type;
        if constexpr (joints::coordinates_of<Kind>() > 0)
          Kind::initial_coordinates(cfg, j, std::span<double>(u).subspan(layout_.curve(k), Kind::coordinates));
      });
      k += j.coordinates();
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
  // The blocks overlap (a body's states in each of its joints and forces): a bitmap of the
  // n x n entries, where sorting the blocks' pairs to remove duplicates took 3.5 ms on the
  // nose gear (n = 206; the bitmap is n^2 / 8 bytes, 0.5 MB at n = 2000).
  const int n = layout_.size();
  const std::size_t words = (static_cast<std::size_t>(n) + 63) / 64;
  std::vector<std::uint64_t> bits(static_cast<std::size_t>(n) * words, 0);
  auto body_states = [&](int b, std::vector<int>& out) {
    if (b < 0) return;
    for (int k = 0; k < 7 + layout_.modes[b]; ++k) out.push_back(layout_.q(b) + k);
    for (int k = 0; k < layout_.velocities(b); ++k) out.push_back(layout_.v(b) + k);
    out.push_back(layout_.euler(b));
  };
  auto block = [&](const std::vector<int>& s) {
    for (int i : s)
      for (int j : s) bits[std::size_t(i) * words + std::size_t(j) / 64] |= std::uint64_t{1} << (j % 64);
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
    for (int c = 0; c < j.coordinates(); ++c, ++curve) {
      if (layout_.stabilized) s.push_back(layout_.curve_rate(curve));
      s.push_back(layout_.curve(curve));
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
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i < n; ++i)
    for (std::size_t w = 0; w < words; ++w)
      for (std::uint64_t word = bits[std::size_t(i) * words + w]; word != 0; word &= word - 1)
        e.emplace_back(i, static_cast<int>(64 * w) + std::countr_zero(word));
  return e;
}

std::vector<std::pair<int, int>> Multibody::mass_sparsity() const {
  std::vector<std::pair<int, int>> e;
  for (int b = 0; b < layout_.bodies; ++b) {
    for (int k = 0; k < 7 + layout_.modes[b]; ++k) e.emplace_back(layout_.q(b) + k, layout_.q(b) + k);
    for (int i = 0; i < layout_.velocities(b); ++i)
      for (int j = 0; j < layout_.velocities(b); ++j) e.emplace_back(layout_.v(b) + i, layout_.v(b) + j);
  }
  for (int t = 0; t < layout_.tires; ++t) {
    e.emplace_back(layout_.tire(t), layout_.tire(t));
    e.emplace_back(layout_.tire(t) + 1, layout_.tire(t) + 1);
  }
  if (layout_.stabilized)
    for (int c = 0; c < layout_.curve_coordinates; ++c) e.emplace_back(layout_.curve(c), layout_.curve(c));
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
      for (int c = 0; c < j.coordinates(); ++c, ++k) {
        const std::string suffix = j.coordinates() == 1 ? "" : std::to_string(c + 1);
        if (layout_.stabilized) n[layout_.curve_rate(k)] = j.name + ".s" + suffix + "_rate";
        n[layout_.curve(k)] = j.name + ".s" + suffix;
      }
  }
  if (layout_.stabilized) {
    row = 0;
    for (const Joint& j : model_.joints)
      for (int k = 0; k < j.equations(); ++k) n[layout_.nu(row++)] = j.name + ".nu" + std::to_string(k + 1);
  }
  return n;
}

std::vector<std::string> Multibody::motion_labels() const {
  std::vector<std::string> labels(layout_.size());
  for (int b = 0; b < layout_.bodies; ++b) {
    const std::string& name = model_.bodies[b].name;
    const int q = layout_.q(b);
    for (int k = 0; k < 3; ++k) {
      labels[q + k] = name + " translation along " + "xyz"[k];
      labels[q + 4 + k] = name + " rotation about " + "xyz"[k];
    }
  }
  return labels;
}

std::vector<int> Multibody::euler_scalars() const {
  std::vector<int> e0(layout_.size(), -1);
  for (int b = 0; b < layout_.bodies; ++b)
    for (int k = 4; k < 7; ++k) e0[layout_.q(b) + k] = layout_.q(b) + 3;
  return e0;
}

void Multibody::constraint_jacobian(std::span<const double> u, std::span<const double> p, Matrix& phi_v) const {
  // The reactions of unit multipliers are the rows of -Phi_v; the curve coordinates add
  // columns dPhi/ds = -(P_b - P_a) for their joint's three equations.
  const int m = layout_.joint_equations, nb = layout_.bodies;
  int cols = 0;
  for (int b = 0; b < nb; ++b) cols += layout_.velocities(b);
  phi_v.setZero(m, cols + layout_.curve_coordinates);
  const Configuration<double> cfg(model_, layout_, u, p);
  const auto cs = u.subspan(layout_.curve(0), layout_.curve_coordinates);
  unit_reactions<double>(cfg, cs, [&](int k, const Loads<double>& loads, std::span<const double> rows) {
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
  });
}

}  // namespace shimmy::assemble
