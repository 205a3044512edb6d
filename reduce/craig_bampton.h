#pragma once
/// \file Craig-Bampton reduction of one part and its orthogonalisation (REFERENCE.md §3,
/// eqs. 7.21-7.35). Works on the independent DOFs u_hat of the part's interface couplings
/// (u = T u_hat, mesh/interface.h): boundary DOFs b are the masters' chosen DOFs, every
/// other independent DOF is internal (i).
///
///   T_ib = -K_ii^-1 K_ib              static constraint modes (one CHOLMOD factor of K_ii)
///   (K_ii - w^2 M_ii) phi = 0         n_k fixed-interface modes (block shift-invert Lanczos,
///                                     or Spectra's, on the same factor)
///   Psi_CB = [[I, 0], [T_ib, Phi_ik]],  K_CB = Psi_CB^T K Psi_CB,  M_CB = Psi_CB^T M Psi_CB
///   (K_CB - w^2 M_CB) xi = 0          orthogonalisation; rigid-body xi removed
///   Psi = Psi_CB Xi_fl                the elastic mode set of the multibody model

#include "io/eigen_types.h"
#include "mesh/fe_model.h"
#include "reduce/partition.h"

#include <functional>
#include <string>
#include <vector>

namespace shimmy::reduce {

/// The solver of the fixed-interface modes. Both reuse the one factor of K_ii.
enum class Eigensolver {
  block_lanczos,  ///< block shift-invert Lanczos (reduce/block_lanczos.h): a few block solves
  spectra,        ///< Spectra's single-vector shift-invert Lanczos: the cross-check
};

struct ReduceOptions {
  int n_fixed_modes = 0;          ///< n_k fixed-interface normal modes
  double max_frequency_hz = 0.0;  ///< > 0: keep all fixed-interface modes below this instead
  double shift_hz = 0.0;          ///< shift of the shift-invert solver (0 reuses the K_ii factor)
  int n_free_free = 0;            ///< > 0: also solve this many full FE free-free modes (comparison)
  double modal_damping = 0.0;     ///< damping ratio given to every elastic mode
  Eigensolver eigensolver = Eigensolver::block_lanczos;
  bool progress = true;
};

/// Everything the reduction produces for one part.
struct ModeSet {
  Index n_boundary = 0;
  Index n_fixed = 0;  ///< n_k kept
  std::vector<std::string> boundary_labels;
  Vector fixed_interface_hz;  ///< n_k fixed-interface frequencies [Hz]
  Matrix k_cb;                ///< (n_b + n_k)^2 reduced stiffness [SI]
  Matrix m_cb;                ///< (n_b + n_k)^2 reduced mass
  Matrix xi;                  ///< (n_b + n_k) x n_m orthogonalised elastic vectors (M_CB-normalised)
  Vector omega2;              ///< n_m eigenvalues w^2 of the elastic vectors [rad^2/s^2]
  Matrix rigid_xi;            ///< removed rigid-body vectors
  Vector rigid_omega2;        ///< their eigenvalues (round-off)
  Vector rigid_projection;    ///< their M-projection on the six rigid motions (~1)
  Matrix psi;                 ///< n_fe_dof x n_m: the mode set at every FE DOF
  Matrix psi_masters;         ///< (6 n_interfaces) x n_m: master translations and rotations
  Matrix psi_cb;              ///< n_fe_dof x (n_b + n_k): Craig-Bampton shapes (constraint + fixed modes)
  Vector free_free_hz;        ///< optional full FE free-free elastic frequencies [Hz]
  Vector damping_ratio;       ///< n_m modal damping ratios
  [[nodiscard]] Index n_modes() const { return omega2.size(); }
  [[nodiscard]] Vector frequencies_hz() const;
};

/// Reduces a meshed part. Throws InputError for no boundary DOFs or n_k larger than the
/// internal DOFs, and NumericalError when K_ii is singular: naming the free motion when the
/// interfaces do not hold the part, or the first node of an inner mechanism.
[[nodiscard]] ModeSet craig_bampton(const mesh::FeModel& model, const ReduceOptions& options);

/// The same from blocks partitioned beforehand: the caller may then release the model's K
/// and M (they are used again only by the full free-free solve, n_free_free > 0), which
/// keeps them out of the memory peak of the factorisation. The blocks are taken over (K_ii
/// goes into the factor): an rvalue reference, because Eigen 3.4's SparseMatrix has no
/// move constructor and a by-value parameter would copy K_ii and M_ii.
///
/// `blocks` may come without the M blocks (PartitionBlocks::stiffness): `mass_blocks()`
/// then gives them (partition(..., PartitionBlocks::mass)) once K_ii is factored, or before
/// that with a shift. M_ii is not needed by the factorisation, the memory peak of the
/// reduction (docs/performance.md, "Memory of the stage").
[[nodiscard]] ModeSet craig_bampton(const mesh::FeModel& model, PartitionedMatrices&& blocks,
                                    const ReduceOptions& options,
                                    const std::function<PartitionedMatrices()>& mass_blocks = {});

}  // namespace shimmy::reduce
