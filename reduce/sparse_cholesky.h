#pragma once
/// \file A supernodal sparse Cholesky factor (CHOLMOD) of a symmetric positive definite FE
/// matrix, ordered by nested dissection of its node graph.
///
/// The fill-reducing ordering is computed on the graph of DOF groups (the FE nodes: three
/// DOFs each) rather than on the scalar graph: METIS then sees a graph nine times smaller,
/// orders it several times faster, and gives the same fill (docs/performance.md, "Ordering
/// on the node graph"). The factor answers block solves with
/// many right-hand sides at once, which cost little more than one: the supernodal
/// triangular solves then read the factor once for all of them.
///
/// The supernodal LL^T factor is kept without the upper triangles of its diagonal blocks,
/// which CHOLMOD stores and never uses (a seventh of the factor), and solved by
/// shimmy's own supernodal triangular solves (dtrsm and dgemm per panel of 32 columns, as
/// CHOLMOD's; level-2 BLAS for one right-hand side), which can also apply L^-1 and L^-T
/// alone.

#include "io/eigen_types.h"

#include <memory>
#include <span>

namespace shimmy::reduce {

/// Thrown when the matrix is not positive definite (LL^T), or has a zero pivot (LDL^T);
/// `column` is the first failing column of the original (unpermuted) matrix.
struct NotPositiveDefinite {
  Index column = -1;
};

enum class Factorization {
  llt,   ///< supernodal L L^T: positive definite matrices (fast, BLAS-3)
  ldlt,  ///< simplicial L D L^T without pivoting: symmetric indefinite matrices whose
         ///< leading minors are regular, e.g. K - sigma M with sigma inside the spectrum
};

class SparseCholesky {
 public:
  /// Factors the symmetric matrix whose lower triangle is `lower`. `group[k]` is the FE
  /// node of row k (rows of one node are ordered together); empty: every row on its own.
  /// Throws NotPositiveDefinite when the matrix is not positive definite (or, for ldlt,
  /// meets a zero pivot).
  SparseCholesky(const SparseMatrix& lower, std::span<const Index> group, Factorization kind = Factorization::llt);
  /// The same, releasing `lower` as soon as the factor's own (permuted) copy is made: for
  /// the largest matrices, one matrix less in memory during the factorisation.
  SparseCholesky(SparseMatrix&& lower, std::span<const Index> group, Factorization kind = Factorization::llt);
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  /// X = A^-1 B for all columns of B in one supernodal solve.
  [[nodiscard]] Matrix solve(const Matrix& b) const;
  /// With A = P^T L L^T P (the supernodal LL^T only): Y = L^-1 P B, and X = P^T L^-T Y. For
  /// the symmetric operator L^-1 P M P^T L^-T of a shift-invert Lanczos.
  [[nodiscard]] Matrix solve_lower(const Matrix& b) const;
  [[nodiscard]] Matrix solve_upper(const Matrix& y) const;

  [[nodiscard]] Index rows() const;
  /// The number of negative entries of D in A = P^T L D L^T P (the ldlt factor; 0 for llt):
  /// by Sylvester's law of inertia, for A = K - sigma M the number of eigenvalues below sigma.
  [[nodiscard]] Index negative_pivots() const;
  [[nodiscard]] double factor_nonzeros() const;   ///< nonzeros of L
  [[nodiscard]] double factor_flops() const;      ///< floating-point operations of the factorisation
  [[nodiscard]] double factor_megabytes() const;  ///< storage of L [MiB], relaxed supernodes included

 private:
  void factorize(const SparseMatrix& lower, SparseMatrix* release, std::span<const Index> group, Factorization kind);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shimmy::reduce
