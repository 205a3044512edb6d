#pragma once
/// \file The equations of motion of a multibody model as a descriptor system
/// B(u, p) u' = F(u, p) for the continuation engine (analyse/system.h).
///
/// States, in order (layout.h): per body the position r (3) and Euler parameters e (4); per
/// body the velocity v (3, global) and angular velocity w (3, body axes); one multiplier per
/// body for the Euler-parameter normalisation; one multiplier per joint equation; two
/// relaxation states per tire (lateral force and aligning moment). Equations:
///   r' = v,   e' = 1/2 L(e)^T w + mu e,                  (B = I)
///   m v' = f,  J w' = n - w x J w   (+ joint reactions),  (B = m I, J)
///   0 = e^T e - 1,   0 = Phi(q)  (index 3),               (B = 0)
///   sigma Y' = |V_x| (Y(alpha) - Y),  sigma M' = |V_x| (M(alpha) - M).
/// Every derivative the engine needs comes from the templated residual by automatic
/// differentiation.
///
/// Where each piece lives: the bodies' kinematics and dynamics (rigid, and flexible in the
/// floating frame of reference) in body_dynamics.h with flexible_inertia.h; marker points
/// and virtual work in configuration.h; one file per joint family (joints/), force element
/// (forces/) and tire model (tires/), each listed in its registry.h. This class keeps the
/// loops over them, the state layout, names and sparsity.

#include "assemble/body_dynamics.h"
#include "assemble/configuration.h"
#include "assemble/forces/registry.h"
#include "assemble/joints/registry.h"
#include "assemble/layout.h"
#include "assemble/model.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <utility>
#include <vector>

namespace shimmy::assemble {

/// The model's equations as a `ResidualModel` (see analyse/system.h).
class Multibody {
 public:
  /// `stabilized`: the Gear-Gupta-Leimkuhler index-2 form for time integration. The joint
  /// velocity constraints Phi_v v = 0 are added with multipliers nu that enter the
  /// kinematic equations as r' = v + f(nu), e' = 1/2 L^T w + mu e + 2 L^T n(nu),
  /// eta' = eta_dot + q(nu), where (f, n, q) are the reactions nu would produce.
  explicit Multibody(Model model, bool stabilized = false);
  [[nodiscard]] const Model& model() const { return model_; }
  [[nodiscard]] const Layout& layout() const { return layout_; }
  [[nodiscard]] int dimension() const { return layout_.size(); }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return model_.parameter_names(); }
  [[nodiscard]] int finite_eigenvalue_count() const;
  /// Initial state: the model's positions and orientations, undeformed, at rest, with
  /// multipliers that balance the applied loads.
  [[nodiscard]] std::vector<double> initial_state() const;
  /// What an operating point (an equilibrium) does outside the model's data: a spring
  /// curve's deflection outside its table (an error: the extrapolation is not the model),
  /// a radial-stiffness tire off its runway (a warning: wanted for a gear in the air).
  struct PointReport {
    std::vector<std::string> errors, warnings;
  };
  [[nodiscard]] PointReport check_point(std::span<const double> u, std::span<const double> p) const;
  /// The tires at zero slip at an equilibrium (u, p), by name: there the slip law's
  /// alpha |alpha| term is not smooth (|alpha| is rounded at 1e-6 rad), so a Hopf point's
  /// first Lyapunov coefficient measures that rounding, not the tire (its sign still gives
  /// the criticality). Zero slip: a steady slip Y / C where the rounding's third
  /// derivative is 1 % or more of the law's own cubic term (multibody.cpp), 4.6e-5 rad.
  [[nodiscard]] std::vector<std::string> tires_at_zero_slip(std::span<const double> u, std::span<const double> p) const;
  /// The entries F_u, B and d(B z)/du may have: each body's own states form a block, and
  /// every joint, force element and tire couples all states of the bodies it connects
  /// with its own (multipliers, relaxation states). With it the AD Jacobian is coloured
  /// and costs a few residual evaluations however many bodies the model has.
  [[nodiscard]] std::vector<std::pair<int, int>> sparsity() const;
  /// The entries B may have: the identity on the positions, each body's mass matrix on its
  /// velocities, the tires' relaxation lengths (and the identity on the joints'
  /// coordinates in the stabilised form).
  [[nodiscard]] std::vector<std::pair<int, int>> mass_sparsity() const;
  /// Name of every state ("fork.r_x", "fork.e0", "cyl.eta3", "steer.lambda2", "nose.Y", ...).
  [[nodiscard]] std::vector<std::string> state_names() const;
  /// What each state moves, for tables and plots: "fork translation along x" (r_x) or
  /// "fork rotation about z" (the Euler parameter e3, about twice the half-angle's sine);
  /// empty for the states that are not a body's motion (e0, velocities, modal coordinates,
  /// multipliers, tire forces).
  [[nodiscard]] std::vector<std::string> motion_labels() const;
  /// For the Euler parameters e1, e2, e3 of a body, the state of its e0 (a rotation angle is
  /// 2 atan2(e_k, e0)); -1 for every other state.
  [[nodiscard]] std::vector<int> euler_scalars() const;

  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const;
  template <typename T>
  void mass_times(std::span<const T> u, std::span<const T> p, std::span<const T> z, std::span<T> out) const;

  /// The velocity Jacobian of the joint constraints Phi_v (rows: equations, columns: the
  /// velocity block of each body in turn: v, w, eta').
  void constraint_jacobian(std::span<const double> u, std::span<const double> p, Matrix& phi_v) const;

 private:
  // Joint equations phi (and, with_reactions, their reactions of `multipliers` in loads) and
  // the rows of the joints' own coordinates.
  template <typename T>
  void constraints_with(const Configuration<T>& cfg, Loads<T>& loads, std::span<T> phi, bool with_reactions,
                        std::span<const T> multipliers, std::span<const T> coordinates,
                        std::span<T> coordinate_rows = {}) const;
  // The reactions of a unit multiplier on each joint equation k in turn (the rows of
  // -Phi_v): `each(k, loads, coordinate_rows)` with the loads and the rows of the joints' own
  // coordinates (t . e_k of a curve coordinate; zero outside row k's joint). Only the joint
  // that owns row k is evaluated: the others' reactions of a zero multiplier are zero, and
  // evaluating all of them for every k made these rows cost m evaluations of the constraints.
  template <typename T, typename Each>
  void unit_reactions(const Configuration<T>& cfg, std::span<const T> coordinates, Each&& each) const;

  Model model_;
  Layout layout_;
};

// ---- implementation of the templates ----------------------------------------------------------

template <typename T>
void Multibody::constraints_with(const Configuration<T>& cfg, Loads<T>& loads, std::span<T> phi, bool with_reactions,
                                 std::span<const T> multipliers, std::span<const T> coordinates,
                                 std::span<T> coordinate_rows) const {
  int row = 0, coordinate = 0;
  for (const Joint& j : model_.joints) {
    JointEquations<T> e(cfg, j, loads, phi, with_reactions, multipliers, coordinates, coordinate_rows, row, coordinate);
    JointKinds::visit(j.kind, [&](auto kind) { decltype(kind)::type::constrain(e); });
    SHIMMY_ASSERT(e.row == row + j.equations() && e.coordinate == coordinate + j.coordinates(),
                  "joint '{}' wrote {} equations and {} coordinates, declared {} and {}", j.name, e.row - row,
                  e.coordinate - coordinate, j.equations(), j.coordinates());
    row = e.row;
    coordinate = e.coordinate;
  }
}

template <typename T, typename Each>
void Multibody::unit_reactions(const Configuration<T>& cfg, std::span<const T> coordinates, Each&& each) const {
  const int m = layout_.joint_equations;
  std::vector<T> phi(m), unit(m, T(0.0)), rows(layout_.curve_coordinates, T(0.0));
  Loads<T> loads = cfg.zero_loads();  // cleared for each row, not allocated again
  int row = 0, coordinate = 0;
  for (const Joint& j : model_.joints) {
    for (int k = row; k < row + j.equations(); ++k) {
      for (Load<T>& l : loads) {
        l.f = V3<T>{};
        l.n = V3<T>{};
        std::fill(l.q.begin(), l.q.end(), T(0.0));
      }
      unit[k] = T(1.0);
      JointEquations<T> e(cfg, j, loads, std::span<T>(phi), true, std::span<const T>(unit), coordinates,
                          std::span<T>(rows), row, coordinate);
      JointKinds::visit(j.kind, [&](auto kind) { decltype(kind)::type::constrain(e); });
      unit[k] = T(0.0);
      each(k, std::as_const(loads), std::span<const T>(rows));
    }
    for (int c = coordinate; c < coordinate + j.coordinates(); ++c) rows[c] = T(0.0);
    row += j.equations();
    coordinate += j.coordinates();
  }
}

template <typename T>
void Multibody::rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
  using namespace mb;
  using std::atan;
  using std::sqrt;
  const int nb = layout_.bodies;
  const Configuration<T> cfg(model_, layout_, u, p);
  Loads<T> loads = cfg.zero_loads();

  add_gravity(cfg, loads);

  for (const ForceElement& fe : model_.forces)
    ForceKinds::visit(fe.kind, [&](auto kind) { decltype(kind)::type::apply(cfg, fe, loads); });

  // Tires: slip at the contact marker relative to the moving runway; the model says which
  // slip relaxes (tires/).
  for (std::size_t t = 0; t < model_.tires.size(); ++t) {
    const Tire& ty = model_.tires[t];
    Point<T> pt;
    TireContact<T> c;
    cfg.where(ty.marker, pt, c.position, c.velocity);
    c.angular_velocity = cfg.angular_velocity(ty.marker);
    c.runway_direction = lift<T>(ty.runway_direction);
    c.slip = sub(c.velocity, scale(ty.speed.eval<T>(p), c.runway_direction));
    std::visit([&](const auto& model) { model.adjust_slip(c, p); }, ty.model);
    const V3<T> up = {T(0.0), T(0.0), T(1.0)};
    // Heading: the marker's x axis projected on the runway plane.
    V3<T> xh = cfg.axis(pt, 0);
    xh[2] = T(0.0);
    xh = scale(T(1.0) / sqrt(dot(xh, xh)), xh);
    const V3<T> yh = cross(up, xh);
    const T vx = dot(c.slip, xh), vy = dot(c.slip, yh);
    const T vxa = sqrt(vx * vx + 1e-12);  // smooth |V_x|, never zero (bias 5e-13/|V_x| m/s)
    T fn;
    if (ty.prescribed_load) {
      fn = ty.load.eval<T>(p);
    } else {
      const T pen = ty.runway_height.eval<T>(p) - c.position[2];
      const T pen_pos = 0.5 * (pen + sqrt(pen * pen + 1e-12));  // smooth max(0, pen), > 0
      fn = ty.radial_stiffness.eval<T>(p) * pen_pos -
           ty.radial_damping.eval<T>(p) * c.velocity[2] * (pen_pos / (pen_pos + 1e-9));
    }
    const T alpha = atan(vy / vxa);
    const T fy = lateral_force(alpha, fn, ty.cornering_stiffness.eval<T>(p), ty.friction.eval<T>(p));
    // The lateral force opposes the slip; the aligning moment is the force acting r_p behind
    // the contact point (behind: along the runway's motion).
    const T ystatic = -fy;
    const T trail = ty.pneumatic_trail.eval<T>(p);
    const T mstatic = trail * ystatic * dot(cross(c.runway_direction, yh), up);
    const int k = layout_.tire(static_cast<int>(t));
    const T yrel = u[k], mrel = u[k + 1];
    f[k] = vxa * (ystatic - yrel);
    f[k + 1] = vxa * (mstatic - mrel);
    cfg.add_point(loads, ty.marker, pt, add(scale(yrel, yh), scale(fn, up)));
    cfg.add_torque(loads, ty.marker, scale(mrel, up));
    std::visit(
        [&](const auto& model) {
          if constexpr (requires { model.yaw_moment(c, vxa, p); })
            cfg.add_torque(loads, ty.marker, scale(model.yaw_moment(c, vxa, p), up));
        },
        ty.model);
  }

  // Joint reactions and constraint equations.
  const int m = layout_.joint_equations, nc = layout_.curve_coordinates;
  const auto coordinates = u.subspan(layout_.curve(0), nc);
  constraints_with<T>(cfg, loads, f.subspan(layout_.lambda(0), m), true, u.subspan(layout_.lambda(0), m), coordinates,
                      f.subspan(layout_.curve(0), nc));

  // GGL stabilisation: reactions of nu correct the kinematics; Phi_v v + Phi_s s' = 0 row
  // by row. Curve coordinates get a (massless) rate w_s: s' = w_s + t . nu, t . lambda = 0.
  Loads<T> nu_loads = cfg.zero_loads();
  if (layout_.stabilized && m > 0) {
    std::vector<T> phi_scratch(m), t_nu(nc);
    constraints_with<T>(cfg, nu_loads, std::span<T>(phi_scratch), true, u.subspan(layout_.nu(0), m), coordinates,
                        std::span<T>(t_nu));
    unit_reactions<T>(cfg, coordinates, [&](int k, const Loads<T>& lk, std::span<const T> t_unit) {
      T rate = T(0.0);  // Phi_v[k, :] v = -(f . v + n . w + q . eta') of a unit multiplier's reactions
      for (int b = 0; b < nb; ++b) {
        const Frame<T>& fb = cfg.frame(b);
        rate = rate - dot(lk[b + 1].f, fb.v) - dot(lk[b + 1].n, fb.w);
        for (int i = 0; i < layout_.modes[b]; ++i) rate = rate - lk[b + 1].q[i] * fb.eta_dot[i];
      }
      for (int c = 0; c < nc; ++c) rate = rate - t_unit[c] * u[layout_.curve_rate(c)];  // Phi_s = -t
      f[layout_.nu(k)] = rate;
    });
    for (int c = 0; c < nc; ++c) {
      f[layout_.curve_rate(c)] = f[layout_.curve(c)];  // t . lambda = 0 moves to the rate's row
      f[layout_.curve(c)] = u[layout_.curve_rate(c)] + t_nu[c];
    }
  }

  for (int b = 0; b < nb; ++b) body_equations(cfg, b, u, loads[b + 1], nu_loads[b + 1], f);
}

template <typename T>
void Multibody::mass_times(std::span<const T> u, std::span<const T> p, std::span<const T> z, std::span<T> out) const {
  for (int i = 0; i < layout_.size(); ++i) out[i] = 0.0 * z[i];
  for (int b = 0; b < layout_.bodies; ++b) body_mass_times(model_, layout_, b, u, p, z, out);
  for (std::size_t t = 0; t < model_.tires.size(); ++t) {
    const int k = layout_.tire(static_cast<int>(t));
    const T sigma = model_.tires[t].relaxation_length.eval<T>(p);
    out[k] = sigma * z[k];
    out[k + 1] = sigma * z[k + 1];
  }
  if (layout_.stabilized)  // curve coordinates are differential in the stabilised form
    for (int c = 0; c < layout_.curve_coordinates; ++c) out[layout_.curve(c)] = z[layout_.curve(c)];
}

}  // namespace shimmy::assemble
