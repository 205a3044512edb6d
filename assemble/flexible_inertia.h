#pragma once
/// \file The inertia of a flexible body at its modal coordinates eta (and their rates), from
/// the invariants of its mode set (reduce/invariants.h; REFERENCE.md section 2):
///   S(eta) = S + S_psi eta,   J(eta) = J + sum_k J1_k eta_k + sum_kl J2_kl eta_k eta_l,
///   I_psi(eta) = I_psi + sum_k G_k eta_k,
/// and the rates S_psi eta' and J' that the quadratic-velocity terms need. One routine for
/// the equations of motion and for the mass matrix, so that the two cannot disagree.

#include "assemble/kinematics.h"
#include "assemble/model.h"

#include <vector>

namespace shimmy::assemble {

template <typename T>
struct FlexibleInertia {
  V3<T> s;                   // S(eta), the first moment
  M3<T> j;                   // J(eta)
  std::vector<V3<T>> i_psi;  // columns of I_psi(eta)
  V3<T> s_rate{};            // S_psi eta' (with rates)
  M3<T> j_rate{};            // J' (with rates)
};

/// The inertia at eta; with `eta_dot`, also its rates.
template <typename T>
FlexibleInertia<T> flexible_inertia(const FlexibleData& fx, const std::vector<T>& eta,
                                    const std::vector<T>* eta_dot = nullptr);

namespace detail {
// Accumulated in locals, which the compiler knows alias neither the invariants nor the
// coordinates (the result's storage is the caller's), in one pass over the invariants
// for the inertia and its rates.
template <bool Rates, typename T>
FlexibleInertia<T> flexible_inertia(const FlexibleData& fx, const std::vector<T>& eta, const std::vector<T>& ed) {
  const int nm = fx.modes();
  V3<T> s = mb::lift<T>(fx.first_moment), s_rate{};
  M3<T> j, j_rate{};
  for (int r = 0; r < 3; ++r) j[r] = mb::lift<T>(Vector3(fx.inertia.row(r).transpose()));
  std::vector<V3<T>> i_psi(nm);
  for (int k = 0; k < nm; ++k)
    for (int c = 0; c < 3; ++c) i_psi[k][c] = T(fx.i_psi(c, k));
  mb::add_modal(s, fx.s_psi, 0, eta);
  if constexpr (Rates) mb::add_modal(s_rate, fx.s_psi, 0, ed);
  for (int k = 0; k < nm; ++k) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        j[r][c] = j[r][c] + fx.j1[k](r, c) * eta[k];
        if constexpr (Rates) j_rate[r][c] = j_rate[r][c] + fx.j1[k](r, c) * ed[k];
      }
    for (int l = 0; l < nm; ++l) {
      const Matrix3& j2 = fx.j2[k * nm + l];
      // The pair's products once, not once per entry of J2_kl: with dual numbers they are
      // the costly operations (a product of two duals is 2N + 1 multiplications, one of a
      // dual and a constant N + 1).
      const T kl = eta[k] * eta[l];
      T kl_rate{};
      if constexpr (Rates) kl_rate = ed[k] * eta[l] + eta[k] * ed[l];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          j[r][c] = j[r][c] + j2(r, c) * kl;
          if constexpr (Rates) j_rate[r][c] = j_rate[r][c] + j2(r, c) * kl_rate;
        }
    }
    for (int l = 0; l < nm; ++l)
      for (int c = 0; c < 3; ++c) i_psi[l][c] = i_psi[l][c] + fx.g[k](c, l) * eta[k];
  }
  return {s, j, std::move(i_psi), s_rate, j_rate};
}
}  // namespace detail

template <typename T>
FlexibleInertia<T> flexible_inertia(const FlexibleData& fx, const std::vector<T>& eta, const std::vector<T>* eta_dot) {
  return eta_dot ? detail::flexible_inertia<true>(fx, eta, *eta_dot) : detail::flexible_inertia<false>(fx, eta, eta);
}

}  // namespace shimmy::assemble
