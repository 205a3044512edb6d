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
#include "io/error.h"

#include <string>
#include <vector>

namespace shimmy::reduce {

struct Invariants {
  double mass = 0.0;
  Vector3 first_moment = Vector3::Zero();
  Matrix3 inertia = Matrix3::Zero();
  Matrix s_psi;             ///< 3 x n_m
  Matrix i_psi;             ///< 3 x n_m
  Matrix m_ee;              ///< n_m x n_m
  std::vector<Matrix3> j1;  ///< n_m
  std::vector<Matrix3> j2;  ///< n_m * n_m, index k * n_m + l
  std::vector<Matrix> g;    ///< n_m of 3 x n_m
};

/// Skew matrix [a]x with [a]x b = a x b.
[[nodiscard]] Matrix3 skew(const Vector3& a);

/// `node_mass` per node (n_nodes), `nodes` 3 x n_nodes, `psi` (3 n_nodes) x n_m.
[[nodiscard]] Invariants inertia_invariants(const Points& nodes, const Vector& node_mass, const Matrix& psi);

/// The same invariants from the consistent mass matrix M (3 n_nodes square): with the
/// rigid fields R_t (translations) and X(w) (rows -[w_i]x: the field w x theta ... of a
/// rotation theta), m = tr(R_t^T M R_t)/3, S = R_t^T M x, J = X(x)^T M X(x),
/// S_psi = R_t^T M Psi, I_psi = X(x)^T M Psi, M_ee = Psi^T M Psi,
/// J1_k = X(x)^T M X(psi_k) + transpose, J2_kl = X(psi_k)^T M X(psi_l),
/// G_k = X(psi_k)^T M Psi. This is the FE model's exact kinetic energy under the floating
/// frame kinematics; with M-orthogonal rigid-body removal S_psi = I_psi = 0 and M_ee = I,
/// so a body clamped at an interface keeps the FE fixed-interface frequencies.
[[nodiscard]] Invariants consistent_invariants(const SparseMatrix& mass, const Points& nodes, const Matrix& psi);

/// Where a mode set's invariants were read from, for messages: the datasets' names in
/// their file (modes.h5: "/invariants/J2"; a multibody model.h5: "/flexible/<body>/j2").
struct InvariantNames {
  std::string mass, first_moment, inertia, s_psi, i_psi, m_ee, j1, j2, g;
};

/// A dataset read from `file` holds finite values only; InputError naming it otherwise.
template <typename Derived>
void check_finite(const Eigen::DenseBase<Derived>& values, const std::string& file, const std::string& dataset) {
  if (!values.allFinite()) throw input_error("{}: {} holds NaN or Inf; expected finite values", file, dataset);
}

/// What the equations of motion rely on in invariants read from a file: finite values, a
/// positive mass, and the symmetries of the invariants of a symmetric mass matrix (the
/// inertia, M_ee and each J1_k symmetric, J2_lk = J2_kl^T), each to 1e-9 of the largest
/// entry of its kind. The multibody model evaluates J(eta) from the symmetric part of J2
/// (assemble/flexible_inertia.h): a set without these symmetries is not a body's.
/// InputError naming `file` and the dataset otherwise.
void check_invariants(const Invariants& inv, const std::string& file, const InvariantNames& names);

/// Whether principal moments of inertia (in any order) are some mass distribution's: none
/// negative, the largest positive, and each at most the sum of the other two (to 1e-9 of
/// it; a flat plate's polar moment is the sum). check_invariants and the model file's rigid
/// bodies ask it. With `scale`, the moments' round-off is also allowed for to 1e-9 of it
/// (moments taken to the centre of mass from larger ones about another point).
[[nodiscard]] bool possible_principal_moments(double a, double b, double c, double scale = 0.0);

/// The modal stiffness omega^2 of elastic modes: finite and >= 0 (to 1e-9 of the largest).
/// InputError naming `file`, `name` and the mode otherwise.
void check_modal_stiffness(const Vector& omega2, const std::string& file, const std::string& name);

}  // namespace shimmy::reduce
