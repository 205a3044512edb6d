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

/// State offsets of a model: all position blocks (r, e, eta per body), then all velocity
/// blocks (v, w, eta' per body), Euler multipliers, joint multipliers, tire states and,
/// in the stabilised form, the velocity multipliers.
struct Layout {
  int bodies = 0, joint_equations = 0, tires = 0;
  int curve_coordinates = 0;  // one s per point-on-curve joint
  bool stabilized = false;  // GGL: velocity constraints with their own multipliers nu
  std::vector<int> modes;   // modal coordinates per body (0: rigid)
  std::vector<int> q_off, v_off;
  int euler_base = 0, lambda_base = 0, tire_base = 0, curve_base = 0, nu_base = 0, curve_rate_base = 0, total = 0;
  void finalize() {
    q_off.assign(bodies, 0);
    v_off.assign(bodies, 0);
    int at = 0;
    for (int b = 0; b < bodies; ++b) {
      q_off[b] = at;
      at += 7 + modes[b];
    }
    for (int b = 0; b < bodies; ++b) {
      v_off[b] = at;
      at += 6 + modes[b];
    }
    euler_base = at;
    lambda_base = euler_base + bodies;
    tire_base = lambda_base + joint_equations;
    curve_base = tire_base + 2 * tires;
    nu_base = curve_base + curve_coordinates;
    curve_rate_base = nu_base + (stabilized ? joint_equations : 0);
    total = curve_rate_base + (stabilized ? curve_coordinates : 0);
  }
  [[nodiscard]] int q(int b) const { return q_off[b]; }
  [[nodiscard]] int v(int b) const { return v_off[b]; }
  [[nodiscard]] int eta(int b) const { return q_off[b] + 7; }
  [[nodiscard]] int eta_dot(int b) const { return v_off[b] + 6; }
  [[nodiscard]] int velocities(int b) const { return 6 + modes[b]; }
  [[nodiscard]] int euler(int b) const { return euler_base + b; }
  [[nodiscard]] int lambda(int k) const { return lambda_base + k; }
  [[nodiscard]] int tire(int t) const { return tire_base + 2 * t; }
  [[nodiscard]] int nu(int k) const { return nu_base + k; }
  [[nodiscard]] int curve(int k) const { return curve_base + k; }
  /// Stabilised form: the rate of curve coordinate k (a massless velocity).
  [[nodiscard]] int curve_rate(int k) const { return curve_rate_base + k; }
  [[nodiscard]] int size() const { return total; }
  [[nodiscard]] int modal_coordinates() const {
    int n = 0;
    for (int m : modes) n += m;
    return n;
  }
};

/// The model's equations as a `ResidualModel` (see analyse/system.h).
///
/// Flexible bodies follow the floating frame of reference with full inertia coupling
/// (REFERENCE.md section 2): point i at r + A (x_i + Psi_i eta); with S(eta) = S + S_psi eta,
/// J(eta) = J + sum J1_k eta_k + sum J2_kl eta_k eta_l and I_psi(eta) = I_psi + sum G_k eta_k,
/// the mass matrix on (v, w, eta') is
///   [ m I          -A [S]x    A S_psi ]
///   [ [S]x A^T      J(eta)    I_psi   ]
///   [ S_psi^T A^T   I_psi^T   M_ee    ]
/// and the quadratic-velocity terms, from the virtual work of the nodal accelerations, are
///   v:   -A (w x (w x S) + 2 w x S_psi eta'),
///   w:   -w x J w - J' w - w x I_psi eta',
///   eta_k: +1/2 w^T (J1_k + sum_l (J2_kl + J2_lk) eta_l) w + 2 w . G_k eta'.
/// Markers on flexible bodies sit on interface masters and move and rotate with the modes
/// (small rotations Phi eta of the master).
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
  /// The entries F_u, B and d(B z)/du may have: each body's own states form a block, and
  /// every joint, force element and tire couples all states of the bodies it connects
  /// with its own (multipliers, relaxation states). With it the AD Jacobian is coloured
  /// and costs a few residual evaluations however many bodies the model has.
  [[nodiscard]] std::vector<std::pair<int, int>> sparsity() const;
  /// Name of every state ("fork.r_x", "fork.e0", "cyl.eta3", "steer.lambda2", "nose.Y", ...).
  [[nodiscard]] std::vector<std::string> state_names() const;

  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const;
  template <typename T>
  void mass_times(std::span<const T> u, std::span<const T> p, std::span<const T> z, std::span<T> out) const;

  /// The velocity Jacobian of the joint constraints Phi_v (rows: equations, columns: the
  /// velocity block of each body in turn: v, w, eta').
  void constraint_jacobian(std::span<const double> u, std::span<const double> p, Matrix& phi_v) const;

 private:
  template <typename T>
  struct Frame {  // a body's current pose and velocities (ground: identity, zero)
    V3<T> r{}, v{}, w{};  // w in body axes
    M3<T> a{};
    std::vector<T> eta, eta_dot;
  };
  template <typename T>
  struct Load {  // generalized force on a body: global force, body-axes torque, modal forces
    V3<T> f{}, n{};
    std::vector<T> q;
  };
  template <typename T>
  struct Point {  // a marker now: body-coordinate position and axes, and its body
    int body = -1;
    V3<T> s{};
    M3<T> axes{};  // rows: x, y, z axes in body coordinates
  };
  template <typename T>
  Frame<T> frame(std::span<const T> u, int body) const;
  template <typename T>
  std::vector<Load<T>> zero_loads() const;
  template <typename T>
  Point<T> point(int marker, std::span<const T> p, const std::vector<Frame<T>>& fr) const;
  // Virtual work of a global vector w on the marker's point, on one of its body vectors
  // (body coordinates a), and of a global torque.
  template <typename T>
  void add_point(std::vector<Load<T>>& loads, const std::vector<Frame<T>>& fr, int marker, const Point<T>& pt,
                 const V3<T>& w) const;
  template <typename T>
  void add_vector(std::vector<Load<T>>& loads, const std::vector<Frame<T>>& fr, int marker, const V3<T>& a,
                  const V3<T>& w) const;
  template <typename T>
  void add_torque(std::vector<Load<T>>& loads, const std::vector<Frame<T>>& fr, int marker, const V3<T>& tau) const;
  template <typename T>
  struct Stretch {  // a spring-damper's deflection, its rate and its line of action (global)
    T x, rate;
    V3<T> dir;
  };
  // Deflection from free length / free angle of a translational or rotational force element
  // between its markers' current points (positions p, velocities v).
  template <typename T>
  Stretch<T> stretch(const ForceElement& fe, std::span<const T> p, const std::vector<Frame<T>>& fr,
                     const Point<T>& pti, const Point<T>& ptj, const V3<T>& pi, const V3<T>& vi, const V3<T>& pj,
                     const V3<T>& vj) const;
  template <typename T>
  void constraints_with(std::span<const T> p, const std::vector<Frame<T>>& frames, std::vector<Load<T>>& loads,
                        std::span<T> phi, bool with_reactions, std::span<const T> multipliers,
                        std::span<const T> curve_s, std::span<T> curve_rows = {}) const;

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
  const int nm = layout_.modes[body];
  fr.eta.assign(u.begin() + layout_.eta(body), u.begin() + layout_.eta(body) + nm);
  fr.eta_dot.assign(u.begin() + layout_.eta_dot(body), u.begin() + layout_.eta_dot(body) + nm);
  return fr;
}

template <typename T>
std::vector<Multibody::Load<T>> Multibody::zero_loads() const {
  std::vector<Load<T>> loads(layout_.bodies + 1);
  for (int b = 0; b < layout_.bodies; ++b) loads[b + 1].q.assign(layout_.modes[b], T(0.0));
  return loads;
}

template <typename T>
Multibody::Point<T> Multibody::point(int marker, std::span<const T> p, const std::vector<Frame<T>>& fr) const {
  using namespace mb;
  const Marker& mk = model_.markers[marker];
  Point<T> pt;
  pt.body = mk.body;
  for (int k = 0; k < 3; ++k) pt.axes[k] = lift<T>(mk.axes.col(k));
  if (mk.interface < 0) {
    pt.s = {mk.position[0].eval<T>(p), mk.position[1].eval<T>(p), mk.position[2].eval<T>(p)};
    return pt;
  }
  // On an interface master of a flexible body: displaced by Psi eta, turned by Phi eta.
  const FlexibleData& fx = *model_.bodies[mk.body].flexible;
  const Frame<T>& fb = fr[mk.body + 1];
  const int row = 6 * mk.interface;
  V3<T> disp{}, rot{};
  for (int c = 0; c < 3; ++c) {
    T d = T(0.0), r = T(0.0);
    for (int k = 0; k < fx.modes(); ++k) {
      d = d + fx.psi_masters(row + c, k) * fb.eta[k];
      r = r + fx.psi_masters(row + 3 + c, k) * fb.eta[k];
    }
    disp[c] = d;
    rot[c] = r;
  }
  pt.s = add(lift<T>(fx.master_positions.col(mk.interface)), disp);
  for (int k = 0; k < 3; ++k) pt.axes[k] = add(pt.axes[k], cross(rot, pt.axes[k]));
  return pt;
}

template <typename T>
void Multibody::add_point(std::vector<Load<T>>& loads, const std::vector<Frame<T>>& fr, int marker,
                          const Point<T>& pt, const V3<T>& w) const {
  using namespace mb;
  if (pt.body < 0) return;
  Load<T>& l = loads[pt.body + 1];
  const V3<T> wb = mul_t(fr[pt.body + 1].a, w);
  l.f = add(l.f, w);
  l.n = add(l.n, cross(pt.s, wb));
  const Marker& mk = model_.markers[marker];
  if (mk.interface >= 0) {
    const FlexibleData& fx = *model_.bodies[mk.body].flexible;
    for (int k = 0; k < fx.modes(); ++k)
      for (int c = 0; c < 3; ++c) l.q[k] = l.q[k] + fx.psi_masters(6 * mk.interface + c, k) * wb[c];
  }
}

template <typename T>
void Multibody::add_vector(std::vector<Load<T>>& loads, const std::vector<Frame<T>>& fr, int marker, const V3<T>& a,
                           const V3<T>& w) const {
  using namespace mb;
  const Marker& mk = model_.markers[marker];
  if (mk.body < 0) return;
  Load<T>& l = loads[mk.body + 1];
  const V3<T> t = cross(a, mul_t(fr[mk.body + 1].a, w));  // virtual rotation coefficient, body axes
  l.n = add(l.n, t);
  if (mk.interface >= 0) {
    const FlexibleData& fx = *model_.bodies[mk.body].flexible;
    for (int k = 0; k < fx.modes(); ++k)
      for (int c = 0; c < 3; ++c) l.q[k] = l.q[k] + fx.psi_masters(6 * mk.interface + 3 + c, k) * t[c];
  }
}

template <typename T>
void Multibody::add_torque(std::vector<Load<T>>& loads, const std::vector<Frame<T>>& fr, int marker,
                           const V3<T>& tau) const {
  using namespace mb;
  const Marker& mk = model_.markers[marker];
  if (mk.body < 0) return;
  Load<T>& l = loads[mk.body + 1];
  const V3<T> tb = mul_t(fr[mk.body + 1].a, tau);
  l.n = add(l.n, tb);
  if (mk.interface >= 0) {
    const FlexibleData& fx = *model_.bodies[mk.body].flexible;
    for (int k = 0; k < fx.modes(); ++k)
      for (int c = 0; c < 3; ++c) l.q[k] = l.q[k] + fx.psi_masters(6 * mk.interface + 3 + c, k) * tb[c];
  }
}

template <typename T>
void Multibody::constraints_with(std::span<const T> p, const std::vector<Frame<T>>& fr, std::vector<Load<T>>& loads,
                                 std::span<T> phi, bool with_reactions, std::span<const T> multipliers,
                                 std::span<const T> curve_s, std::span<T> curve_rows) const {
  using namespace mb;
  int row = 0, curve = 0;
  for (const Joint& j : model_.joints) {
    const Point<T> pti = point<T>(j.marker_i, p, fr), ptj = point<T>(j.marker_j, p, fr);
    const Frame<T>& fi = fr[pti.body + 1];
    const Frame<T>& fj = fr[ptj.body + 1];
    const V3<T> pi = add(fi.r, mul(fi.a, pti.s)), pj = add(fj.r, mul(fj.a, ptj.s));
    auto lam = [&](int k) { return multipliers[k]; };
    // Point coincidence P_j - P_i = 0 (3 equations).
    auto coincide = [&]() {
      const V3<T> c = sub(pj, pi);
      for (int k = 0; k < 3; ++k) phi[row + k] = c[k];
      if (with_reactions) {
        const V3<T> l = {lam(row), lam(row + 1), lam(row + 2)};
        add_point(loads, fr, j.marker_j, ptj, scale(T(-1.0), l));
        add_point(loads, fr, j.marker_i, pti, l);
      }
      row += 3;
    };
    // (A_i a) . (A_j b) = 0.
    auto perpendicular = [&](int ka, int kb) {
      const V3<T>& a = pti.axes[ka];
      const V3<T>& b = ptj.axes[kb];
      const V3<T> ag = mul(fi.a, a), bg = mul(fj.a, b);
      phi[row] = dot(ag, bg);
      if (with_reactions) {
        const T l = lam(row);
        add_vector(loads, fr, j.marker_i, a, scale(-l, bg));
        add_vector(loads, fr, j.marker_j, b, scale(-l, ag));
      }
      ++row;
    };
    // (A_i a) . (P_j - P_i) = offset.
    auto along = [&](int ka, const T& offset) {
      const V3<T>& a = pti.axes[ka];
      const V3<T> ag = mul(fi.a, a);
      const V3<T> d = sub(pj, pi);
      phi[row] = dot(ag, d) - offset;
      if (with_reactions) {
        const T l = lam(row);
        add_vector(loads, fr, j.marker_i, a, scale(-l, d));
        add_point(loads, fr, j.marker_i, pti, scale(l, ag));
        add_point(loads, fr, j.marker_j, ptj, scale(-l, ag));
      }
      ++row;
    };
    switch (j.type) {
      case JointType::spherical: coincide(); break;
      case JointType::revolute: coincide(); perpendicular(2, 0); perpendicular(2, 1); break;
      case JointType::universal: coincide(); perpendicular(2, 2); break;
      case JointType::fixed: coincide(); perpendicular(2, 0); perpendicular(2, 1); perpendicular(0, 1); break;
      case JointType::cylindrical:
        perpendicular(2, 0); perpendicular(2, 1); along(0, T(0.0)); along(1, T(0.0));
        break;
      case JointType::translational:
        perpendicular(2, 0); perpendicular(2, 1); along(0, T(0.0)); along(1, T(0.0)); perpendicular(0, 1);
        break;
      case JointType::driver: along(2, j.value.eval<T>(p)); break;
      case JointType::point_on_curve: {
        // P_j = (1 - s) P_a + s P_b, with P_a, P_b moving (and deforming) with body i.
        const Point<T> ptb = point<T>(j.marker_i2, p, fr);
        const V3<T> pb = add(fi.r, mul(fi.a, ptb.s));
        const T sc = curve_s[curve];
        const V3<T> c = sub(pj, add(scale(T(1.0) - sc, pi), scale(sc, pb)));
        for (int k = 0; k < 3; ++k) phi[row + k] = c[k];
        const V3<T> l = {lam(row), lam(row + 1), lam(row + 2)};
        if (with_reactions) {
          add_point(loads, fr, j.marker_j, ptj, scale(T(-1.0), l));
          add_point(loads, fr, j.marker_i, pti, scale(T(1.0) - sc, l));
          add_point(loads, fr, j.marker_i2, ptb, scale(sc, l));
        }
        // s has no inertia: the reaction has no component along the curve, t . lambda = 0.
        if (!curve_rows.empty()) curve_rows[curve] = dot(sub(pb, pi), l);
        row += 3;
        ++curve;
        break;
      }
    }
  }
}

template <typename T>
Multibody::Stretch<T> Multibody::stretch(const ForceElement& fe, std::span<const T> p, const std::vector<Frame<T>>& fr,
                                         const Point<T>& pti, const Point<T>& ptj, const V3<T>& pi, const V3<T>& vi,
                                         const V3<T>& pj, const V3<T>& vj) const {
  using namespace mb;
  using std::atan2;
  using std::sqrt;
  if (fe.type == ForceType::translational) {
    const V3<T> d = sub(pj, pi);
    const T len = sqrt(dot(d, d));
    const V3<T> dir = scale(T(1.0) / len, d);
    return {len - fe.free_value.eval<T>(p), dot(dir, sub(vj, vi)), dir};
  }
  const Frame<T>&fi = fr[pti.body + 1], &fj = fr[ptj.body + 1];
  const V3<T> zi = mul(fi.a, pti.axes[2]), xi = mul(fi.a, pti.axes[0]), xj = mul(fj.a, ptj.axes[0]);
  const V3<T> wi = mul(fi.a, fi.w), wj = mul(fj.a, fj.w);
  return {atan2(dot(cross(xi, xj), zi), dot(xi, xj)) - fe.free_value.eval<T>(p), dot(sub(wj, wi), zi), zi};
}

template <typename T>
void Multibody::rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
  using namespace mb;
  using std::atan;
  using std::atan2;
  using std::sqrt;
  const int nb = layout_.bodies;
  std::vector<Frame<T>> fr(nb + 1);
  std::vector<Load<T>> loads = zero_loads<T>();
  fr[0] = frame<T>(u, -1);
  for (int b = 0; b < nb; ++b) fr[b + 1] = frame<T>(u, b);
  // A marker's current point: global position and velocity.
  auto where = [&](int m, Point<T>& pt, V3<T>& pos, V3<T>& vel) {
    pt = point<T>(m, p, fr);
    const Frame<T>& fb = fr[pt.body + 1];
    pos = add(fb.r, mul(fb.a, pt.s));
    V3<T> rel = cross(fb.w, pt.s);
    const Marker& mk = model_.markers[m];
    if (mk.interface >= 0) {  // + Psi eta'
      const FlexibleData& fx = *model_.bodies[mk.body].flexible;
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < fx.modes(); ++k) rel[c] = rel[c] + fx.psi_masters(6 * mk.interface + c, k) * fb.eta_dot[k];
    }
    vel = add(fb.v, mul(fb.a, rel));
  };
  auto axis_of = [&](const Point<T>& pt, int k) { return mul(fr[pt.body + 1].a, pt.axes[k]); };

  // Gravity (on a flexible body through its first moment and S_psi).
  for (int b = 0; b < nb; ++b) {
    const Body& body = model_.bodies[b];
    Load<T>& l = loads[b + 1];
    if (!body.flexible) {
      l.f = add(l.f, scale(body.mass.eval<T>(p), lift<T>(model_.gravity)));
      continue;
    }
    const FlexibleData& fx = *body.flexible;
    const V3<T> g = lift<T>(model_.gravity);
    l.f = add(l.f, scale(fx.mass, g));
    const V3<T> gb = mul_t(fr[b + 1].a, g);
    V3<T> s = lift<T>(fx.first_moment);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < fx.modes(); ++k) s[c] = s[c] + fx.s_psi(c, k) * fr[b + 1].eta[k];
    l.n = add(l.n, cross(s, gb));
    for (int k = 0; k < fx.modes(); ++k)
      for (int c = 0; c < 3; ++c) l.q[k] = l.q[k] + fx.s_psi(c, k) * gb[c];
  }

  // Force elements.
  for (const ForceElement& fe : model_.forces) {
    Point<T> pti, ptj;
    V3<T> pi, vi, pj, vj;
    where(fe.marker_i, pti, pi, vi);
    if (fe.type == ForceType::applied) {
      add_point(loads, fr, fe.marker_i, pti, {fe.force[0].eval<T>(p), fe.force[1].eval<T>(p), fe.force[2].eval<T>(p)});
      add_torque(loads, fr, fe.marker_i, {fe.torque[0].eval<T>(p), fe.torque[1].eval<T>(p), fe.torque[2].eval<T>(p)});
      continue;
    }
    where(fe.marker_j, ptj, pj, vj);
    const auto [x, xdot, dir] = stretch<T>(fe, p, fr, pti, ptj, pi, vi, pj, vj);
    T force = fe.stiffness.eval<T>(p) * x + fe.damping.eval<T>(p) * xdot + fe.preload.eval<T>(p);
    if (!fe.spring.empty()) force = force + fe.spring_scale.eval<T>(p) * spline(fe.spring, x);
    if (!fe.damper.empty()) force = force + fe.damper_scale.eval<T>(p) * spline(fe.damper, xdot);
    // A positive force pulls the markers together (tension) / turns j back towards i.
    if (fe.type == ForceType::translational) {
      add_point(loads, fr, fe.marker_i, pti, scale(force, dir));
      add_point(loads, fr, fe.marker_j, ptj, scale(-force, dir));
    } else {
      add_torque(loads, fr, fe.marker_i, scale(force, dir));
      add_torque(loads, fr, fe.marker_j, scale(-force, dir));
    }
  }

  // Tires: slip at the contact marker relative to the moving runway.
  for (std::size_t t = 0; t < model_.tires.size(); ++t) {
    const Tire& ty = model_.tires[t];
    Point<T> pt;
    V3<T> pos, vel;
    where(ty.marker, pt, pos, vel);
    const V3<T> run = scale(ty.speed.eval<T>(p), lift<T>(ty.runway_direction));
    V3<T> slip = sub(vel, run);
    const V3<T> up = {T(0.0), T(0.0), T(1.0)};
    if (ty.string_model) {
      // Straight-tangent string: the slip of the leading point, a ahead of the contact
      // (ahead: against the runway's motion), which adds w x (-a t) to the velocity.
      const Frame<T>& fb = fr[pt.body + 1];
      const V3<T> wg = mul(fb.a, fb.w);
      const V3<T> ahead = scale(-ty.contact_half_length.eval<T>(p), lift<T>(ty.runway_direction));
      slip = add(slip, cross(wg, ahead));
    }
    // Heading: the marker's x axis projected on the runway plane.
    V3<T> xh = axis_of(pt, 0);
    xh[2] = T(0.0);
    xh = scale(T(1.0) / sqrt(dot(xh, xh)), xh);
    const V3<T> yh = cross(up, xh);
    const T vx = dot(slip, xh), vy = dot(slip, yh);
    const T vxa = sqrt(vx * vx + 1e-12);  // smooth |V_x|, never zero (bias 5e-13/|V_x| m/s)
    T fn;
    if (ty.prescribed_load) {
      fn = ty.load.eval<T>(p);
    } else {
      const T pen = ty.runway_height.eval<T>(p) - pos[2];
      const T pen_pos = 0.5 * (pen + sqrt(pen * pen + 1e-12));  // smooth max(0, pen), > 0
      fn = ty.radial_stiffness.eval<T>(p) * pen_pos - ty.radial_damping.eval<T>(p) * vel[2] * (pen_pos / (pen_pos + 1e-9));
    }
    const T c = ty.cornering_stiffness.eval<T>(p), mu = ty.friction.eval<T>(p);
    const T alpha = atan(vy / vxa);
    const T alpha_s = 2.5 * mu * fn / c;
    const T aa = smooth_abs(alpha, 1e-6);
    T fy;
    if (plain(alpha_s) < 1e-6)  // off the runway (a load under ~0.1 N): linear, vanishing with the load squared
      fy = c * alpha * (alpha_s / 1e-6) * (alpha_s / 1e-6);
    else if (plain(aa) < plain(alpha_s))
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
    add_point(loads, fr, ty.marker, pt, add(scale(yrel, yh), scale(fn, up)));
    add_torque(loads, fr, ty.marker, scale(mrel, up));
  }

  // Joint reactions and constraint equations.
  const int m = layout_.joint_equations;
  constraints_with<T>(p, fr, loads, f.subspan(layout_.lambda(0), m), true, u.subspan(layout_.lambda(0), m),
                      u.subspan(layout_.curve(0), layout_.curve_coordinates),
                      f.subspan(layout_.curve(0), layout_.curve_coordinates));

  // GGL stabilisation: reactions of nu correct the kinematics; Phi_v v + Phi_s s' = 0 row
  // by row. Curve coordinates get a (massless) rate w_s: s' = w_s + t . nu, t . lambda = 0.
  std::vector<Load<T>> nu_loads = zero_loads<T>();
  if (layout_.stabilized && m > 0) {
    const int nc = layout_.curve_coordinates;
    std::vector<T> phi_scratch(m), t_nu(nc), t_unit(nc);
    const auto cs = u.subspan(layout_.curve(0), nc);
    constraints_with<T>(p, fr, nu_loads, std::span<T>(phi_scratch), true, u.subspan(layout_.nu(0), m), cs,
                        std::span<T>(t_nu));
    std::vector<T> unit(m, T(0.0));
    for (int k = 0; k < m; ++k) {
      std::vector<Load<T>> lk = zero_loads<T>();
      unit[k] = T(1.0);
      constraints_with<T>(p, fr, lk, std::span<T>(phi_scratch), true, std::span<const T>(unit), cs,
                          std::span<T>(t_unit));
      unit[k] = T(0.0);
      T rate = T(0.0);  // Phi_v[k, :] v = -(f . v + n . w + q . eta') of a unit multiplier's reactions
      for (int b = 0; b < nb; ++b) {
        rate = rate - dot(lk[b + 1].f, fr[b + 1].v) - dot(lk[b + 1].n, fr[b + 1].w);
        for (int i = 0; i < layout_.modes[b]; ++i) rate = rate - lk[b + 1].q[i] * fr[b + 1].eta_dot[i];
      }
      for (int c = 0; c < nc; ++c) rate = rate - t_unit[c] * u[layout_.curve_rate(c)];  // Phi_s = -t
      f[layout_.nu(k)] = rate;
    }
    for (int c = 0; c < nc; ++c) {
      f[layout_.curve_rate(c)] = f[layout_.curve(c)];  // t . lambda = 0 moves to the rate's row
      f[layout_.curve(c)] = u[layout_.curve_rate(c)] + t_nu[c];
    }
  }

  // Kinematics, dynamics, Euler-parameter normalisation.
  for (int b = 0; b < nb; ++b) {
    const int q = layout_.q(b), v = layout_.v(b), eu = layout_.euler(b), nm = layout_.modes[b];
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
    if (!body.flexible) {
      const V3<T> jw = {body.inertia[0].eval<T>(p) * fb.w[0], body.inertia[1].eval<T>(p) * fb.w[1],
                        body.inertia[2].eval<T>(p) * fb.w[2]};
      const V3<T> gyro = cross(fb.w, jw);
      for (int k = 0; k < 3; ++k) {
        f[v + k] = loads[b + 1].f[k];
        f[v + 3 + k] = loads[b + 1].n[k] - gyro[k];
      }
      continue;
    }
    // Flexible body: eta' = eta_dot (+ GGL), and the FFRF dynamics.
    const FlexibleData& fx = *body.flexible;
    for (int k = 0; k < nm; ++k) f[layout_.eta(b) + k] = fb.eta_dot[k] + g.q[k];
    const std::vector<T>& eta = fb.eta;
    const std::vector<T>& ed = fb.eta_dot;
    V3<T> s = lift<T>(fx.first_moment), spd{};  // S(eta), S_psi eta'
    M3<T> jm, jd{};                             // J(eta), J'
    for (int r = 0; r < 3; ++r) jm[r] = lift<T>(Vector3(fx.inertia.row(r).transpose()));
    std::vector<V3<T>> ipsi(nm);               // columns of I_psi(eta)
    for (int k = 0; k < nm; ++k) {
      for (int c = 0; c < 3; ++c) {
        s[c] = s[c] + fx.s_psi(c, k) * eta[k];
        spd[c] = spd[c] + fx.s_psi(c, k) * ed[k];
        ipsi[k][c] = T(fx.i_psi(c, k));
      }
    }
    for (int k = 0; k < nm; ++k) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          jm[r][c] = jm[r][c] + fx.j1[k](r, c) * eta[k];
          jd[r][c] = jd[r][c] + fx.j1[k](r, c) * ed[k];
        }
      for (int l = 0; l < nm; ++l) {
        const Matrix3& j2 = fx.j2[k * nm + l];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) {
            jm[r][c] = jm[r][c] + j2(r, c) * eta[k] * eta[l];
            jd[r][c] = jd[r][c] + j2(r, c) * (ed[k] * eta[l] + eta[k] * ed[l]);
          }
      }
      for (int l = 0; l < nm; ++l)  // I_psi(eta) = I_psi + sum_k G_k eta_k
        for (int c = 0; c < 3; ++c) ipsi[l][c] = ipsi[l][c] + fx.g[k](c, l) * eta[k];
    }
    V3<T> ipsi_ed{};
    for (int k = 0; k < nm; ++k) ipsi_ed = add(ipsi_ed, scale(ed[k], ipsi[k]));
    const V3<T>& w = fb.w;
    const V3<T> qv_t = add(cross(w, cross(w, s)), scale(T(2.0), cross(w, spd)));
    const V3<T> qv_w = add(add(cross(w, mul(jm, w)), mul(jd, w)), cross(w, ipsi_ed));
    const V3<T> qv_tg = mul(fb.a, qv_t);
    for (int k = 0; k < 3; ++k) {
      f[v + k] = loads[b + 1].f[k] - qv_tg[k];
      f[v + 3 + k] = loads[b + 1].n[k] - qv_w[k];
    }
    for (int k = 0; k < nm; ++k) {
      // 1/2 w^T (J1_k + sum_l (J2_kl + J2_lk) eta_l) w + 2 w . G_k eta'
      M3<T> dk;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) dk[r][c] = T(fx.j1[k](r, c));
      for (int l = 0; l < nm; ++l)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) dk[r][c] = dk[r][c] + (fx.j2[k * nm + l](r, c) + fx.j2[l * nm + k](r, c)) * eta[l];
      V3<T> gk{};
      for (int c = 0; c < 3; ++c)
        for (int l = 0; l < nm; ++l) gk[c] = gk[c] + fx.g[k](c, l) * ed[l];
      const T centrifugal = 0.5 * dot(w, mul(dk, w)) + 2.0 * dot(w, gk);
      const double om2 = fx.omega2[k];
      const double damp = 2.0 * fx.damping_ratio * std::sqrt(std::max(0.0, om2));
      f[layout_.eta_dot(b) + k] = loads[b + 1].q[k] - om2 * eta[k] - damp * ed[k] + centrifugal;
    }
  }
}

template <typename T>
void Multibody::mass_times(std::span<const T> u, std::span<const T> p, std::span<const T> z,
                           std::span<T> out) const {
  using namespace mb;
  for (int i = 0; i < layout_.size(); ++i) out[i] = 0.0 * z[i];
  for (int b = 0; b < layout_.bodies; ++b) {
    const int q = layout_.q(b), v = layout_.v(b), nm = layout_.modes[b];
    for (int k = 0; k < 7 + nm; ++k) out[q + k] = z[q + k];
    const Body& body = model_.bodies[b];
    if (!body.flexible) {
      const T m = body.mass.eval<T>(p);
      for (int k = 0; k < 3; ++k) {
        out[v + k] = m * z[v + k];
        out[v + 3 + k] = body.inertia[k].eval<T>(p) * z[v + 3 + k];
      }
      continue;
    }
    const FlexibleData& fx = *body.flexible;
    const M3<T> a = rotation(&u[q + 3]);
    const V3<T> zv = {z[v], z[v + 1], z[v + 2]}, zw = {z[v + 3], z[v + 4], z[v + 5]};
    std::vector<T> eta(u.begin() + layout_.eta(b), u.begin() + layout_.eta(b) + nm);
    std::vector<T> ze(z.begin() + layout_.eta_dot(b), z.begin() + layout_.eta_dot(b) + nm);
    V3<T> s = lift<T>(fx.first_moment);
    M3<T> jm;
    for (int r = 0; r < 3; ++r) jm[r] = lift<T>(Vector3(fx.inertia.row(r).transpose()));
    std::vector<V3<T>> ipsi(nm);
    for (int k = 0; k < nm; ++k)
      for (int c = 0; c < 3; ++c) {
        s[c] = s[c] + fx.s_psi(c, k) * eta[k];
        ipsi[k][c] = T(fx.i_psi(c, k));
      }
    for (int k = 0; k < nm; ++k) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) jm[r][c] = jm[r][c] + fx.j1[k](r, c) * eta[k];
      for (int l = 0; l < nm; ++l)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) jm[r][c] = jm[r][c] + fx.j2[k * nm + l](r, c) * eta[k] * eta[l];
      for (int l = 0; l < nm; ++l)
        for (int c = 0; c < 3; ++c) ipsi[l][c] = ipsi[l][c] + fx.g[k](c, l) * eta[k];
    }
    V3<T> spz{}, ipz{};
    for (int k = 0; k < nm; ++k)
      for (int c = 0; c < 3; ++c) {
        spz[c] = spz[c] + fx.s_psi(c, k) * ze[k];
        ipz[c] = ipz[c] + ipsi[k][c] * ze[k];
      }
    // Row v: m z_v - A [S]x z_w + A S_psi z_eta.
    const V3<T> rv = add(scale(T(fx.mass), zv), mul(a, sub(spz, cross(s, zw))));
    // Row w: [S]x A^T z_v + J z_w + I_psi z_eta.
    const V3<T> atzv = mul_t(a, zv);
    const V3<T> rw = add(add(cross(s, atzv), mul(jm, zw)), ipz);
    for (int k = 0; k < 3; ++k) {
      out[v + k] = rv[k];
      out[v + 3 + k] = rw[k];
    }
    // Rows eta: S_psi^T A^T z_v + I_psi^T z_w + M_ee z_eta.
    for (int k = 0; k < nm; ++k) {
      T r = dot(ipsi[k], zw);
      for (int c = 0; c < 3; ++c) r = r + fx.s_psi(c, k) * atzv[c];
      for (int l = 0; l < nm; ++l) r = r + fx.m_ee(k, l) * ze[l];
      out[layout_.eta_dot(b) + k] = r;
    }
  }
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
