#pragma once
/// \file Square LU solves, dense (Eigen partial pivoting on the row- and column-equilibrated
/// matrix, after the unknowns that need no pivoting) or sparse (SuiteSparse UMFPACK), real
/// or complex, behind one type.

#include "analyse/system.h"

#include <memory>
#include <utility>

namespace shimmy::analyse {

namespace detail {
/// The power of two nearest 1/m (1 for a zero or non-finite m): scaling by it is exact.
[[nodiscard]] double inverse_power_of_two(double m);
}  // namespace detail

/// LU factors of a square matrix; chooses dense or sparse storage at `factor` time.
template <typename Scalar>
class LuSolver {
 public:
  using Sparse = Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int>;
  using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

  LuSolver();
  ~LuSolver();
  LuSolver(LuSolver&&) noexcept;
  LuSolver& operator=(LuSolver&&) noexcept;

  /// Factors `a`; returns false when it is numerically singular.
  bool factor(const Sparse& a, bool sparse);
  /// The same from a dense matrix (dense factors): for matrices assembled dense, without
  /// building a sparse one first.
  bool factor_dense(Mat a);
  [[nodiscard]] Vec solve(const Vec& b) const;
  [[nodiscard]] Mat solve(const Mat& b) const;
  /// The factors' solve alone, without `solve`'s step of iterative refinement (UMFPACK's
  /// steps for sparse factors): for an iteration that refines with its own matrix anyway,
  /// such as a Hopf residual's from the factors of another point.
  [[nodiscard]] Vec solve_unrefined(const Vec& b) const;
  /// Solves A^H x = b (A^T x = b for real A) with the same factors: the adjoint systems of
  /// bordered problems cost no second factorisation.
  [[nodiscard]] Vec solve_adjoint(const Vec& b) const;
  /// Sign (+1, -1, 0) and log|det| of the factored matrix.
  [[nodiscard]] std::pair<int, double> sign_log_determinant() const;
  /// Reciprocal condition estimate from the pivots (cheap, crude).
  [[nodiscard]] double pivot_ratio() const;
  [[nodiscard]] int rows() const { return rows_; }
  /// Unknowns eliminated before the dense LU of the rest (0 for sparse factors): complex
  /// factors take a diagonal block (the positions of a pencil F_u - i w B), real ones the
  /// singleton rows (the kinematic rows q' = v of F_u).
  [[nodiscard]] int eliminated() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rows_ = 0;
};

extern template class LuSolver<double>;
extern template class LuSolver<Complex>;

}  // namespace shimmy::analyse
