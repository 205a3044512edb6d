#pragma once
/// \file The inertia of a flexible body at its modal coordinates eta (and their rates), from
/// the invariants of its mode set (reduce/invariants.h; REFERENCE.md section 2):
///   S(eta) = S + S_psi eta,   J(eta) = J + sum_k J1_k eta_k + sum_kl J2_kl eta_k eta_l,
///   I_psi(eta) = I_psi + sum_k G_k eta_k,
/// and the rates S_psi eta' and J' that the quadratic-velocity terms need. One routine for
/// the equations of motion and for the mass matrix, so that the two cannot disagree.
///
/// J(eta) is symmetric, so it is evaluated as its six entries t = xx, yy, zz, xy, xz, yz,
/// each a quadratic form in eta (FlexibleData::prepare_inertia_forms):
///   J_t(eta) = J0_t + J1_t . eta + eta^T A_t eta,   A_t symmetric,
/// through the vectors y_t = A_t eta, which also give the rates (J_t' = J1_t . eta' +
/// 2 eta'^T y_t) and the derivatives the modal equations need (dJ_t/deta_k = J1_t,k +
/// 2 y_t,k). With dual numbers the cost is in the products: 6 m^2 of a constant and a
/// number here, against 27 m^2 and 3 m^2 products of two numbers summing J2_kl entry by
/// entry (2026-12-18: a third of a forward-mode F_u on the nose gear).

#include "assemble/kinematics.h"
#include "assemble/model.h"
#include "io/check.h"

#include <array>
#include <vector>

namespace shimmy::assemble {

/// The rows and columns of J's six entries, in the order of FlexibleData's forms.
inline constexpr std::array<std::array<int, 2>, 6> k_inertia_entries = {
    {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}}};

template <typename T>
struct FlexibleInertia {
  V3<T> s;                   // S(eta), the first moment
  M3<T> j;                   // J(eta), symmetric
  std::vector<V3<T>> i_psi;  // columns of I_psi(eta): flexible_inertia only (empty with rates)
  V3<T> s_rate{};            // S_psi eta' (with rates)
  M3<T> j_rate{};            // J' (with rates)
  std::vector<T> a_eta;      // y_t = A_t eta, 6 x m t major (with rates): dJ_t/deta_k = J1_t,k + 2 y_t,k
};

namespace detail {
// Accumulated in locals, which the compiler knows alias neither the invariants nor the
// coordinates (the result's storage is the caller's).
template <bool Rates, typename T>
FlexibleInertia<T> flexible_inertia(const FlexibleData& fx, const std::vector<T>& eta, const std::vector<T>& ed) {
  const int nm = fx.modes();
  SHIMMY_CHECK(fx.j2_forms.size() == static_cast<std::size_t>(6 * nm * nm) &&
                   fx.j1_forms.size() == static_cast<std::size_t>(6 * nm),
               "flexible_inertia: the inertia forms of {} are not prepared", fx.file);
  FlexibleInertia<T> out;
  out.s = mb::lift<T>(fx.first_moment);
  mb::add_modal(out.s, fx.s_psi, 0, eta);
  if constexpr (Rates) mb::add_modal(out.s_rate, fx.s_psi, 0, ed);
  const double* a = fx.j2_forms.data();
  const double* b = fx.j1_forms.data();
  if constexpr (Rates) out.a_eta.resize(static_cast<std::size_t>(6 * nm));
  for (int t = 0; t < 6; ++t) {
    const auto [r, c] = k_inertia_entries[t];
    T value = T(fx.j0_forms[static_cast<std::size_t>(t)]);
    T rate{};
    for (int k = 0; k < nm; ++k) {
      const double* row = a + (t * nm + k) * nm;
      T y = row[0] * eta[0];
      for (int l = 1; l < nm; ++l) y = y + row[l] * eta[l];
      value = value + (b[t * nm + k] + y) * eta[k];  // J1_t,k eta_k + eta_k (A_t eta)_k
      if constexpr (Rates) {
        rate = rate + (b[t * nm + k] + 2.0 * y) * ed[k];
        out.a_eta[static_cast<std::size_t>(t * nm + k)] = y;
      }
    }
    out.j[r][c] = value;
    out.j[c][r] = value;
    if constexpr (Rates) {
      out.j_rate[r][c] = rate;
      out.j_rate[c][r] = rate;
    }
  }
  if constexpr (!Rates) {
    out.i_psi.resize(nm);
    for (int l = 0; l < nm; ++l)
      for (int c = 0; c < 3; ++c) {
        T sum = T(fx.i_psi(c, l));
        for (int k = 0; k < nm; ++k) sum = sum + fx.g[k](c, l) * eta[k];
        out.i_psi[l][c] = sum;
      }
  }
  return out;
}
}  // namespace detail

/// The inertia at eta for the mass matrix: S, J and I_psi.
template <typename T>
FlexibleInertia<T> flexible_inertia(const FlexibleData& fx, const std::vector<T>& eta) {
  return detail::flexible_inertia<false>(fx, eta, eta);
}

/// The inertia at eta with its rates for the equations of motion: S, J, their rates and
/// the vectors A_t eta (not I_psi: its product with eta' is G's, body_dynamics.h).
template <typename T>
FlexibleInertia<T> flexible_inertia_with_rates(const FlexibleData& fx, const std::vector<T>& eta,
                                               const std::vector<T>& eta_dot) {
  return detail::flexible_inertia<true>(fx, eta, eta_dot);
}

}  // namespace shimmy::assemble
