// The LU layer the bordered systems stand on: adjoint solves from the same factors, dense
// and sparse, real and complex, on badly scaled matrices; and the job runner the curves
// share.
#include "analyse/linear_algebra.h"
#include "analyse/parallel.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <stdexcept>

namespace shimmy::analyse {
namespace {

/// A sparse, non-symmetric, non-Hermitian matrix whose rows span 12 orders of magnitude (a
/// gear's force rows beside its angle rows).
template <typename Scalar>
Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int> badly_scaled(int n) {
  std::vector<Eigen::Triplet<Scalar, int>> t;
  for (int i = 0; i < n; ++i) {
    const double row = std::pow(10.0, 12.0 * i / (n - 1) - 6.0);
    Scalar diag = Scalar(4.0 + i);
    Scalar off = Scalar(1.0 + 0.1 * i);
    if constexpr (!std::is_same_v<Scalar, double>) {
      diag += Scalar(0.0, 2.0 - 0.3 * i);
      off *= Scalar(0.6, 0.8);
    }
    t.emplace_back(i, i, row * diag);
    t.emplace_back(i, (i + 1) % n, row * off);
    t.emplace_back(i, (i + 3) % n, row * Scalar(-0.5));
  }
  Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int> a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  a.makeCompressed();
  return a;
}

template <typename Scalar>
void expect_adjoint_solve(bool sparse) {
  using Vec = Eigen::Matrix<Scalar, -1, 1>;
  const int n = 23;
  const auto a = badly_scaled<Scalar>(n);
  LuSolver<Scalar> lu;
  ASSERT_TRUE(lu.factor(a, sparse));
  Vec b(n);
  for (int i = 0; i < n; ++i) b[i] = Scalar(1.0 + i % 4);
  const Vec x = lu.solve_adjoint(b);
  ASSERT_TRUE(x.allFinite());
  // A^H x = b to round-off of the terms of each equation (column j of A is row j of A^H).
  const Vec r = Vec(a.adjoint() * x) - b;
  for (int j = 0; j < n; ++j) {
    double terms = std::abs(b[j]);
    for (typename Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int>::InnerIterator it(a, j); it; ++it)
      terms += std::abs(it.value()) * std::abs(x[it.row()]);
    EXPECT_LE(std::abs(r[j]), 1e-13 * terms) << "equation " << j;
  }
  // And it is the adjoint, not the plain solve: x differs from A^-1 b.
  EXPECT_GT((lu.solve(b) - x).norm(), 1e-3 * x.norm());
}

TEST(LuSolver, AdjointSolveUsesTheSameFactorsDenseReal) { expect_adjoint_solve<double>(false); }
TEST(LuSolver, AdjointSolveUsesTheSameFactorsSparseReal) { expect_adjoint_solve<double>(true); }
TEST(LuSolver, AdjointSolveUsesTheSameFactorsDenseComplex) { expect_adjoint_solve<Complex>(false); }
TEST(LuSolver, AdjointSolveUsesTheSameFactorsSparseComplex) { expect_adjoint_solve<Complex>(true); }

TEST(LuSolver, BlockedComplexDenseFactorsAgreeWithUmfpackAndTheDeterminant) {
  // 100 x 100 (four panels of the blocked dense LU), dense, with entries that need row
  // exchanges (a small diagonal), and rows spanning 8 orders of magnitude.
  const int n = 100;
  CMatrix m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      m(i, j) = std::pow(10.0, 8.0 * i / (n - 1) - 4.0) *
                Complex(std::sin(1.3 * i + 0.7 * j + 0.2), std::cos(0.9 * i - 1.1 * j + 0.5)) * (i == j ? 1e-3 : 1.0);
  const Eigen::SparseMatrix<Complex, Eigen::ColMajor, int> a = m.sparseView();
  LuSolver<Complex> dense, sparse;
  ASSERT_TRUE(dense.factor(a, false));
  ASSERT_TRUE(sparse.factor(a, true));
  CVector b(n);
  for (int i = 0; i < n; ++i) b[i] = Complex(1.0 + i % 3, -0.5 * (i % 5));
  const CVector x = dense.solve(b), y = dense.solve_adjoint(b);
  EXPECT_LE((m * x - b).norm(), 1e-12 * (m.norm() * x.norm() + b.norm()));
  EXPECT_LE((m.adjoint() * y - b).norm(), 1e-12 * (m.norm() * y.norm() + b.norm()));
  EXPECT_LE((x - sparse.solve(b)).norm(), 1e-9 * x.norm());
  EXPECT_LE((y - sparse.solve_adjoint(b)).norm(), 1e-9 * y.norm());
  // Several right-hand sides at once.
  const CMatrix bb = CMatrix::Identity(n, 3);
  EXPECT_LE((m * dense.solve(bb) - bb).norm(), 1e-10 * m.norm() * dense.solve(bb).norm());
  // log |det| against Eigen's full-pivoting LU.
  const double reference = std::log(std::abs(Eigen::FullPivLU<CMatrix>(m).determinant()));
  EXPECT_NEAR(dense.sign_log_determinant().second, reference, 1e-9 * std::abs(reference));
  // A singular matrix (a zero column: no pivot there) is refused.
  CMatrix s = m;
  s.col(57).setZero();
  LuSolver<Complex> singular;
  EXPECT_FALSE(singular.factor(Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>(s.sparseView()), false));
}

/// F_u - s B of a chain of k masses on springs and dampers whose two ends are pinned by
/// constraints with multipliers, in the layout of a multibody model: positions x (x' = v:
/// B = I), velocities v (M v' = -K x - C v - G^T lambda), multipliers lambda (G x = 0,
/// B = 0), bordered by two dense vectors as the Hopf system borders it.
CMatrix chain_pencil(int k, Complex s) {
  const int m = 2, n = 2 * k + m;
  Matrix kk = Matrix::Zero(k, k), c = Matrix::Zero(k, k), g = Matrix::Zero(m, k);
  for (int i = 0; i < k; ++i) {
    kk(i, i) = 2e7 * (1.0 + 0.1 * i);
    c(i, i) = 300.0;
    if (i > 0) kk(i, i - 1) = kk(i - 1, i) = -1e7;
  }
  g(0, 0) = 1.0;
  g(1, k - 1) = 1.0;
  const Vector mass = Vector::LinSpaced(k, 2.0, 30.0);
  CMatrix a = CMatrix::Zero(n + 1, n + 1);
  for (int i = 0; i < k; ++i) {
    a(i, i) = -s;  // x' = v
    a(i, k + i) = 1.0;
    a(k + i, k + i) = -s * mass[i];  // M v' = ...
  }
  a.block(k, 0, k, k) -= kk.cast<Complex>();
  a.block(k, k, k, k) -= c.cast<Complex>();
  a.block(k, 2 * k, k, m) = -g.transpose().cast<Complex>();
  a.block(2 * k, 0, m, k) = g.cast<Complex>();
  for (int i = 0; i < n; ++i) {
    a(i, n) = Complex(std::cos(0.3 * i), std::sin(0.7 * i)) * 0.1;
    a(n, i) = Complex(std::sin(0.4 * i + 1.0), std::cos(0.2 * i)) * 0.1;
  }
  return a;
}

TEST(LuSolver, ComplexPencilsEliminateThePositionsFirstAndSolveAsTheWholeMatrix) {
  const int k = 40;
  for (const Complex s : {Complex(0.0, 80.0), Complex(-3.0, 1500.0), Complex(0.0, 1e-9)}) {
    SCOPED_TRACE(s);
    const CMatrix m = chain_pencil(k, s);
    const int n = static_cast<int>(m.rows());
    LuSolver<Complex> lu;
    ASSERT_TRUE(lu.factor(Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>(m.sparseView()), false));
    // The positions' rows hold -s and a 1: eliminated while |s| is at least an eighth of
    // the 1 (after equilibration), and not at all for a tiny s, where dividing by it would grow.
    if (std::abs(s) > 1.0)
      EXPECT_EQ(lu.eliminated(), k);
    else
      EXPECT_EQ(lu.eliminated(), 0);
    // Against UMFPACK on the same matrix, and residuals to round-off of the terms.
    LuSolver<Complex> reference;
    ASSERT_TRUE(reference.factor(Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>(m.sparseView()), true));
    CVector b(n);
    for (int i = 0; i < n; ++i) b[i] = Complex(1.0 + i % 3, -0.5 * (i % 5));
    const CVector x = lu.solve(b), y = lu.solve_adjoint(b);
    EXPECT_LE((m * x - b).norm(), 1e-13 * (m.norm() * x.norm() + b.norm()));
    EXPECT_LE((m.adjoint() * y - b).norm(), 1e-13 * (m.norm() * y.norm() + b.norm()));
    EXPECT_LE((x - reference.solve(b)).norm(), 1e-9 * x.norm());
    EXPECT_LE((y - reference.solve_adjoint(b)).norm(), 1e-9 * y.norm());
    const CMatrix bb = CMatrix::Identity(n, 3);
    const CMatrix xx = lu.solve(bb);
    EXPECT_LE((m * xx - bb).norm(), 1e-13 * (m.norm() * xx.norm() + bb.norm()));
    EXPECT_LE((xx - reference.solve(bb)).norm(), 1e-9 * xx.norm());
    const double log_det = reference.sign_log_determinant().second;
    EXPECT_NEAR(lu.sign_log_determinant().second, log_det, 1e-10 * std::abs(log_det));
  }
  // Singular with the positions eliminated (a constraint row repeated): refused.
  CMatrix singular = chain_pencil(k, Complex(0.0, 80.0));
  singular.row(2 * k + 1) = singular.row(2 * k);
  LuSolver<Complex> lu;
  EXPECT_FALSE(lu.factor(Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>(singular.sparseView()), false));
}

/// F_u of the chain of chain_pencil (s = 0: the rows x' = v hold a single 1), bordered as
/// the augmented Jacobians border it: a column that is zero on the kinematic rows (F_p) and
/// a dense row (a tangent), its rows and columns then shuffled.
Matrix shuffled_chain_jacobian(int k, unsigned seed, Eigen::VectorXi* row_of = nullptr) {
  const CMatrix pencil = chain_pencil(k, Complex(0.0));
  const int n = static_cast<int>(pencil.rows());
  Matrix a = pencil.real();
  for (int i = 0; i < n; ++i) {
    a(i, n - 1) = i < k ? 0.0 : 1e3 * std::cos(0.3 * i);
    a(n - 1, i) = 0.1 * std::sin(0.4 * i + 1.0) + 0.2;
  }
  std::mt19937 gen(seed);
  Eigen::PermutationMatrix<Eigen::Dynamic> pr(n), pc(n);
  pr.setIdentity();
  pc.setIdentity();
  std::shuffle(pr.indices().data(), pr.indices().data() + n, gen);
  std::shuffle(pc.indices().data(), pc.indices().data() + n, gen);
  if (row_of) *row_of = pr.indices();
  return pr * a * pc;
}

TEST(LuSolver, RealSingletonRowsAreTakenOutAndTheFactorsSolveAsTheWholeMatrix) {
  const int k = 40;
  for (unsigned seed : {1U, 2U, 3U, 4U}) {
    SCOPED_TRACE(seed);
    const Matrix m = shuffled_chain_jacobian(k, seed);
    const int n = static_cast<int>(m.rows());
    const Eigen::SparseMatrix<double, Eigen::ColMajor, int> ms = m.sparseView();
    LuSolver<double> lu, reference;
    ASSERT_TRUE(lu.factor(ms, false));
    ASSERT_TRUE(reference.factor(ms, true));
    EXPECT_EQ(lu.eliminated(), k);  // the rows x' = v, wherever the shuffle put them
    Vector b(n);
    for (int i = 0; i < n; ++i) b[i] = 1.0 + i % 3 - 0.5 * (i % 5);
    const Vector x = lu.solve(b), y = lu.solve_adjoint(b);
    EXPECT_LE((m * x - b).norm(), 1e-13 * (m.norm() * x.norm() + b.norm()));
    EXPECT_LE((m.transpose() * y - b).norm(), 1e-13 * (m.norm() * y.norm() + b.norm()));
    EXPECT_LE((x - reference.solve(b)).norm(), 1e-9 * x.norm());
    EXPECT_LE((y - reference.solve_adjoint(b)).norm(), 1e-9 * y.norm());
    const Matrix bb = Matrix::Identity(n, 3);
    const Matrix xx = lu.solve(bb);
    EXPECT_LE((m * xx - bb).norm(), 1e-13 * (m.norm() * xx.norm() + bb.norm()));
    // The determinant's sign (the test functions of folds and branch points count on it)
    // and size against full pivoting on the whole matrix.
    const double det = Eigen::FullPivLU<Matrix>(m).determinant();
    ASSERT_NE(det, 0.0);
    const auto [sign, log_det] = lu.sign_log_determinant();
    EXPECT_EQ(sign, det > 0 ? 1 : -1);
    EXPECT_NEAR(log_det, std::log(std::abs(det)), 1e-10 * std::abs(std::log(std::abs(det))));
    EXPECT_EQ(reference.sign_log_determinant().first, sign);
  }
  // A matrix of singletons alone (a scaled permutation): nothing left for the LU.
  Matrix p = Matrix::Zero(5, 5);
  const int cols[5] = {3, 0, 4, 1, 2};
  for (int i = 0; i < 5; ++i) p(i, cols[i]) = -(i + 1.0);
  LuSolver<double> all;
  ASSERT_TRUE(all.factor(Eigen::SparseMatrix<double, Eigen::ColMajor, int>(p.sparseView()), false));
  EXPECT_EQ(all.eliminated(), 5);
  const Vector b5 = Vector::LinSpaced(5, 1.0, 5.0);
  EXPECT_LE((p * all.solve(b5) - b5).norm(), 1e-15 * b5.norm());
  EXPECT_LE((p.transpose() * all.solve_adjoint(b5) - b5).norm(), 1e-15 * b5.norm());
  EXPECT_EQ(all.sign_log_determinant().first, Eigen::FullPivLU<Matrix>(p).determinant() > 0 ? 1 : -1);
  // Two singletons in one column: singular, and refused.
  Eigen::VectorXi row_of;
  Matrix singular = shuffled_chain_jacobian(k, 5, &row_of);
  // Row 0 of the chain (x_0' = v_0) is at row_of[0] after the shuffle; its copy over
  // another kinematic row leaves two singletons in v_0's column.
  singular.row(row_of[1]) = singular.row(row_of[0]);
  LuSolver<double> refused;
  EXPECT_FALSE(refused.factor(Eigen::SparseMatrix<double, Eigen::ColMajor, int>(singular.sparseView()), false));
}

TEST(ParallelFor, EveryJobRunsOnceWhateverTheThreads) {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> runs(17);
    parallel_for(17, threads, [&](int i) { ++runs[i]; });
    for (int i = 0; i < 17; ++i) EXPECT_EQ(runs[i].load(), 1) << "job " << i << " on " << threads << " threads";
  }
}

TEST(ParallelFor, TheLowestFailingJobsErrorReachesTheCallerAfterAllJobs) {
  std::atomic<int> done{0};
  try {
    parallel_for(9, 3, [&](int i) {
      ++done;
      if (i == 6 || i == 4) throw std::runtime_error("job " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 4");
  }
  EXPECT_EQ(done.load(), 9);
  EXPECT_EQ(thread_count(0, 3) >= 1, true);
  EXPECT_EQ(thread_count(8, 3), 3);
  EXPECT_EQ(thread_count(1, 3), 1);
}

}  // namespace
}  // namespace shimmy::analyse
