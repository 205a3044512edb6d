#pragma once
/// \file The equations of motion of a multibody model as a descriptor system
/// B(u, p) u' = F(u, p) for the continuation engine (analyse/system.h).
///
/// States, in order: per body the position r (3) and Euler parameters e (4); per body the
/// velocity v (3, global) and angular velocity w (3, body axes); one multiplier per body
/// for the Euler-parameter normalisation; one multiplier per joint equation; two
/// relaxation states per tire (lateral force and aligning moment). Equations:
///   r' = v,   e' = 1/2 L(e)^T w + mu e,                  (B = I)
///   m v' = f,  J w' = n - w x J w   (+ joint reactions),  (B = m I, J)
///   0 = e^T e - 1,   0 = Phi(q)  (index 3),               (B = 0)
///   sigma Y' = |V_x| (Y(alpha) - Y),  sigma M' = |V_x| (M(alpha) - M).
/// Joint reactions are -Phi_v^T lambda, assembled from three constraint primitives (point
/// coincidence, perpendicular body vectors, a body vector perpendicular to the separation),
/// whose virtual variations are written out below. Every derivative the engine needs comes
/// from the templated residual by automatic differentiation.

#include "assemble/model.h"

#include <cmath>
#include <span>

namespace shimmy::assemble {

template <typename T>
using V3 = std::array<T, 3>;
template <typename T>
using M3 = std::array<V3<T>, 3>;  // rows

namespace mb {

/// The plain double under any AD number (found by argument-dependent lookup of value_of).
inline double plain(double x) { return x; }
template <typename T>
double plain(const T& x) {
  return value_of(x);
}

template <typename T>
V3<T> add(const V3<T>& a, const V3<T>& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
template <typename T>
V3<T> sub(const V3<T>& a, const V3<T>& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
template <typename T, typename S>
V3<T> scale(const S& s, const V3<T>& a) { return {s * a[0], s * a[1], s * a[2]}; }
template <typename T>
T dot(const V3<T>& a, const V3<T>& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
template <typename T>
V3<T> cross(const V3<T>& a, const V3<T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
template <typename T>
V3<T> mul(const M3<T>& m, const V3<T>& a) { return {dot(m[0], a), dot(m[1], a), dot(m[2], a)}; }
template <typename T>
V3<T> mul_t(const M3<T>& m, const V3<T>& a) {
  V3<T> r;
  for (int k = 0; k < 3; ++k) r[k] = m[0][k] * a[0] + m[1][k] * a[1] + m[2][k] * a[2];
  return r;
}
template <typename T>
V3<T> lift(const Vector3& v) { return {T(v[0]), T(v[1]), T(v[2])}; }

/// Rotation matrix of Euler parameters (e0, e1, e2, e3): A = (2 e0^2 - 1) I + 2 (e e^T + e0 [e]x).
template <typename T>
M3<T> rotation(const T* e) {
  const T e0 = e[0], e1 = e[1], e2 = e[2], e3 = e[3];
  M3<T> a;
  a[0] = {2.0 * (e0 * e0 + e1 * e1) - 1.0, 2.0 * (e1 * e2 - e0 * e3), 2.0 * (e1 * e3 + e0 * e2)};
  a[1] = {2.0 * (e1 * e2 + e0 * e3), 2.0 * (e0 * e0 + e2 * e2) - 1.0, 2.0 * (e2 * e3 - e0 * e1)};
  a[2] = {2.0 * (e1 * e3 - e0 * e2), 2.0 * (e2 * e3 + e0 * e1), 2.0 * (e0 * e0 + e3 * e3) - 1.0};
  return a;
}

/// Smooth |x|: sqrt(x^2 + eps^2) - eps, exact zero and zero slope at 0, C-infinity.
template <typename T>
T smooth_abs(const T& x, double eps) {
  using std::sqrt;
  return sqrt(x * x + eps * eps) - eps;
}

/// Natural cubic spline through (x_k, y_k) with linear extrapolation (C2 inside, C1 at the ends).
template <typename T>
T spline(const Curve& c, const T& x) {
  const std::size_t n = c.x.size();
  const double xv = plain(x);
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

}  // namespace mb

/// State offsets of a model.
struct Layout {
  int bodies = 0, joint_equations = 0, tires = 0;
  bool stabilized = false;  // GGL: velocity constraints with their own multipliers nu
  [[nodiscard]] int q(int b) const { return 7 * b; }
  [[nodiscard]] int v(int b) const { return 7 * bodies + 6 * b; }
  [[nodiscard]] int euler(int b) const { return 13 * bodies + b; }
  [[nodiscard]] int lambda(int k) const { return 14 * bodies + k; }
  [[nodiscard]] int tire(int t) const { return 14 * bodies + joint_equations + 2 * t; }
  [[nodiscard]] int nu(int k) const { return 14 * bodies + joint_equations + 2 * tires + k; }
  [[nodiscard]] int size() const { return 14 * bodies + joint_equations + 2 * tires + (stabilized ? joint_equations : 0); }
};

/// The model's equations as a `ResidualModel` (see analyse/system.h).
class Multibody {
 public:
  /// `stabilized`: the Gear-Gupta-Leimkuhler index-2 form for time integration. The joint
  /// velocity constraints Phi_v v = 0 are added with multipliers nu that enter the
  /// kinematic equations as r' = v + f(nu), e' = 1/2 L^T w + mu e + 2 L^T n(nu), where
  /// (f, n) are the reactions nu would produce. Its solutions are those of the index-3 form.
  explicit Multibody(Model model, bool stabilized = false);
  [[nodiscard]] const Model& model() const { return model_; }
  [[nodiscard]] const Layout& layout() const { return layout_; }
  [[nodiscard]] int dimension() const { return layout_.size(); }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return model_.parameter_names(); }
  [[nodiscard]] int finite_eigenvalue_count() const;
  /// Initial state: the model's positions and orientations, zero velocities and multipliers.
  [[nodiscard]] std::vector<double> initial_state() const;
  /// The entries F_u, B and d(B z)/du may have: each body's own states form a block, and
  /// every joint, force element and tire couples all states of the bodies it connects
  /// with its own (multipliers, relaxation states). With it the AD Jacobian is coloured
  /// and costs a few residual evaluations however many bodies the model has.
  [[nodiscard]] std::vector<std::pair<int, int>> sparsity() const;
  /// Name of every state ("fork.r_x", "fork.e0", "steer.lambda2", "nose.Y", ...).
  [[nodiscard]] std::vector<std::string> state_names() const;

  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const;
  template <typename T>
  void mass_times(std::span<const T> u, std::span<const T> p, std::span<const T> z, std::span<T> out) const;

  /// The constraint equations only (joint order), for rank checks: Phi(q) and the
  /// velocity Jacobian Phi_v (rows: equations, columns: 6 per body).
  void constraint_jacobian(std::span<const double> u, std::span<const double> p, Matrix& phi_v) const;

 private:
  template <typename T>
  struct Frame {  // a body's current pose and velocities (ground: identity, zero)
    V3<T> r{}, v{}, w{};  // w in body axes
    M3<T> a{};
  };
  template <typename T>
  struct Load {  // generalized force on a body: global force, body-axes torque
    V3<T> f{}, n{};
  };
  template <typename T>
  Frame<T> frame(std::span<const T> u, int body) const;
  template <typename T>
  void constraints(std::span<const T> u, std::span<const T> p, std::vector<Frame<T>>& frames,
                   std::vector<Load<T>>& loads, std::span<T> phi, bool with_reactions) const {
    constraints_with(u, p, frames, loads, phi, with_reactions, u.subspan(layout_.lambda(0), layout_.joint_equations));
  }
  template <typename T>
  void constraints_with(std::span<const T> u, std::span<const T> p, std::vector<Frame<T>>& frames,
                        std::vector<Load<T>>& loads, std::span<T> phi, bool with_reactions,
                        std::span<const T> multipliers) const;

  Model model_;
  Layout layout_;
};

// ---- implementation of the templates ----------------------------------------------------------

template <typename T>
Multibody::Frame<T> Multibody::frame(std::span<const T> u, int body) const {
  Frame<T> fr;
  if (body < 0) {
    fr.a = {V3<T>{T(1.0), T(0.0), T(0.0)}, V3<T>{T(0.0), T(1.0), T(0.0)}, V3<T>{T(0.0), T(0.0), T(1.0)}};
    return fr;
  }
  const int q = layout_.q(body), v = layout_.v(body);
  fr.r = {u[q], u[q + 1], u[q + 2]};
  fr.a = mb::rotation(&u[q + 3]);
  fr.v = {u[v], u[v + 1], u[v + 2]};
  fr.w = {u[v + 3], u[v + 4], u[v + 5]};
  return fr;
}

template <typename T>
void Multibody::constraints_with(std::span<const T> u, std::span<const T> p, std::vector<Frame<T>>& fr,
                                 std::vector<Load<T>>& loads, std::span<T> phi, bool with_reactions,
                                 std::span<const T> multipliers) const {
  using namespace mb;
  (void)u;  // the frames carry the state
  int row = 0;
  auto body_of = [&](int m) { return model_.markers[m].body; };
  auto frame_of = [&](int b) -> const Frame<T>& { return fr[b + 1]; };
  auto load_of = [&](int b) -> Load<T>& { return loads[b + 1]; };
  for (const Joint& j : model_.joints) {
    const Marker& mi = model_.markers[j.marker_i];
    const Marker& mj = model_.markers[j.marker_j];
    const int bi = body_of(j.marker_i), bj = body_of(j.marker_j);
    const Frame<T>& fi = frame_of(bi);
    const Frame<T>& fj = frame_of(bj);
    const V3<T> si = {mi.position[0].eval<T>(p), mi.position[1].eval<T>(p), mi.position[2].eval<T>(p)};
    const V3<T> sj = {mj.position[0].eval<T>(p), mj.position[1].eval<T>(p), mj.position[2].eval<T>(p)};
    const V3<T> pi = add(fi.r, mul(fi.a, si)), pj = add(fj.r, mul(fj.a, sj));
    auto axis_i = [&](int k) { return lift<T>(mi.axes.col(k)); };  // body coordinates
    auto axis_j = [&](int k) { return lift<T>(mj.axes.col(k)); };
    auto lam = [&](int k) { return multipliers[k]; };
    // Point coincidence P_j - P_i = 0 (3 equations).
    auto point = [&]() {
      const V3<T> c = sub(pj, pi);
      for (int k = 0; k < 3; ++k) phi[row + k] = c[k];
      if (with_reactions) {
        const V3<T> l = {lam(row), lam(row + 1), lam(row + 2)};
        Load<T>& li = load_of(bi);
        Load<T>& lj = load_of(bj);
        lj.f = sub(lj.f, l);
        lj.n = sub(lj.n, cross(sj, mul_t(fj.a, l)));
        li.f = add(li.f, l);
        li.n = add(li.n, cross(si, mul_t(fi.a, l)));
      }
      row += 3;
    };
    // (A_i a) . (A_j b) = 0.
    auto perpendicular = [&](int ka, int kb) {
      const V3<T> a = axis_i(ka), b = axis_j(kb);
      const V3<T> ag = mul(fi.a, a), bg = mul(fj.a, b);
      phi[row] = dot(ag, bg);
      if (with_reactions) {
        const T l = lam(row);
        Load<T>& li = load_of(bi);
        Load<T>& lj = load_of(bj);
        li.n = sub(li.n, scale(l, cross(a, mul_t(fi.a, bg))));
        lj.n = sub(lj.n, scale(l, cross(b, mul_t(fj.a, ag))));
      }
      ++row;
    };
    // (A_i a) . (P_j - P_i) = offset.
    auto along = [&](int ka, const T& offset) {
      const V3<T> a = axis_i(ka);
      const V3<T> ag = mul(fi.a, a);
      const V3<T> d = sub(pj, pi);
      phi[row] = dot(ag, d) - offset;
      if (with_reactions) {
        const T l = lam(row);
        Load<T>& li = load_of(bi);
        Load<T>& lj = load_of(bj);
        li.n = sub(li.n, scale(l, cross(a, mul_t(fi.a, d))));
        li.f = add(li.f, scale(l, ag));
        li.n = add(li.n, scale(l, cross(si, mul_t(fi.a, ag))));
        lj.f = sub(lj.f, scale(l, ag));
        lj.n = sub(lj.n, scale(l, cross(sj, mul_t(fj.a, ag))));
      }
      ++row;
    };
    switch (j.type) {
      case JointType::spherical: point(); break;
      case JointType::revolute: point(); perpendicular(2, 0); perpendicular(2, 1); break;
      case JointType::universal: point(); perpendicular(2, 2); break;
      case JointType::fixed: point(); perpendicular(2, 0); perpendicular(2, 1); perpendicular(0, 1); break;
      case JointType::cylindrical:
        perpendicular(2, 0); perpendicular(2, 1); along(0, T(0.0)); along(1, T(0.0));
        break;
      case JointType::translational:
        perpendicular(2, 0); perpendicular(2, 1); along(0, T(0.0)); along(1, T(0.0)); perpendicular(0, 1);
        break;
      case JointType::driver: along(2, j.value.eval<T>(p)); break;
    }
  }
}

template <typename T>
void Multibody::rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
  using namespace mb;
  using std::atan;
  using std::atan2;
  using std::sqrt;
  const int nb = layout_.bodies;
  std::vector<Frame<T>> fr(nb + 1);
  std::vector<Load<T>> loads(nb + 1);
  fr[0] = frame<T>(u, -1);
  for (int b = 0; b < nb; ++b) fr[b + 1] = frame<T>(u, b);
  auto marker_point = [&](int m, V3<T>& s, V3<T>& pos, V3<T>& vel) {
    const Marker& mk = model_.markers[m];
    const Frame<T>& fb = fr[mk.body + 1];
    s = {mk.position[0].eval<T>(p), mk.position[1].eval<T>(p), mk.position[2].eval<T>(p)};
    const V3<T> sg = mul(fb.a, s);
    pos = add(fb.r, sg);
    vel = add(fb.v, mul(fb.a, cross(fb.w, s)));
  };
  auto apply_point_force = [&](int m, const V3<T>& s, const V3<T>& force) {
    const int b = model_.markers[m].body;
    if (b < 0) return;
    Load<T>& l = loads[b + 1];
    l.f = add(l.f, force);
    l.n = add(l.n, cross(s, mul_t(fr[b + 1].a, force)));
  };
  auto apply_torque = [&](int m, const V3<T>& torque) {
    const int b = model_.markers[m].body;
    if (b < 0) return;
    Load<T>& l = loads[b + 1];
    l.n = add(l.n, mul_t(fr[b + 1].a, torque));
  };
  auto marker_axis = [&](int m, int k) {
    const Marker& mk = model_.markers[m];
    return mul(fr[mk.body + 1].a, lift<T>(mk.axes.col(k)));
  };

  // Gravity.
  for (int b = 0; b < nb; ++b) loads[b + 1].f = add(loads[b + 1].f, scale(model_.bodies[b].mass.eval<T>(p), lift<T>(model_.gravity)));

  // Force elements.
  for (const ForceElement& fe : model_.forces) {
    if (fe.type == ForceType::applied) {
      V3<T> s, pos, vel;
      marker_point(fe.marker_i, s, pos, vel);
      apply_point_force(fe.marker_i, s, {fe.force[0].eval<T>(p), fe.force[1].eval<T>(p), fe.force[2].eval<T>(p)});
      apply_torque(fe.marker_i, {fe.torque[0].eval<T>(p), fe.torque[1].eval<T>(p), fe.torque[2].eval<T>(p)});
      continue;
    }
    T x, xdot;
    V3<T> si, pi, vi, sj, pj, vj, dir;
    marker_point(fe.marker_i, si, pi, vi);
    marker_point(fe.marker_j, sj, pj, vj);
    if (fe.type == ForceType::translational) {
      const V3<T> d = sub(pj, pi);
      const T len = sqrt(dot(d, d));
      dir = scale(T(1.0) / len, d);
      x = len - fe.free_value.eval<T>(p);
      xdot = dot(dir, sub(vj, vi));
    } else {
      const V3<T> zi = marker_axis(fe.marker_i, 2), xi = marker_axis(fe.marker_i, 0), xj = marker_axis(fe.marker_j, 0);
      x = atan2(dot(cross(xi, xj), zi), dot(xi, xj)) - fe.free_value.eval<T>(p);
      const Marker& mi = model_.markers[fe.marker_i];
      const Marker& mj = model_.markers[fe.marker_j];
      const V3<T> wi = mul(fr[mi.body + 1].a, fr[mi.body + 1].w), wj = mul(fr[mj.body + 1].a, fr[mj.body + 1].w);
      xdot = dot(sub(wj, wi), zi);
      dir = zi;
    }
    T force = fe.stiffness.eval<T>(p) * x + fe.damping.eval<T>(p) * xdot + fe.preload.eval<T>(p);
    if (!fe.spring.empty()) force = force + fe.spring_scale.eval<T>(p) * spline(fe.spring, x);
    if (!fe.damper.empty()) force = force + fe.damper_scale.eval<T>(p) * spline(fe.damper, xdot);
    // A positive force pulls the markers together (tension) / turns j back towards i.
    if (fe.type == ForceType::translational) {
      apply_point_force(fe.marker_i, si, scale(force, dir));
      apply_point_force(fe.marker_j, sj, scale(-force, dir));
    } else {
      apply_torque(fe.marker_i, scale(force, dir));
      apply_torque(fe.marker_j, scale(-force, dir));
    }
  }

  // Tires: slip at the contact marker relative to the moving runway.
  for (std::size_t t = 0; t < model_.tires.size(); ++t) {
    const Tire& ty = model_.tires[t];
    V3<T> s, pos, vel;
    marker_point(ty.marker, s, pos, vel);
    const V3<T> run = scale(ty.speed.eval<T>(p), lift<T>(ty.runway_direction));
    const V3<T> slip = sub(vel, run);
    const V3<T> up = {T(0.0), T(0.0), T(1.0)};
    // Heading: the marker's x and y axes projected on the runway plane.
    V3<T> xh = marker_axis(ty.marker, 0);
    xh[2] = T(0.0);
    xh = scale(T(1.0) / sqrt(dot(xh, xh)), xh);
    const V3<T> yh = cross(up, xh);
    const T vx = dot(slip, xh), vy = dot(slip, yh);
    const T vxa = sqrt(vx * vx + 1e-12);  // smooth |V_x|, never zero (bias 5e-13/|V_x| m/s)
    T fn;
    if (ty.prescribed_load) {
      fn = ty.load.eval<T>(p);
    } else {
      const T pen = -pos[2];
      const T pen_pos = 0.5 * (pen + smooth_abs(pen, 1e-6));  // smooth max(0, pen)
      fn = ty.radial_stiffness.eval<T>(p) * pen_pos - ty.radial_damping.eval<T>(p) * vel[2] * (pen_pos / (pen_pos + 1e-9));
    }
    const T c = ty.cornering_stiffness.eval<T>(p), mu = ty.friction.eval<T>(p);
    const T alpha = atan(vy / vxa);
    const T alpha_s = 2.5 * mu * fn / c;
    const T aa = smooth_abs(alpha, 1e-6);
    T fy;
    if (plain(aa) < plain(alpha_s))
      fy = c * alpha - 0.8 * c * alpha * aa / alpha_s + 0.2 * c * alpha * alpha * alpha / (alpha_s * alpha_s);
    else
      fy = mu * fn * alpha / (aa + 1e-12);
    // The lateral force opposes the slip; the aligning moment is the force acting r_p behind
    // the contact point (behind: along the runway's motion).
    const T ystatic = -fy;
    const T trail = ty.pneumatic_trail.eval<T>(p);
    const V3<T> back = lift<T>(ty.runway_direction);
    const T mstatic = trail * ystatic * dot(cross(back, yh), up);
    const int k = layout_.tire(static_cast<int>(t));
    const T yrel = u[k], mrel = u[k + 1];
    f[k] = vxa * (ystatic - yrel);
    f[k + 1] = vxa * (mstatic - mrel);
    apply_point_force(ty.marker, s, add(scale(yrel, yh), scale(fn, up)));
    apply_torque(ty.marker, scale(mrel, up));
  }

  // Joint reactions and constraint equations.
  constraints<T>(u, p, fr, loads, f.subspan(layout_.lambda(0), layout_.joint_equations), true);

  // GGL stabilisation: reactions of nu correct the kinematics; Phi_v v = 0 row by row.
  std::vector<Load<T>> nu_loads(nb + 1);
  if (layout_.stabilized && layout_.joint_equations > 0) {
    const int m = layout_.joint_equations;
    std::vector<T> phi_scratch(m);
    constraints_with<T>(u, p, fr, nu_loads, std::span<T>(phi_scratch), true, u.subspan(layout_.nu(0), m));
    std::vector<T> unit(m, T(0.0));
    for (int k = 0; k < m; ++k) {
      std::vector<Load<T>> lk(nb + 1);
      unit[k] = T(1.0);
      constraints_with<T>(u, p, fr, lk, std::span<T>(phi_scratch), true, std::span<const T>(unit));
      unit[k] = T(0.0);
      T rate = T(0.0);  // Phi_v[k, :] v = -(f . v + n . w) of a unit multiplier's reactions
      for (int b = 0; b < nb; ++b) rate = rate - dot(lk[b + 1].f, fr[b + 1].v) - dot(lk[b + 1].n, fr[b + 1].w);
      f[layout_.nu(k)] = rate;
    }
  }

  // Kinematics, dynamics, Euler-parameter normalisation.
  for (int b = 0; b < nb; ++b) {
    const int q = layout_.q(b), v = layout_.v(b), eu = layout_.euler(b);
    const Frame<T>& fb = fr[b + 1];
    const Load<T>& g = nu_loads[b + 1];  // zero unless stabilized
    for (int k = 0; k < 3; ++k) f[q + k] = u[v + k] + g.f[k];
    const T e0 = u[q + 3], e1 = u[q + 4], e2 = u[q + 5], e3 = u[q + 6];
    // e' = 1/2 L^T (w + 4 n_nu) + mu e, L = [-e1 e0 e3 -e2; -e2 -e3 e0 e1; -e3 e2 -e1 e0].
    const T w0 = fb.w[0] + 4.0 * g.n[0], w1 = fb.w[1] + 4.0 * g.n[1], w2 = fb.w[2] + 4.0 * g.n[2], mu_e = u[eu];
    f[q + 3] = 0.5 * (-e1 * w0 - e2 * w1 - e3 * w2) + mu_e * e0;
    f[q + 4] = 0.5 * (e0 * w0 - e3 * w1 + e2 * w2) + mu_e * e1;
    f[q + 5] = 0.5 * (e3 * w0 + e0 * w1 - e1 * w2) + mu_e * e2;
    f[q + 6] = 0.5 * (-e2 * w0 + e1 * w1 + e0 * w2) + mu_e * e3;
    f[eu] = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 - 1.0;
    const Body& body = model_.bodies[b];
    const V3<T> jw = {body.inertia[0].eval<T>(p) * fb.w[0], body.inertia[1].eval<T>(p) * fb.w[1],
                      body.inertia[2].eval<T>(p) * fb.w[2]};
    const V3<T> gyro = cross(fb.w, jw);
    for (int k = 0; k < 3; ++k) {
      f[v + k] = loads[b + 1].f[k];
      f[v + 3 + k] = loads[b + 1].n[k] - gyro[k];
    }
  }
}

template <typename T>
void Multibody::mass_times(std::span<const T> /*u*/, std::span<const T> p, std::span<const T> z,
                           std::span<T> out) const {
  for (int i = 0; i < layout_.size(); ++i) out[i] = 0.0 * z[i];
  for (int b = 0; b < layout_.bodies; ++b) {
    const int q = layout_.q(b), v = layout_.v(b);
    for (int k = 0; k < 7; ++k) out[q + k] = z[q + k];
    const T m = model_.bodies[b].mass.eval<T>(p);
    for (int k = 0; k < 3; ++k) {
      out[v + k] = m * z[v + k];
      out[v + 3 + k] = model_.bodies[b].inertia[k].eval<T>(p) * z[v + 3 + k];
    }
  }
  for (std::size_t t = 0; t < model_.tires.size(); ++t) {
    const int k = layout_.tire(static_cast<int>(t));
    const T sigma = model_.tires[t].relaxation_length.eval<T>(p);
    out[k] = sigma * z[k];
    out[k + 1] = sigma * z[k + 1];
  }
}

}  // namespace shimmy::assemble
