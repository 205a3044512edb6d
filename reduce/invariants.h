#pragma once
/// \file Inertia invariants of a flexible body in the floating frame of reference
/// (REFERENCE.md §2, eqs. 7.4-7.20; Shabana, "Dynamics of Multibody Systems", ch. 5).
/// From nodal masses m_i, undeformed positions x_i and mode shapes Psi_i (3 x n_m):
///
///   mass          m        = sum m_i
///   first moment  S        = sum m_i x_i                              (3)
///   inertia       J        = sum m_i [x_i]x^T [x_i]x                  (3 x 3, about the body origin)
///   S_psi                  = sum m_i Psi_i                            (3 x n_m, translation-mode coupling)
///   I_psi                  = sum m_i [x_i]x Psi_i                     (3 x n_m, rotation-mode coupling)
///   M_ee                   = sum m_i Psi_i^T Psi_i                    (n_m x n_m)
///   J1_k                   = sum m_i ([x_i]x^T [psi_ik]x + [psi_ik]x^T [x_i]x)   (n_m of 3 x 3)
///   J2_kl                  = sum m_i [psi_ik]x^T [psi_il]x            (n_m x n_m of 3 x 3)
///   G_k                    = sum m_i [psi_ik]x Psi_i                  (n_m of 3 x n_m)
///
/// so that J(eta) = J + sum_k J1_k eta_k + sum_kl J2_kl eta_k eta_l, I_psi(eta) = I_psi +
/// sum_k G_k eta_k, and the quadratic-velocity terms follow (Shabana 5.4).

#include "io/eigen_types.h"

#include <vector>

namespace shimmy::reduce {

struct Invariants {
  double mass = 0.0;
  Vector3 first_moment = Vector3::Zero();
  Matrix3 inertia = Matrix3::Zero();
  Matrix s_psi;                  ///< 3 x n_m
  Matrix i_psi;                  ///< 3 x n_m
  Matrix m_ee;                   ///< n_m x n_m
  std::vector<Matrix3> j1;       ///< n_m
  std::vector<Matrix3> j2;       ///< n_m * n_m, index k * n_m + l
  std::vector<Matrix> g;         ///< n_m of 3 x n_m
};

/// Skew matrix [a]x with [a]x b = a x b.
[[nodiscard]] Matrix3 skew(const Vector3& a);

/// `node_mass` per node (n_nodes), `nodes` 3 x n_nodes, `psi` (3 n_nodes) x n_m.
[[nodiscard]] Invariants inertia_invariants(const Points& nodes, const Vector& node_mass, const Matrix& psi);

}  // namespace shimmy::reduce
