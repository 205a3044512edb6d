#pragma once
/// \file The internal / boundary partition of a part's K and M on the independent DOFs of
/// its interface couplings (u = T u_hat, mesh/interface.h), without forming T^T K T: what
/// the Craig-Bampton reduction (craig_bampton.h) takes of the FE matrices.

#include "io/eigen_types.h"
#include "mesh/fe_model.h"

#include <vector>

namespace shimmy::reduce {

/// The internal / boundary blocks of K_hat = T^T K T and M_hat = T^T M T, all that the
/// reduction needs of the FE matrices (besides the optional full free-free solve).
struct PartitionedMatrices {
  std::vector<Index> internal;  ///< independent-DOF index of each internal DOF, increasing
  SparseMatrix k_ii, m_ii;      ///< lower triangles, n_i x n_i
  SparseMatrix k_ib, m_ib;      ///< n_i x n_b
  Matrix k_bb, m_bb;            ///< n_b x n_b
};

enum class PartitionBlocks {
  all,        ///< the K and the M blocks
  stiffness,  ///< k_ii, k_ib, k_bb only
  mass,       ///< m_ii, m_ib, m_bb only (with `internal`)
};

/// Partitions the model's K and/or M (which must be loaded) without forming K_hat.
[[nodiscard]] PartitionedMatrices partition(const mesh::FeModel& model, PartitionBlocks which = PartitionBlocks::all);

/// The FE node of every internal DOF (a group of its own for master DOFs): what
/// SparseCholesky orders K_ii by.
[[nodiscard]] std::vector<Index> node_groups(const mesh::FeModel& model, const std::vector<Index>& internal);

}  // namespace shimmy::reduce
