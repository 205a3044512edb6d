#pragma once
/// \file Square LU solves, dense (Eigen partial pivoting) or sparse (SuiteSparse UMFPACK),
/// real or complex, behind one type, and the spectrum of the pencil (F_u, B): dense
/// shift-invert Schur for small systems, Spectra shift-invert Arnoldi for large ones.

#include "analyse/system.h"

#include <memory>
#include <optional>

namespace shimmy::analyse {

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
  [[nodiscard]] Vec solve(const Vec& b) const;
  [[nodiscard]] Mat solve(const Mat& b) const;
  /// Solves A^H x = b (A^T x = b for real A) with the same factors: the adjoint systems of
  /// bordered problems cost no second factorisation.
  [[nodiscard]] Vec solve_adjoint(const Vec& b) const;
  /// Sign (+1, -1, 0) and log|det| of the factored matrix.
  [[nodiscard]] std::pair<int, double> sign_log_determinant() const;
  /// Reciprocal condition estimate from the pivots (cheap, crude).
  [[nodiscard]] double pivot_ratio() const;
  [[nodiscard]] int rows() const { return rows_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rows_ = 0;
};

extern template class LuSolver<double>;
extern template class LuSolver<Complex>;

/// Which eigenvalue method to use for stability.
enum class EigenMethod { automatic, dense, sparse };

struct EigenOptions {
  EigenMethod method = EigenMethod::automatic;
  /// Automatic: dense up to this dimension, sparse above (for sparse systems).
  int dense_limit = 200;
  /// Sparse: how many eigenvalues nearest the shift to compute (grown automatically when
  /// all of them are unstable).
  int sparse_count = 24;
  /// Shift of the shift-invert transformation.
  double shift = 0.0;
  /// Dense, no declared finite count: |nu| below this fraction of the largest is treated as
  /// an infinite eigenvalue (nu = 1/(lambda - shift)).
  double infinite_tolerance = 1e-7;
  /// An eigenvalue is neutral, neither stable nor unstable, when
  ///   |Re lambda| <= neutral_tolerance * max(|lambda|, 1e-4 rho),
  /// rho the largest |lambda| found: undamped modes, conservative (gyroscopic) pairs and
  /// the round-off of constraint eigenvalues then never flip the unstable count. A real
  /// crossing passes through the band and is counted once it has left it.
  double neutral_tolerance = 1e-8;
  bool vectors = false;
};

/// Finite eigenvalues of the pencil (J, B), sorted by decreasing real part.
struct Spectrum {
  CVector values;
  CMatrix vectors;            // columns match `values` when requested
  int unstable = 0;           // Re(lambda) above the neutral band (EigenOptions::neutral_tolerance)
  int unstable_complex = 0;   // of which Im(lambda) != 0 (each of a pair counted)
  int neutral = 0;            // |Re(lambda)| within the neutral band
  double neutral_band = 0.0;  // neutral_tolerance * 1e-4 rho: the band's floor
  bool complete = true;       // false when only the eigenvalues nearest the shift are known
  double radius = 0.0;        // sparse: all eigenvalues within this distance of the shift are in `values`
};

/// Whether lambda is neutral in spectrum s (see EigenOptions::neutral_tolerance).
[[nodiscard]] bool is_neutral(const Spectrum& s, Complex lambda, double neutral_tolerance);
[[nodiscard]] Spectrum pencil_spectrum(const SparseMatrix& j, const SparseMatrix& b, bool identity_mass,
                                       int finite_count, const EigenOptions& options);

/// Whether an n-dimensional system should use sparse linear algebra.
[[nodiscard]] inline bool use_sparse(const System& system, const EigenOptions& options) {
  if (options.method == EigenMethod::dense) return false;
  if (options.method == EigenMethod::sparse) return true;
  return system.is_sparse() && system.dimension() > options.dense_limit;
}

}  // namespace shimmy::analyse
