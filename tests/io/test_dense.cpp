// The dense decompositions by LAPACK: residuals, orthogonality, ordering, closed-form
// eigenvalues, refused inputs, and the same answers from two threads at once.
#include "io/blas.h"
#include "io/dense.h"
#include "io/error.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <complex>
#include <filesystem>
#include <iterator>
#include <limits>
#include <random>
#include <thread>
#include <vector>

extern "C" void zgemv_(const char* trans, const int* m, const int* n, const std::complex<double>* alpha,
                       const std::complex<double>* a, const int* lda, const std::complex<double>* x, const int* incx,
                       const std::complex<double>* beta, std::complex<double>* y, const int* incy);
extern "C" void dgemm_(const char* ta, const char* tb, const int* m, const int* n, const int* k, const double* alpha,
                       const double* a, const int* lda, const double* b, const int* ldb, const double* beta, double* c,
                       const int* ldc);

namespace shimmy::dense {
namespace {

Matrix random_matrix(Index rows, Index cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  Matrix a(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) a(i, j) = d(gen);
  return a;
}

TEST(DenseEigen, ClosedFormEigenvaluesAndResidualsOfRealAndComplexPairs) {
  // A rotation-dilation block (eigenvalues -0.5 +- 3i), a real 2 and a real -7, hidden by a
  // similarity transform.
  Matrix d = Matrix::Zero(4, 4);
  d.topLeftCorner(2, 2) << -0.5, 3.0, -3.0, -0.5;
  d(2, 2) = 2.0;
  d(3, 3) = -7.0;
  const Matrix t = random_matrix(4, 4, 1) + 4.0 * Matrix::Identity(4, 4);
  const Matrix a = t * d * t.inverse();
  const auto e = eigen(a, true);
  ASSERT_TRUE(e);
  ASSERT_EQ(e->values.size(), 4);
  std::vector<std::complex<double>> expected = {{-0.5, 3.0}, {-0.5, -3.0}, {2.0, 0.0}, {-7.0, 0.0}};
  for (const auto& l : expected) {
    double nearest = 1e300;
    for (Index k = 0; k < 4; ++k) nearest = std::min(nearest, std::abs(e->values[k] - l));
    EXPECT_LT(nearest, 1e-12 * 7.0) << l;
  }
  const CMatrix ac = a.cast<std::complex<double>>();
  for (Index k = 0; k < 4; ++k) {
    const CVector v = e->vectors.col(k);
    EXPECT_NEAR(v.norm(), 1.0, 1e-14);
    EXPECT_LT((ac * v - e->values[k] * v).norm(), 1e-13 * a.norm()) << k;
  }
  // Without vectors: the same eigenvalues, no vectors.
  const auto values_only = eigen(a, false);
  ASSERT_TRUE(values_only);
  EXPECT_EQ(values_only->vectors.size(), 0);
  EXPECT_LT((values_only->values - e->values).norm(), 1e-12);
}

TEST(DenseEigen, EmptyNonFiniteAndNonSquareInputs) {
  const auto empty = eigen(Matrix(0, 0), true);
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->values.size(), 0);
  Matrix a = Matrix::Identity(3, 3);
  a(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(eigen(a, false));
  EXPECT_FALSE(symmetric_eigen(a));
  EXPECT_THROW((void)eigen(Matrix::Zero(2, 3), false), NumericalError);
  EXPECT_THROW((void)svd(a, true, true), NumericalError);
}

TEST(DenseSymmetricEigen, AscendingOrthonormalAndReadsTheLowerTriangle) {
  const Matrix r = random_matrix(12, 12, 2);
  Matrix a = r + r.transpose();
  const auto e = symmetric_eigen(a);
  ASSERT_TRUE(e);
  for (Index k = 1; k < 12; ++k) EXPECT_LE(e->values[k - 1], e->values[k]);
  EXPECT_LT((e->vectors.transpose() * e->vectors - Matrix::Identity(12, 12)).norm(), 1e-13);
  EXPECT_LT((a * e->vectors - e->vectors * e->values.asDiagonal()).norm(), 1e-13 * a.norm());
  // The strict upper triangle is not read.
  Matrix lower = a;
  lower.triangularView<Eigen::StrictlyUpper>().setConstant(1e6);
  const auto el = symmetric_eigen(lower, false);
  ASSERT_TRUE(el);
  EXPECT_EQ(el->vectors.size(), 0);
  EXPECT_LT((el->values - e->values).norm(), 1e-12 * a.norm());
}

TEST(DenseGeneralizedEigen, SpringMassChainFrequenciesAndMassOrthonormalVectors) {
  // n equal masses m on n springs k, fixed at one end and free at the other:
  // omega_j^2 = 4 k/m sin^2((2j - 1) pi / (2 (2n + 1))).
  const int n = 9;
  const double k = 3.0e4, m = 2.5;
  Matrix kk = Matrix::Zero(n, n), mm = m * Matrix::Identity(n, n);
  for (int i = 0; i < n; ++i) {
    kk(i, i) = i + 1 < n ? 2 * k : k;
    if (i + 1 < n) kk(i, i + 1) = kk(i + 1, i) = -k;
  }
  const auto e = generalized_symmetric_eigen(kk, mm);
  ASSERT_TRUE(e);
  for (int j = 1; j <= n; ++j) {
    const double s = std::sin((2 * j - 1) * M_PI / (2 * (2 * n + 1)));
    EXPECT_NEAR(e->values[j - 1], 4 * k / m * s * s, 1e-12 * 4 * k / m) << j;
  }
  EXPECT_LT((e->vectors.transpose() * mm * e->vectors - Matrix::Identity(n, n)).norm(), 1e-12);
  // A general SPD B too.
  const Matrix r = random_matrix(n, n, 3);
  const Matrix b = r * r.transpose() + Matrix::Identity(n, n);
  const auto g = generalized_symmetric_eigen(kk, b);
  ASSERT_TRUE(g);
  EXPECT_LT((kk * g->vectors - b * g->vectors * g->values.asDiagonal()).norm(), 1e-11 * kk.norm());
  EXPECT_LT((g->vectors.transpose() * b * g->vectors - Matrix::Identity(n, n)).norm(), 1e-11);
  // B not positive definite: refused.
  Matrix indefinite = Matrix::Identity(n, n);
  indefinite(4, 4) = -1.0;
  EXPECT_FALSE(generalized_symmetric_eigen(kk, indefinite));
}

TEST(DenseSvd, FactorsOrthogonalBasesAndNullSpacesOfWideTallAndRankDeficient) {
  for (const auto& [rows, cols] : {std::pair{7, 11}, std::pair{11, 7}, std::pair{6, 6}}) {
    SCOPED_TRACE(testing::Message() << rows << " x " << cols);
    const Matrix a = random_matrix(rows, cols, 4);
    const Svd s = svd(a, true, true);
    const Index r = std::min(rows, cols);
    ASSERT_EQ(s.singular_values.size(), r);
    ASSERT_EQ(s.u.rows(), rows);
    ASSERT_EQ(s.u.cols(), rows);
    ASSERT_EQ(s.v.rows(), cols);
    ASSERT_EQ(s.v.cols(), cols);
    for (Index k = 1; k < r; ++k) EXPECT_GE(s.singular_values[k - 1], s.singular_values[k]);
    EXPECT_LT((s.u.transpose() * s.u - Matrix::Identity(rows, rows)).norm(), 1e-13);
    EXPECT_LT((s.v.transpose() * s.v - Matrix::Identity(cols, cols)).norm(), 1e-13);
    Matrix sigma = Matrix::Zero(rows, cols);
    sigma.diagonal().head(r) = s.singular_values;
    EXPECT_LT((s.u * sigma * s.v.transpose() - a).norm(), 1e-13 * a.norm());
    const Svd values = svd(a, false, false);
    EXPECT_LT((values.singular_values - s.singular_values).norm(), 1e-12 * a.norm());
    EXPECT_EQ(values.u.size() + values.v.size(), 0);
  }
  // Rank 3 of 5 columns: the trailing right singular vectors span the null space.
  const Matrix a = random_matrix(8, 3, 5) * random_matrix(3, 5, 6);
  const Svd s = svd(a, false, true);
  EXPECT_EQ(s.u.size(), 0);
  EXPECT_LT(s.singular_values[3], 1e-13 * s.singular_values[0]);
  EXPECT_LT((a * s.v.rightCols(2)).norm(), 1e-13 * a.norm());
}

TEST(DenseRowSpaceComplement, AnOrthonormalNullSpaceOfWideMatricesTheSvdsOwnWhereItFactorsByLq) {
  // Wide enough for dgesdd's LQ path (11 x 7 / 6 = 12.8 <= 15) and not (7 x 9).
  for (const auto& [rows, cols] : {std::pair{7, 15}, std::pair{7, 9}, std::pair{83, 157}}) {
    SCOPED_TRACE(testing::Message() << rows << " x " << cols);
    Matrix a = random_matrix(rows, cols, 8);
    a.row(0) *= 1e6;  // rows of unlike sizes, as a constraint Jacobian's
    Vector sigma;
    const Matrix y = row_space_complement(a, &sigma);
    // A's singular values, L's of A = [L 0] Q.
    EXPECT_LT((sigma - svd(a, false, false).singular_values).norm(), 1e-13 * a.norm());
    ASSERT_EQ(y.rows(), cols);
    ASSERT_EQ(y.cols(), cols - rows);
    EXPECT_LT((y.transpose() * y - Matrix::Identity(cols - rows, cols - rows)).norm(), 1e-13);
    EXPECT_LT((a * y).norm(), 1e-14 * a.norm() * std::sqrt(double(cols)));
    // The subspace of the SVD's trailing right singular vectors.
    const Matrix v2 = svd(a, false, true).v.rightCols(cols - rows);
    EXPECT_LT((v2 * v2.transpose() - y * y.transpose()).norm(), 1e-12);
    if (cols * 6 >= rows * 11) {
      EXPECT_LT((v2 - y).cwiseAbs().maxCoeff(), 1e-15) << "not the SVD's own vectors";
    }
  }
  EXPECT_EQ(row_space_complement(random_matrix(5, 5, 1)).cols(), 0);
  EXPECT_EQ(row_space_complement(random_matrix(6, 4, 1)).cols(), 0);
  EXPECT_TRUE(row_space_complement(Matrix(0, 4)).isIdentity());
  Matrix bad = random_matrix(2, 5, 1);
  bad(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)row_space_complement(bad), NumericalError);
}

TEST(DenseRowSpaceComplement, FullRowRankAsTheSingularValuesDecideIt) {
  // A = U diag(sigma) V^T (83 x 157, as the nose gear's constraint rows) with sigma_min /
  // sigma_max from well conditioned (the condition estimate decides) to either side of the
  // threshold 1e-10 (L's singular values decide); a row that repeats another.
  const int m = 83, n = 157;
  const Matrix u = svd(random_matrix(m, m, 21), true, false).u;
  const Matrix v = svd(random_matrix(n, n, 22), true, false).u.leftCols(m);
  for (const double ratio : {1.0, 1e-3, 1e-8, 3e-10, 3e-11, 1e-14}) {
    SCOPED_TRACE(testing::Message() << "sigma_min / sigma_max = " << ratio);
    Vector sigma(m);
    for (int i = 0; i < m; ++i) sigma[i] = std::pow(ratio, double(i) / (m - 1));
    const Matrix a = u * sigma.asDiagonal() * v.transpose();
    const Vector s = svd(a, false, false).singular_values;
    const bool expected = s[m - 1] > 1e-10 * s[0];
    bool full_rank = !expected;
    const Matrix y = row_space_complement(a, 1e-10, full_rank);
    EXPECT_EQ(full_rank, expected);
    EXPECT_LT((y - row_space_complement(a)).norm(), 1e-14);
  }
  Matrix repeated = random_matrix(m, n, 23);
  repeated.row(10) = repeated.row(40);
  bool full_rank = true;
  (void)row_space_complement(repeated, 1e-10, full_rank);
  EXPECT_FALSE(full_rank);
  full_rank = false;
  (void)row_space_complement(random_matrix(m, n, 24), 1e-10, full_rank);
  EXPECT_TRUE(full_rank);
  // Square and tall matrices have no complement; a square regular one has full row rank.
  EXPECT_EQ(row_space_complement(random_matrix(5, 5, 1), 1e-10, full_rank).cols(), 0);
  EXPECT_TRUE(full_rank);
  EXPECT_EQ(row_space_complement(random_matrix(6, 4, 1), 1e-10, full_rank).cols(), 0);
  EXPECT_FALSE(full_rank);
}

TEST(DenseConcurrency, TwoThreadsGetTheAnswersOfOne) {
  // The loaded BLAS (the pthread build the stages link) is called from two threads side by
  // side: each decomposition with its vectors gives exactly what one thread gives. With
  // Debian's serial OpenBLAS and the calls not serialised, about one in ten such calls
  // differed (its threads share its work buffers; io/blas.h).
  ASSERT_TRUE(io::blas_is_thread_safe()) << io::blas_configuration();
  struct Answer {
    CVector eigenvalues;
    CMatrix eigenvectors;
    Vector singular_values, l_singular_values, symmetric_values;
    Matrix v, complement, symmetric_vectors, generalized_vectors;
    bool operator==(const Answer&) const = default;
  };
  std::vector<Matrix> inputs;
  for (unsigned s = 0; s < 16; ++s) inputs.push_back(random_matrix(60 + 4 * s, 60 + 4 * s, 10 + s));
  const auto answer = [](const Matrix& a) {
    Answer r;
    const auto e = eigen(a, true);
    r.eigenvalues = e->values;
    r.eigenvectors = e->vectors;
    const Index m = a.rows() / 2;
    const Svd d = svd(a.topRows(m), false, true);
    r.singular_values = d.singular_values;
    r.v = d.v;
    r.complement = row_space_complement(a.topRows(m / 2), &r.l_singular_values);
    const Matrix sym = a + a.transpose();
    const auto se = symmetric_eigen(sym);
    r.symmetric_values = se->values;
    r.symmetric_vectors = se->vectors;
    const Matrix spd = a * a.transpose() + Matrix::Identity(a.rows(), a.cols());
    r.generalized_vectors = generalized_symmetric_eigen(sym, spd)->vectors;
    return r;
  };
  std::vector<Answer> serial;
  for (const Matrix& a : inputs) serial.push_back(answer(a));
  std::atomic<int> differ{0};
  const auto work = [&](std::size_t first) {
    for (int round = 0; round < 3; ++round)
      for (std::size_t i = first; i < inputs.size(); i += 2)
        if (!(answer(inputs[i]) == serial[i])) ++differ;
  };
  std::thread t0(work, 0), t1(work, 1);
  t0.join();
  t1.join();
  EXPECT_EQ(differ.load(), 0) << "of " << 3 * inputs.size() << " sets of decompositions on two threads at once";
}

TEST(Blas, TwoThreadsCallingZgemvAtOnceGetTheProductsOfOne) {
  // UMFPACK's complex LU calls zgemv, on both threads of a map's Hopf curves. OpenBLAS's
  // serial build shares one work buffer among its level-2 kernels (io/blas.h): there two
  // threads got each other's products about once in 25 calls. The loaded library (the
  // pthread build, scripts/install-deps.sh, at one thread as the stages set it) must give
  // every product to the bit, and say that it is safe.
  io::single_threaded_blas();
  EXPECT_TRUE(io::blas_is_thread_safe()) << io::blas_configuration();
  const int n = 100, one_step = 1;
  std::vector<std::complex<double>> a(std::size_t(n) * n), x(n), expected(n);
  for (int j = 0; j < n; ++j) {
    x[j] = {std::cos(0.3 * j), std::sin(0.7 * j)};
    for (int i = 0; i < n; ++i) a[std::size_t(j) * n + i] = {std::sin(0.1 * i + 0.2 * j), std::cos(0.3 * i - j)};
  }
  const std::complex<double> alpha = 1.0, beta = 0.0;
  zgemv_("N", &n, &n, &alpha, a.data(), &n, x.data(), &one_step, &beta, expected.data(), &one_step);
  std::atomic<int> differ{0};
  auto work = [&] {
    std::vector<std::complex<double>> y(n);
    for (int k = 0; k < 5000; ++k) {
      zgemv_("N", &n, &n, &alpha, a.data(), &n, x.data(), &one_step, &beta, y.data(), &one_step);
      if (y != expected) ++differ;
    }
  };
  std::thread t0(work), t1(work);
  t0.join();
  t1.join();
  EXPECT_EQ(differ.load(), 0) << "of 10000 products on two threads at once";
}

int threads_of_this_process() {
  const std::filesystem::directory_iterator tasks("/proc/self/task");
  return static_cast<int>(std::distance(begin(tasks), end(tasks)));
}

TEST(Blas, OneThreadJoinsTheWorkersThePthreadBuildStarted) {
  // The pthread build starts its workers when it is loaded (one per core beyond the first;
  // none here, where the tests run with OPENBLAS_NUM_THREADS=1, so the test asks for two),
  // and idle they spin for a tenth of a second on a core a stage needs. One thread for the
  // calls must also join them, and the products stay those of one thread.
  using SetThreads = void (*)(int);
  auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (set == nullptr) GTEST_SKIP() << "the loaded BLAS is not OpenBLAS";
  const int before = threads_of_this_process();
  set(2);
  const int n = 300;
  const Matrix a = random_matrix(n, n, 5), b = random_matrix(n, n, 6);
  auto product = [&] {  // by the library's dgemm
    Matrix c(n, n);
    const double one = 1.0, zero = 0.0;
    dgemm_("N", "N", &n, &n, &n, &one, a.data(), &n, b.data(), &n, &zero, c.data(), &n);
    return c;
  };
  const Matrix on_two = product();
  const int with_workers = threads_of_this_process();
  io::single_threaded_blas();
  EXPECT_GT(with_workers, before) << "openblas_set_num_threads(2) started no worker";
  EXPECT_EQ(threads_of_this_process(), before) << "the workers are still there";
  const Matrix reference = a * b;  // Eigen's own
  const double size = reference.cwiseAbs().maxCoeff();
  EXPECT_LE((on_two - reference).cwiseAbs().maxCoeff(), 1e-13 * n * size);
  EXPECT_LE((product() - reference).cwiseAbs().maxCoeff(), 1e-13 * n * size) << "after the workers went";
}

}  // namespace
}  // namespace shimmy::dense
