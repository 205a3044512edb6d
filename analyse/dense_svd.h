#pragma once
/// \file The singular value decomposition of a dense matrix (Eigen's divide-and-conquer
/// BDCSVD), in a unit of its own: its templates are the costliest to compile in the tree,
/// and the code that needs an SVD should not pay for them again.

#include "io/eigen_types.h"

namespace shimmy::analyse {

/// A = U diag(s) V^T with s descending; U (V) is empty unless asked for, and then square
/// (the full bases: their trailing columns span the left (right) null space).
struct Svd {
  Vector singular_values;
  Matrix u;
  Matrix v;
};

[[nodiscard]] Svd full_svd(const Matrix& a, bool want_u, bool want_v);

}  // namespace shimmy::analyse
