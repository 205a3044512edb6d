#pragma once
/// \file Lowest eigenpairs of K x = lambda M x by block shift-invert Lanczos with full
/// reorthogonalisation, for a shifted operator applied to many vectors at once.
///
/// Spectra's (and ARPACK's) Lanczos apply (K - sigma M)^-1 to one vector at a time. With a
/// supernodal factor a solve is bound by reading the factor from memory, so a solve with p
/// right-hand sides costs much less than p solves (docs/performance.md, "Block solves and the block Lanczos").
/// The block method needs a few block solves where the
/// single-vector one needs dozens of single solves.
///
/// Method (Grimes, Lewis and Simon, SIAM J. Matrix Anal. Appl. 15 (1994) 228-272, without
/// restarts): the operator A = (K - sigma M)^-1 M is self-adjoint in the M inner product;
/// the Krylov blocks Q_0, Q_1, ... are M-orthonormalised against all earlier blocks twice
/// (classical Gram-Schmidt, then Cholesky QR), the projection H = V^T M A V is kept whole,
/// and its Ritz pairs theta give lambda = sigma + 1/theta. A Ritz pair has converged when
/// its residual || A y - theta y ||_M = || B_{j+1} s_j || is below tol |theta|.

#include "io/eigen_types.h"

#include <functional>

namespace shimmy::reduce {

struct BlockLanczosOptions {
  /// p vectors per block. A supernodal solve costs little more for 8 right-hand sides than
  /// for 1, and 8 converged in the fewest seconds (docs/performance.md, "Block solves and the block Lanczos").
  Index block_size = 8;
  /// Relative residual of a converged Ritz pair: the vectors' error is of this order (over
  /// the relative gap), the eigenvalues' of its square; 1e-8 costs about one block solve
  /// more than 1e-6.
  double tolerance = 1e-8;
  Index max_basis = 600;  ///< the basis may not grow beyond this many vectors
  double sigma = 0.0;     ///< shift of the operator
  /// > 0: instead of a count, every eigenvalue up to this value (plus the next one).
  double max_eigenvalue = 0.0;
};

struct BlockLanczosResult {
  Vector values;   ///< ascending eigenvalues lambda
  Matrix vectors;  ///< M-orthonormal eigenvectors, one per column
  Index block_solves = 0;
  Index basis_size = 0;
};

/// `solve(X)` returns (K - sigma M)^-1 X, `apply_m(X)` returns M X, for blocks X of the
/// operator's size n. With an empty `apply_m` the inner product is the Euclidean one and
/// `solve` is a symmetric operator applied to the basis itself, e.g. L^-1 M L^-T with
/// K = L L^T: then no products with M are stored (a basis' worth of memory less), and the
/// returned vectors are the operator's orthonormal eigenvectors y (x = L^-T y solves
/// K x = lambda M x). Finds the `count` eigenvalues nearest above sigma (the lowest when
/// sigma is at or below the spectrum), or with options.max_eigenvalue > 0 all those up to
/// it. The start block is deterministic, so runs repeat bit for bit. Operators of at most
/// 300 rows are solved whole (dense); so are those of at most 10,000 when the count is a
/// quarter of them or more than the basis holds, and those of at most 3000 rows whose basis
/// reaches max_basis before the pairs converge. Larger ones then throw NumericalError, at
/// once for a count above block_lanczos_capacity.
/// The most eigenpairs `block_lanczos` delivers by count for an operator of n rows: all of
/// them up to 10,000 rows (solved whole when the basis cannot hold them), else what the
/// basis holds beside one block.
[[nodiscard]] Index block_lanczos_capacity(Index n, const BlockLanczosOptions& options);

[[nodiscard]] BlockLanczosResult block_lanczos(Index n, const std::function<Matrix(const Matrix&)>& solve,
                                               const std::function<Matrix(const Matrix&)>& apply_m, Index count,
                                               const BlockLanczosOptions& options);

}  // namespace shimmy::reduce
