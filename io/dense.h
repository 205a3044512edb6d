#pragma once
/// \file The dense decompositions every stage needs, by LAPACK (Debian's alternatives point
/// liblapack.so.3 at OpenBLAS): the general eigenproblem (dgeev), the symmetric and the
/// symmetric-definite generalised ones (dsyevd, dsygvd), the SVD (dgesdd) and the null
/// space of a wide matrix (dgelqf, dorglq). One home, and
/// one compiled unit: Eigen's templated EigenSolver, SelfAdjointEigenSolver and SVDs cost
/// 8 to 25 s of compilation in every unit that instantiated them.
///
/// All take column-major Eigen matrices and return Eigen objects. Threads call them side by
/// side, but for a BLAS library that is not safe under concurrent calls (Debian's serial
/// OpenBLAS, whose threads share its buffers: io::blas_is_thread_safe), where they are
/// serialised.

#include "io/eigen_types.h"

#include <complex>
#include <optional>

namespace shimmy::dense {

using CVector = Eigen::VectorXcd;
using CMatrix = Eigen::MatrixXcd;

/// A = U diag(s) V^T with s descending; U (V) is empty unless asked for, and then square
/// (the full bases: their trailing columns span the left (right) null space). Throws
/// NumericalError when LAPACK does not converge.
struct Svd {
  Vector singular_values;
  Matrix u;
  Matrix v;
};
[[nodiscard]] Svd svd(const Matrix& a, bool want_u, bool want_v);

/// An orthonormal basis (n x (n - m) columns) of the complement of the row space of a wide
/// m x n matrix A of full row rank: its null space, from the LQ factorisation A = [L 0] Q
/// (the last rows of Q), at a third of the time of an SVD with the right singular vectors,
/// which for n >= 11 m / 6 are these same rows. Whether A has full row rank is the caller's
/// to decide, by A's singular values: with `singular_values`, those of L (descending), as
/// `svd` gives them. Empty for m >= n. Throws NumericalError for non-finite entries.
[[nodiscard]] Matrix row_space_complement(const Matrix& a, Vector* singular_values = nullptr);
/// The same, with whether A has full row rank by its singular values (sigma_min > rtol
/// sigma_max), as rank_of would count them from `singular_values`, but without L's SVD where
/// L's condition estimate (dtrcon) is far enough from the threshold to decide.
[[nodiscard]] Matrix row_space_complement(const Matrix& a, double rtol, bool& full_rank);

/// The eigenvalues of a general square matrix, unordered, and when asked the right
/// eigenvectors (unit 2-norm columns). Nothing when the QR algorithm fails.
struct GeneralEigen {
  CVector values;
  CMatrix vectors;
};
[[nodiscard]] std::optional<GeneralEigen> eigen(const Matrix& a, bool vectors);

/// A symmetric matrix's (lower triangle read) eigenvalues, ascending, and orthonormal
/// eigenvectors when asked. Nothing when the algorithm fails.
struct SymmetricEigen {
  Vector values;
  Matrix vectors;
};
[[nodiscard]] std::optional<SymmetricEigen> symmetric_eigen(const Matrix& a, bool vectors = true);

/// A x = lambda B x for symmetric A and symmetric positive definite B (lower triangles
/// read): eigenvalues ascending, eigenvectors B-orthonormal (X^T B X = I). Nothing when B
/// is not positive definite or the algorithm fails.
[[nodiscard]] std::optional<SymmetricEigen> generalized_symmetric_eigen(const Matrix& a, const Matrix& b);

}  // namespace shimmy::dense
