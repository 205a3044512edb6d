// Block shift-invert Lanczos and the node-ordered sparse Cholesky factor: closed-form
// spectra (1-D and 2-D Laplacians, with double eigenvalues), a generalised problem with a
// singular K against a dense solver, the eigenvalue bound, repeatability, the symmetric
// (Euclidean) form of the operator, the compact supernodal factor's solves, and the
// failing column of an indefinite matrix.
#include "io/error.h"
#include "reduce/block_lanczos.h"
#include "reduce/sparse_cholesky.h"

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace shimmy::reduce {
namespace {

/// Lower triangle of the n-point Dirichlet Laplacian tridiag(-1, 2, -1).
SparseMatrix laplacian_1d(Index n, double diagonal = 2.0) {
  std::vector<Triplet> t;
  for (Index i = 0; i < n; ++i) {
    t.emplace_back(i, i, diagonal);
    if (i + 1 < n) t.emplace_back(i + 1, i, -1.0);
  }
  SparseMatrix a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

/// Lower triangle of the N x N five-point Dirichlet Laplacian.
SparseMatrix laplacian_2d(Index n) {
  std::vector<Triplet> t;
  auto id = [n](Index i, Index j) { return i * n + j; };
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < n; ++j) {
      t.emplace_back(id(i, j), id(i, j), 4.0);
      if (i + 1 < n) t.emplace_back(id(i + 1, j), id(i, j), -1.0);
      if (j + 1 < n) t.emplace_back(id(i, j + 1), id(i, j), -1.0);
    }
  }
  SparseMatrix a(n * n, n * n);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

/// Lower triangle of the N^3 seven-point Dirichlet Laplacian: its separators make
/// supernodes of hundreds of columns, several panels of the compact factor each.
SparseMatrix laplacian_3d(Index n) {
  std::vector<Triplet> t;
  auto id = [n](Index i, Index j, Index k) { return (i * n + j) * n + k; };
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < n; ++j) {
      for (Index k = 0; k < n; ++k) {
        t.emplace_back(id(i, j, k), id(i, j, k), 6.0);
        if (i + 1 < n) t.emplace_back(id(i + 1, j, k), id(i, j, k), -1.0);
        if (j + 1 < n) t.emplace_back(id(i, j + 1, k), id(i, j, k), -1.0);
        if (k + 1 < n) t.emplace_back(id(i, j, k + 1), id(i, j, k), -1.0);
      }
    }
  }
  SparseMatrix a(n * n * n, n * n * n);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

/// The k-th eigenvalue (1-based) of the n-point Laplacian: 4 sin^2(k pi / 2(n+1)).
double laplacian_eigenvalue(Index k, Index n) {
  return 4.0 * std::pow(std::sin(static_cast<double>(k) * std::numbers::pi / (2.0 * static_cast<double>(n + 1))), 2);
}

SparseMatrix identity(Index n) {
  SparseMatrix m(n, n);
  m.setIdentity();
  return m;
}

struct Problem {
  SparseMatrix k_lower, m_lower;
  [[nodiscard]] Matrix k(const Matrix& x) const { return k_lower.selfadjointView<Eigen::Lower>() * x; }
  [[nodiscard]] Matrix m(const Matrix& x) const { return m_lower.selfadjointView<Eigen::Lower>() * x; }
};

BlockLanczosResult solve(const Problem& p, Index count, const BlockLanczosOptions& options = {}) {
  const SparseMatrix shifted = SparseMatrix(p.k_lower - options.sigma * p.m_lower);
  const SparseCholesky factor(shifted, {});
  return block_lanczos(
      p.k_lower.rows(), [&](const Matrix& x) { return factor.solve(x); }, [&](const Matrix& x) { return p.m(x); },
      count, options);
}

/// Residuals, M-orthonormality and ascending order of a result.
void expect_eigenpairs(const Problem& p, const BlockLanczosResult& r, double residual_tol) {
  const Index n = r.vectors.cols();
  const Matrix gram = r.vectors.transpose() * p.m(r.vectors);
  EXPECT_LT((gram - Matrix::Identity(n, n)).norm(), 1e-10);
  for (Index k = 0; k < n; ++k) {
    const Vector res = p.k(r.vectors.col(k)) - r.values[k] * p.m(r.vectors.col(k));
    EXPECT_LT(res.norm(), residual_tol * (std::abs(r.values[k]) + 1.0)) << "pair " << k;
    if (k > 0) {
      EXPECT_LE(r.values[k - 1], r.values[k]);
    }
  }
}

TEST(BlockLanczos, LowestEigenvaluesOfTheLaplacianMatchTheClosedForm) {
  const Index n = 2000;
  const Problem p{laplacian_1d(n), identity(n)};
  const BlockLanczosResult r = solve(p, 12);
  ASSERT_EQ(r.values.size(), 12);
  for (Index k = 0; k < 12; ++k) {
    const double exact = laplacian_eigenvalue(k + 1, n);
    // Round-off bounds an eigenvalue's error by about eps ||K|| = 1e-15: the lowest are 1e-6.
    EXPECT_NEAR(r.values[k], exact, 1e-11 * exact + 1e-15) << "k = " << k;
  }
  expect_eigenpairs(p, r, 1e-5);
  EXPECT_GT(r.block_solves, 1);  // the Lanczos path, not the dense one
  EXPECT_LT(r.basis_size, n / 4);
}

TEST(BlockLanczos, DoubleEigenvaluesOfTheSquareAreAllFound) {
  // lambda_jk = 4 sin^2(j pi / 2(N+1)) + 4 sin^2(k pi / 2(N+1)): (j, k) and (k, j) coincide.
  const Index n = 40;
  const Problem p{laplacian_2d(n), identity(n * n)};
  std::vector<double> exact;
  for (Index j = 1; j <= 8; ++j) {
    for (Index k = 1; k <= 8; ++k) {
      exact.push_back(laplacian_eigenvalue(j, n) + laplacian_eigenvalue(k, n));
    }
  }
  std::sort(exact.begin(), exact.end());
  const BlockLanczosResult r = solve(p, 10);
  ASSERT_EQ(r.values.size(), 10);
  for (Index k = 0; k < 10; ++k)
    EXPECT_NEAR(r.values[k], exact[static_cast<std::size_t>(k)], 1e-10 * exact[static_cast<std::size_t>(k)]) << k;
  EXPECT_NEAR(r.values[1], r.values[2], 1e-10);  // the first double pair: both found
  expect_eigenpairs(p, r, 1e-5);
}

TEST(BlockLanczos, SingularStiffnessWithANegativeShiftMatchesADenseSolver) {
  // A free chain (zero row sums: one rigid mode at lambda = 0) with a varying mass, as the
  // full free-free solve of shimmy-reduce: shift below zero.
  const Index n = 700;
  std::vector<Triplet> tk, tm;
  for (Index i = 0; i < n; ++i) {
    const double stiff_left = i > 0 ? 1.0 + 0.3 * std::sin(0.1 * static_cast<double>(i)) : 0.0;
    const double stiff_right = i + 1 < n ? 1.0 + 0.3 * std::sin(0.1 * static_cast<double>(i + 1)) : 0.0;
    tk.emplace_back(i, i, stiff_left + stiff_right);
    if (i + 1 < n) tk.emplace_back(i + 1, i, -stiff_right);
    tm.emplace_back(i, i, 1.0 + 0.5 * std::cos(0.05 * static_cast<double>(i)));
  }
  Problem p;
  p.k_lower.resize(n, n);
  p.k_lower.setFromTriplets(tk.begin(), tk.end());
  p.m_lower.resize(n, n);
  p.m_lower.setFromTriplets(tm.begin(), tm.end());
  const Matrix kd = p.k(Matrix::Identity(n, n));
  const Matrix md = p.m(Matrix::Identity(n, n));
  Eigen::GeneralizedSelfAdjointEigenSolver<Matrix> dense(kd, md);
  BlockLanczosOptions o;
  o.sigma = -1e-3;
  const BlockLanczosResult r = solve(p, 9, o);
  ASSERT_EQ(r.values.size(), 9);
  EXPECT_LT(std::abs(r.values[0]), 1e-12);  // the rigid mode
  for (Index k = 1; k < 9; ++k) EXPECT_NEAR(r.values[k], dense.eigenvalues()[k], 1e-10 * dense.eigenvalues()[k]) << k;
  expect_eigenpairs(p, r, 1e-5);
}

TEST(BlockLanczos, EigenvalueBoundReturnsEveryEigenvalueBelowIt) {
  const Index n = 1500;
  const Problem p{laplacian_1d(n), identity(n)};
  BlockLanczosOptions o;
  o.max_eigenvalue = 2e-3;
  // 4 sin^2(k pi / 2(n+1)) <= 2e-3  <=>  k <= 2(n+1)/pi asin(sqrt(5e-4))
  const auto expected =
      static_cast<Index>(std::floor(2.0 * static_cast<double>(n + 1) / std::numbers::pi * std::asin(std::sqrt(5e-4))));
  const BlockLanczosResult r = solve(p, 0, o);
  EXPECT_EQ(r.values.size(), expected);
  EXPECT_LE(r.values.maxCoeff(), 2e-3);
  expect_eigenpairs(p, r, 1e-5);
}

TEST(BlockLanczos, RunsRepeatBitForBitAndSmallProblemsAreSolvedWhole) {
  const Problem p{laplacian_1d(1200), identity(1200)};
  const BlockLanczosResult a = solve(p, 6);
  const BlockLanczosResult b = solve(p, 6);
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.vectors, b.vectors);
  // Below 300 rows the whole space is projected at once: exact.
  const Index n = 120;
  const Problem small{laplacian_1d(n), identity(n)};
  const BlockLanczosResult r = solve(small, 5);
  ASSERT_EQ(r.values.size(), 5);
  for (Index k = 0; k < 5; ++k) {
    EXPECT_NEAR(r.values[k], laplacian_eigenvalue(k + 1, n), 1e-12);
  }
  expect_eigenpairs(small, r, 1e-10);
}

TEST(BlockLanczos, ABasisAtItsLimitFallsBackToTheWholeSpaceOrSaysSo) {
  BlockLanczosOptions o;
  o.max_basis = 24;  // far too small for 20 pairs
  const Index n = 800;
  const Problem p{laplacian_1d(n), identity(n)};
  const BlockLanczosResult r = solve(p, 20, o);
  ASSERT_EQ(r.values.size(), 20);
  EXPECT_EQ(r.basis_size, n);  // solved whole
  for (Index k = 0; k < 20; ++k) EXPECT_NEAR(r.values[k], laplacian_eigenvalue(k + 1, n), 1e-12);
  // Beyond 10,000 rows nothing is solved whole: a count the basis cannot hold is refused
  // at once (it used to fill the basis first; 100,000 pairs of 37,746 rows went dense).
  const Index big = 12000;
  EXPECT_EQ(block_lanczos_capacity(big, o), 24 - 8);  // beside one block of 8
  const Problem q{laplacian_1d(big), identity(big)};
  EXPECT_THROW((void)solve(q, 20, o), NumericalError);
  EXPECT_EQ(block_lanczos_capacity(800, o), 800);
}

TEST(BlockLanczos, EuclideanFormOfTheSymmetricOperatorGivesTheSameEigenpairs) {
  // K x = lambda M x with a lumped, non-uniform M through L^-1 P M P^T L^-T (K = P^T L L^T P)
  // in the Euclidean inner product: no M-products stored; x = P^T L^-T y.
  const Index n = 3000;
  std::vector<Triplet> t;
  for (Index i = 0; i < n; ++i) t.emplace_back(i, i, 1.0 + 0.5 * std::sin(0.01 * static_cast<double>(i)));
  SparseMatrix m(n, n);
  m.setFromTriplets(t.begin(), t.end());
  const Problem p{laplacian_1d(n), m};
  const SparseCholesky factor(p.k_lower, {});
  const BlockLanczosResult y =
      block_lanczos(n, [&](const Matrix& v) { return factor.solve_lower(p.m(factor.solve_upper(v))); }, {}, 10, {});
  ASSERT_EQ(y.values.size(), 10);
  EXPECT_GT(y.block_solves, 1);
  EXPECT_LT((y.vectors.transpose() * y.vectors - Matrix::Identity(10, 10)).norm(), 1e-10);
  BlockLanczosResult x = y;
  x.vectors = factor.solve_upper(y.vectors);
  for (Index k = 0; k < 10; ++k) x.vectors.col(k) /= std::sqrt(x.vectors.col(k).dot(p.m(x.vectors.col(k)).col(0)));
  expect_eigenpairs(p, x, 1e-7);
  const BlockLanczosResult reference = solve(p, 10);
  for (Index k = 0; k < 10; ++k) EXPECT_NEAR(y.values[k], reference.values[k], 1e-10 * reference.values[k]) << k;
}

TEST(SparseCholesky, CompactSupernodalFactorSolvesLikeTheMatrix) {
  // A 3-D Laplacian (separators of up to 20^2 columns: supernodes of many panels, with rows
  // below) and a dense SPD matrix (one supernode, no rows below).
  Matrix g = Matrix::Random(150, 150);
  const Matrix dense = g * g.transpose() + 150.0 * Matrix::Identity(150, 150);
  const SparseMatrix dense_lower = SparseMatrix(dense.sparseView()).triangularView<Eigen::Lower>();
  for (const SparseMatrix& a : {laplacian_3d(20), dense_lower}) {
    const Index n = a.rows();
    const SparseCholesky f(a, {});
    const Matrix b = Matrix::Random(n, 7);
    const Matrix x = f.solve(b);
    const Matrix ax = a.selfadjointView<Eigen::Lower>() * x;
    EXPECT_LT((ax - b).norm(), 1e-12 * b.norm()) << n;
    // The two triangular halves: X = P^T L^-T L^-1 P B, and ||L^-1 P b||^2 = b^T A^-1 b.
    const Matrix y = f.solve_lower(b);
    EXPECT_LT((f.solve_upper(y) - x).norm(), 1e-13 * x.norm()) << n;
    for (Index k = 0; k < 7; ++k)
      EXPECT_NEAR(y.col(k).squaredNorm(), b.col(k).dot(x.col(k)), 1e-12 * b.col(k).dot(x.col(k))) << n;
    // One right-hand side as well as many.
    EXPECT_LT((f.solve(Matrix(b.col(3))) - x.col(3)).norm(), 1e-13 * x.col(3).norm()) << n;
    // The storage holds every nonzero of L, without the diagonal blocks' upper triangles:
    // for the dense matrix well under the n^2 of one full supernode.
    const double stored = f.factor_megabytes() * 1024.0 * 1024.0 / 8.0;
    EXPECT_GE(stored, f.factor_nonzeros()) << n;
    if (n == 150) {
      EXPECT_LT(stored, 0.65 * 150.0 * 150.0);
    }
  }
  // The triangular halves need the supernodal LL^T.
  const SparseCholesky ldlt(laplacian_1d(400), {}, Factorization::ldlt);
  EXPECT_THROW((void)ldlt.solve_lower(Matrix::Ones(400, 1)), std::logic_error);
  EXPECT_LT(
      (laplacian_1d(400).selfadjointView<Eigen::Lower>() * ldlt.solve(Matrix::Ones(400, 1)) - Matrix::Ones(400, 1))
          .norm(),
      1e-10);
}

TEST(SparseCholesky, NodeGroupedOrderingSolvesAndNamesTheFailingColumn) {
  // Three DOFs per "node" along a chain: the group ordering and the scalar one agree.
  const Index n = 900;
  const SparseMatrix a = laplacian_1d(n, 2.5);
  std::vector<Index> group(static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) group[static_cast<std::size_t>(k)] = k / 3;
  const SparseCholesky grouped(a, group);
  const SparseCholesky scalar(a, {});
  const Matrix b = Matrix::Random(n, 5);
  const Matrix x = grouped.solve(b);
  EXPECT_LT((a.selfadjointView<Eigen::Lower>() * x - b).norm(), 1e-12 * b.norm());
  EXPECT_LT((x - scalar.solve(b)).norm(), 1e-12 * x.norm());
  EXPECT_GT(grouped.factor_nonzeros(), 0.0);
  EXPECT_GT(grouped.factor_megabytes(), 0.0);

  // Indefinite: row 417 cut loose from the chain with a negative diagonal. Whatever the
  // elimination order, the factor fails at that column and nowhere else.
  std::vector<Triplet> t;
  for (Index j = 0; j < n; ++j) {
    for (SparseMatrix::InnerIterator it(a, j); it; ++it) {
      if ((it.row() == 417 || j == 417) && it.row() != j) continue;
      t.emplace_back(it.row(), j, it.row() == 417 && j == 417 ? -1.0 : it.value());
    }
  }
  SparseMatrix bad(n, n);
  bad.setFromTriplets(t.begin(), t.end());
  try {
    const SparseCholesky f(bad, group);
    FAIL() << "an indefinite matrix was factored";
  } catch (const NotPositiveDefinite& e) {
    EXPECT_EQ(e.column, 417);
  }
}

}  // namespace
}  // namespace shimmy::reduce
