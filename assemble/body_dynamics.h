#pragma once
/// \file The equations of each body: kinematics r' = v, e' = 1/2 L(e)^T w + mu e, the
/// Euler-parameter normalisation, gravity, and the dynamics of a rigid body (Euler's
/// equations in body axes) or of a flexible body in the floating frame of reference with
/// full inertia coupling (REFERENCE.md section 2). With the inertia of flexible_inertia.h,
/// the mass matrix on (v, w, eta') is
///   [ m I          -A [S]x    A S_psi ]
///   [ [S]x A^T      J(eta)    I_psi   ]
///   [ S_psi^T A^T   I_psi^T   M_ee    ]
/// and the quadratic-velocity terms, from the virtual work of the nodal accelerations, are
///   v:   -A (w x (w x S) + 2 w x S_psi eta'),
///   w:   -w x J w - J' w - w x I_psi eta',
///   eta_k: +1/2 w^T (J1_k + sum_l (J2_kl + J2_lk) eta_l) w + 2 w . G_k eta'.

#include "assemble/configuration.h"
#include "assemble/flexible_inertia.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace shimmy::assemble {

/// Gravity on every body (on a flexible body through its first moment and S_psi).
template <typename T>
void add_gravity(const Configuration<T>& cfg, Loads<T>& loads) {
  using namespace mb;
  const Model& model = cfg.model();
  for (int b = 0; b < cfg.layout().bodies; ++b) {
    const Body& body = model.bodies[b];
    Load<T>& l = loads[b + 1];
    if (!body.flexible) {
      l.f = add(l.f, scale(body.mass.eval<T>(cfg.parameters()), lift<T>(model.gravity)));
      continue;
    }
    const FlexibleData& fx = *body.flexible;
    const V3<T> g = lift<T>(model.gravity);
    l.f = add(l.f, scale(fx.mass, g));
    const V3<T> gb = mul_t(cfg.frame(b).a, g);
    V3<T> s = lift<T>(fx.first_moment);
    add_modal(s, fx.s_psi, 0, cfg.frame(b).eta);
    l.n = add(l.n, cross(s, gb));
    add_modal_transpose(l.q, fx.s_psi, 0, gb);
  }
}

/// Body b's rows of F: kinematics (corrected by the reactions `ggl` of the velocity
/// multipliers in the stabilised form, zero otherwise), normalisation, and the dynamics
/// under the generalised load `load`.
template <typename T>
void body_equations(const Configuration<T>& cfg, int b, std::span<const T> u, const Load<T>& load, const Load<T>& ggl,
                    std::span<T> f) {
  using namespace mb;
  const Layout& layout = cfg.layout();
  const int q = layout.q(b), v = layout.v(b), eu = layout.euler(b), nm = layout.modes[b];
  const Frame<T>& fb = cfg.frame(b);
  for (int k = 0; k < 3; ++k) f[q + k] = u[v + k] + ggl.f[k];
  const T e0 = u[q + 3], e1 = u[q + 4], e2 = u[q + 5], e3 = u[q + 6];
  // e' = 1/2 L^T (w + 4 n_nu) + mu e, L = [-e1 e0 e3 -e2; -e2 -e3 e0 e1; -e3 e2 -e1 e0].
  const T w0 = fb.w[0] + 4.0 * ggl.n[0], w1 = fb.w[1] + 4.0 * ggl.n[1], w2 = fb.w[2] + 4.0 * ggl.n[2], mu_e = u[eu];
  f[q + 3] = 0.5 * (-e1 * w0 - e2 * w1 - e3 * w2) + mu_e * e0;
  f[q + 4] = 0.5 * (e0 * w0 - e3 * w1 + e2 * w2) + mu_e * e1;
  f[q + 5] = 0.5 * (e3 * w0 + e0 * w1 - e1 * w2) + mu_e * e2;
  f[q + 6] = 0.5 * (-e2 * w0 + e1 * w1 + e0 * w2) + mu_e * e3;
  f[eu] = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3 - 1.0;
  const Body& body = cfg.model().bodies[b];
  const auto p = cfg.parameters();
  if (!body.flexible) {
    const V3<T> jw = {body.inertia[0].eval<T>(p) * fb.w[0], body.inertia[1].eval<T>(p) * fb.w[1],
                      body.inertia[2].eval<T>(p) * fb.w[2]};
    const V3<T> gyro = cross(fb.w, jw);
    for (int k = 0; k < 3; ++k) {
      f[v + k] = load.f[k];
      f[v + 3 + k] = load.n[k] - gyro[k];
    }
    return;
  }
  // Flexible body: eta' = eta_dot (+ GGL), and the FFRF dynamics.
  const FlexibleData& fx = *body.flexible;
  for (int k = 0; k < nm; ++k) f[layout.eta(b) + k] = fb.eta_dot[k] + ggl.q[k];
  const std::vector<T>& eta = fb.eta;
  const std::vector<T>& ed = fb.eta_dot;
  const FlexibleInertia<T> in = flexible_inertia_with_rates(fx, eta, ed);
  // G_k eta' for each mode, and with them I_psi(eta) eta' = I_psi eta' + sum_k eta_k G_k eta'.
  std::vector<V3<T>> g_ed(nm);
  V3<T> ipsi_ed{};
  add_modal(ipsi_ed, fx.i_psi, 0, ed);
  for (int k = 0; k < nm; ++k) {
    for (int c = 0; c < 3; ++c) {
      T sum = fx.g[k](c, 0) * ed[0];
      for (int l = 1; l < nm; ++l) sum = sum + fx.g[k](c, l) * ed[l];
      g_ed[k][c] = sum;
    }
    ipsi_ed = add(ipsi_ed, scale(eta[k], g_ed[k]));
  }
  const V3<T>& w = fb.w;
  const V3<T> qv_t = add(cross(w, cross(w, in.s)), scale(T(2.0), cross(w, in.s_rate)));
  const V3<T> qv_w = add(add(cross(w, mul(in.j, w)), mul(in.j_rate, w)), cross(w, ipsi_ed));
  const V3<T> qv_tg = mul(fb.a, qv_t);
  for (int k = 0; k < 3; ++k) {
    f[v + k] = load.f[k] - qv_tg[k];
    f[v + 3 + k] = load.n[k] - qv_w[k];
  }
  // 1/2 w^T dJ/deta_k w = sum_t ww_t dJ_t/deta_k over J's six entries (flexible_inertia.h),
  // the products of w halved on the diagonal.
  std::array<T, 6> ww;
  for (int t = 0; t < 6; ++t) {
    const auto [r, c] = k_inertia_entries[t];
    ww[t] = (r == c ? 0.5 : 1.0) * (w[r] * w[c]);
  }
  const double* j1 = fx.j1_forms.data();
  for (int k = 0; k < nm; ++k) {
    // 1/2 w^T (J1_k + sum_l (J2_kl + J2_lk) eta_l) w + 2 w . G_k eta'
    T centrifugal = 2.0 * dot(w, g_ed[k]);
    for (int t = 0; t < 6; ++t)
      centrifugal = centrifugal + ww[t] * (j1[t * nm + k] + 2.0 * in.a_eta[static_cast<std::size_t>(t * nm + k)]);
    const double om2 = fx.omega2[k];
    const double damp = 2.0 * fx.damping_ratio * std::sqrt(std::max(0.0, om2));
    f[layout.eta_dot(b) + k] = load.q[k] - om2 * eta[k] - damp * ed[k] + centrifugal;
  }
}

/// Body b's rows of B z: identity on the positions, the mass matrix on the velocities.
template <typename T>
void body_mass_times(const Model& model, const Layout& layout, int b, std::span<const T> u, std::span<const T> p,
                     std::span<const T> z, std::span<T> out) {
  using namespace mb;
  const int q = layout.q(b), v = layout.v(b), nm = layout.modes[b];
  for (int k = 0; k < 7 + nm; ++k) out[q + k] = z[q + k];
  const Body& body = model.bodies[b];
  if (!body.flexible) {
    const T m = body.mass.eval<T>(p);
    for (int k = 0; k < 3; ++k) {
      out[v + k] = m * z[v + k];
      out[v + 3 + k] = body.inertia[k].eval<T>(p) * z[v + 3 + k];
    }
    return;
  }
  const FlexibleData& fx = *body.flexible;
  const M3<T> a = rotation(&u[q + 3]);
  const V3<T> zv = {z[v], z[v + 1], z[v + 2]}, zw = {z[v + 3], z[v + 4], z[v + 5]};
  const std::vector<T> eta(u.begin() + layout.eta(b), u.begin() + layout.eta(b) + nm);
  const std::vector<T> ze(z.begin() + layout.eta_dot(b), z.begin() + layout.eta_dot(b) + nm);
  const FlexibleInertia<T> in = flexible_inertia(fx, eta);
  V3<T> spz{}, ipz{};
  for (int k = 0; k < nm; ++k)
    for (int c = 0; c < 3; ++c) {
      spz[c] = spz[c] + fx.s_psi(c, k) * ze[k];
      ipz[c] = ipz[c] + in.i_psi[k][c] * ze[k];
    }
  // Row v: m z_v - A [S]x z_w + A S_psi z_eta.
  const V3<T> rv = add(scale(T(fx.mass), zv), mul(a, sub(spz, cross(in.s, zw))));
  // Row w: [S]x A^T z_v + J z_w + I_psi z_eta.
  const V3<T> atzv = mul_t(a, zv);
  const V3<T> rw = add(add(cross(in.s, atzv), mul(in.j, zw)), ipz);
  for (int k = 0; k < 3; ++k) {
    out[v + k] = rv[k];
    out[v + 3 + k] = rw[k];
  }
  // Rows eta: S_psi^T A^T z_v + I_psi^T z_w + M_ee z_eta.
  for (int k = 0; k < nm; ++k) {
    T r = dot(in.i_psi[k], zw);
    for (int c = 0; c < 3; ++c) r = r + fx.s_psi(c, k) * atzv[c];
    for (int l = 0; l < nm; ++l) r = r + fx.m_ee(k, l) * ze[l];
    out[layout.eta_dot(b) + k] = r;
  }
}

}  // namespace shimmy::assemble
