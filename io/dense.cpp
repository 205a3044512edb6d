#include "io/dense.h"

#include "io/blas.h"
#include "io/error.h"

#include <algorithm>
#include <limits>
#include <mutex>
#include <vector>

extern "C" {
void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda, double* wr, double* wi,
            double* vl, const int* ldvl, double* vr, const int* ldvr, double* work, const int* lwork, int* info);
void dsyevd_(const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* w, double* work,
             const int* lwork, int* iwork, const int* liwork, int* info);
void dsygvd_(const int* itype, const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* b,
             const int* ldb, double* w, double* work, const int* lwork, int* iwork, const int* liwork, int* info);
void dgesdd_(const char* jobz, const int* m, const int* n, double* a, const int* lda, double* s, double* u,
             const int* ldu, double* vt, const int* ldvt, double* work, const int* lwork, int* iwork, int* info);
void dgelqf_(const int* m, const int* n, double* a, const int* lda, double* tau, double* work, const int* lwork,
             int* info);
void dormlq_(const char* side, const char* trans, const int* m, const int* n, const int* k, const double* a,
             const int* lda, const double* tau, double* c, const int* ldc, double* work, const int* lwork, int* info);
void dtrcon_(const char* norm, const char* uplo, const char* diag, const int* n, const double* a, const int* lda,
             double* rcond, double* work, int* iwork, int* info);
void dgesvd_(const char* jobu, const char* jobvt, const int* m, const int* n, double* a, const int* lda, double* s,
             double* u, const int* ldu, double* vt, const int* ldvt, double* work, const int* lwork, int* info);
}

namespace shimmy::dense {
namespace {

/// Held around each LAPACK call where the BLAS library is not safe under concurrent calls
/// (OpenBLAS built SINGLE_THREADED, io/blas.h: two threads share its work buffers). The
/// pthread build the stages link locks its buffers, and its LAPACK keeps no state between
/// calls (no static locals but in the xLACON estimators, which nothing here calls): threads
/// call it side by side (a test compares their results with one thread's).
std::unique_lock<std::mutex> lapack_lock() {
  static std::mutex m;
  static const bool concurrent = io::blas_is_thread_safe();
  return concurrent ? std::unique_lock<std::mutex>() : std::unique_lock<std::mutex>(m);
}

int to_int(Index n, const char* what) {
  if (n > std::numeric_limits<int>::max()) throw numerical_error("{}: dimension {} beyond LAPACK's int", what, n);
  return static_cast<int>(n);
}

/// The workspace size a query (lwork = -1) returned.
int work_size(double query) { return std::max(1, static_cast<int>(query)); }

}  // namespace

Svd svd(const Matrix& a, bool want_u, bool want_v) {
  if (!a.allFinite()) throw numerical_error("SVD: the {} x {} matrix has non-finite entries", a.rows(), a.cols());
  const int m = to_int(a.rows(), "SVD"), n = to_int(a.cols(), "SVD");
  Svd out;
  out.singular_values.resize(std::min(m, n));
  if (m == 0 || n == 0) {
    if (want_u) out.u = Matrix::Identity(m, m);
    if (want_v) out.v = Matrix::Identity(n, n);
    return out;
  }
  const bool vectors = want_u || want_v;
  Matrix work_a = a;
  Matrix u(vectors ? m : 1, vectors ? m : 1), vt(vectors ? n : 1, vectors ? n : 1);
  const int ldu = static_cast<int>(u.rows()), ldvt = static_cast<int>(vt.rows());
  int info = 0;
  {
    const auto lock = lapack_lock();
    const char jobz = vectors ? 'A' : 'N';
    std::vector<int> iwork(8 * static_cast<std::size_t>(std::min(m, n)));
    double query = 0.0;
    int lwork = -1;
    dgesdd_(&jobz, &m, &n, work_a.data(), &m, out.singular_values.data(), u.data(), &ldu, vt.data(), &ldvt, &query,
            &lwork, iwork.data(), &info);
    if (info == 0) {
      lwork = work_size(query);
      std::vector<double> work(static_cast<std::size_t>(lwork));
      dgesdd_(&jobz, &m, &n, work_a.data(), &m, out.singular_values.data(), u.data(), &ldu, vt.data(), &ldvt,
              work.data(), &lwork, iwork.data(), &info);
    }
    if (info > 0) {
      // Divide and conquer did not converge: the QR iteration of dgesvd, on the original.
      work_a = a;
      const char job = vectors ? 'A' : 'N';
      lwork = -1;
      dgesvd_(&job, &job, &m, &n, work_a.data(), &m, out.singular_values.data(), u.data(), &ldu, vt.data(), &ldvt,
              &query, &lwork, &info);
      if (info == 0) {
        lwork = work_size(query);
        std::vector<double> work(static_cast<std::size_t>(lwork));
        dgesvd_(&job, &job, &m, &n, work_a.data(), &m, out.singular_values.data(), u.data(), &ldu, vt.data(), &ldvt,
                work.data(), &lwork, &info);
      }
    }
  }
  if (info != 0) throw numerical_error("SVD of a {} x {} matrix: LAPACK did not converge (info {})", m, n, info);
  if (want_u) out.u = std::move(u);
  if (want_v) out.v = vt.transpose();
  return out;
}

namespace {
/// The complement of a wide A's row space from A = [L 0] Q, and L (m < n).
Matrix lq_complement(const Matrix& a, Matrix& l) {
  const int m = to_int(a.rows(), "row space complement"), n = to_int(a.cols(), "row space complement");
  // A = L Q (dgelqf), then Q's last n - m rows, as the columns of Q^T [0; I] (dormlq): the
  // same factorisation as dgesdd's for a wide matrix (its path for n >= 11 m / 6), whose
  // right singular vectors beyond the m-th are these rows. Applied to the n - m columns
  // only, the reflectors cost less than forming the whole n x n Q (dorglq).
  Matrix q = a;
  std::vector<double> tau(static_cast<std::size_t>(m));
  Matrix y = Matrix::Zero(n, n - m);
  y.bottomRows(n - m).setIdentity();
  int info = 0;
  {
    const auto lock = lapack_lock();
    double query = 0.0;
    int lwork = -1;
    dgelqf_(&m, &n, q.data(), &m, tau.data(), &query, &lwork, &info);
    if (info == 0) {
      lwork = work_size(query);
      std::vector<double> work(static_cast<std::size_t>(lwork));
      dgelqf_(&m, &n, q.data(), &m, tau.data(), work.data(), &lwork, &info);
    }
    if (info == 0) l = q.leftCols(m).triangularView<Eigen::Lower>();
    const char side = 'L', trans = 'T';
    const int cols = n - m;
    if (info == 0) {
      lwork = -1;
      dormlq_(&side, &trans, &n, &cols, &m, q.data(), &m, tau.data(), y.data(), &n, &query, &lwork, &info);
    }
    if (info == 0) {
      lwork = work_size(query);
      std::vector<double> work(static_cast<std::size_t>(lwork));
      dormlq_(&side, &trans, &n, &cols, &m, q.data(), &m, tau.data(), y.data(), &n, work.data(), &lwork, &info);
    }
  }
  if (info != 0) throw numerical_error("LQ of a {} x {} matrix: LAPACK failed (info {})", m, n, info);
  return y;
}
}  // namespace

Matrix row_space_complement(const Matrix& a, Vector* singular_values) {
  if (!a.allFinite())
    throw numerical_error("row space complement: the {} x {} matrix has non-finite entries", a.rows(), a.cols());
  const Index m = a.rows(), n = a.cols();
  if (m >= n || m == 0) {
    if (singular_values) *singular_values = svd(a, false, false).singular_values;
    return m >= n ? Matrix(n, 0) : Matrix(Matrix::Identity(n, n));
  }
  Matrix l;
  Matrix y = lq_complement(a, l);
  // A's singular values are L's: what dgesdd computes for A without vectors (it factors a
  // wide A the same way first), without a second LQ.
  if (singular_values) *singular_values = svd(l, false, false).singular_values;
  return y;
}

Matrix row_space_complement(const Matrix& a, double rtol, bool& full_rank) {
  if (!a.allFinite())
    throw numerical_error("row space complement: the {} x {} matrix has non-finite entries", a.rows(), a.cols());
  const Index m = a.rows(), n = a.cols();
  const auto by_singular_values = [rtol](const Vector& sigma) {
    return sigma.size() > 0 && sigma[0] > 0.0 && sigma[sigma.size() - 1] > rtol * sigma[0];
  };
  if (m >= n || m == 0) {
    full_rank = m == 0 || (m == n && by_singular_values(svd(a, false, false).singular_values));
    return m >= n ? Matrix(n, 0) : Matrix(Matrix::Identity(n, n));
  }
  Matrix l;
  Matrix y = lq_complement(a, l);
  // sigma_min / sigma_max of L is at least rcond_1 / m (the 1-norm and the 2-norm of an m x m
  // matrix are within sqrt(m) of each other). dtrcon's rcond_1 rests on an estimate of
  // |L^-1|_1 from below, which LAPACK's estimator (dlacn2, reentrant: its state is in its
  // arguments) gets within a factor of a few: a hundred times over the threshold leaves no
  // doubt, and the SVD of L (27 times dtrcon's time for the nose gear's 83 x 83 L) decides
  // only what is closer to it.
  const int mi = to_int(m, "row space complement");
  double rcond = 0.0;
  int info = 0;
  {
    const auto lock = lapack_lock();
    std::vector<double> work(3 * static_cast<std::size_t>(mi));
    std::vector<int> iwork(static_cast<std::size_t>(mi));
    const char norm = '1', uplo = 'L', diag = 'N';
    dtrcon_(&norm, &uplo, &diag, &mi, l.data(), &mi, &rcond, work.data(), iwork.data(), &info);
  }
  full_rank = info == 0 && rcond >= 100.0 * static_cast<double>(m) * rtol
                  ? true
                  : by_singular_values(svd(l, false, false).singular_values);
  return y;
}

std::optional<GeneralEigen> eigen(const Matrix& a, bool vectors) {
  if (a.rows() != a.cols()) throw numerical_error("eigen: the matrix is {} x {}, not square", a.rows(), a.cols());
  if (!a.allFinite()) return std::nullopt;
  const int n = to_int(a.rows(), "eigen");
  GeneralEigen out;
  if (n == 0) return out;
  Matrix work_a = a;
  Vector wr(n), wi(n);
  Matrix vr(vectors ? n : 1, vectors ? n : 1);
  const int ldvr = static_cast<int>(vr.rows()), one = 1;
  double vl = 0.0;
  int info = 0;
  {
    const auto lock = lapack_lock();
    const char jobvl = 'N', jobvr = vectors ? 'V' : 'N';
    double query = 0.0;
    int lwork = -1;
    dgeev_(&jobvl, &jobvr, &n, work_a.data(), &n, wr.data(), wi.data(), &vl, &one, vr.data(), &ldvr, &query, &lwork,
           &info);
    if (info == 0) {
      lwork = work_size(query);
      std::vector<double> work(static_cast<std::size_t>(lwork));
      dgeev_(&jobvl, &jobvr, &n, work_a.data(), &n, wr.data(), wi.data(), &vl, &one, vr.data(), &ldvr, work.data(),
             &lwork, &info);
    }
  }
  if (info != 0) return std::nullopt;
  out.values.resize(n);
  for (int k = 0; k < n; ++k) out.values[k] = {wr[k], wi[k]};
  if (vectors) {
    // A complex pair is stored as two real columns: v_k = re + i im, v_{k+1} its conjugate.
    out.vectors.resize(n, n);
    for (int k = 0; k < n; ++k) {
      if (wi[k] != 0.0 && k + 1 < n) {
        out.vectors.col(k).real() = vr.col(k);
        out.vectors.col(k).imag() = vr.col(k + 1);
        out.vectors.col(k + 1) = out.vectors.col(k).conjugate();
        ++k;
      } else {
        out.vectors.col(k) = vr.col(k).cast<std::complex<double>>();
      }
    }
  }
  return out;
}

namespace {

/// dsyevd (b == nullptr) or dsygvd with itype 1 on the lower triangles.
std::optional<SymmetricEigen> symmetric(const Matrix& a, const Matrix* b, bool vectors) {
  if (a.rows() != a.cols() || (b && (b->rows() != a.rows() || b->cols() != a.cols())))
    throw numerical_error("symmetric eigen: the matrices are {} x {} and {} x {}, not square and alike", a.rows(),
                          a.cols(), b ? b->rows() : a.rows(), b ? b->cols() : a.cols());
  if (!a.allFinite() || (b && !b->allFinite())) return std::nullopt;
  const int n = to_int(a.rows(), "symmetric eigen");
  SymmetricEigen out;
  out.values.resize(n);
  if (n == 0) return out;
  Matrix work_a = a, work_b = b ? *b : Matrix();
  int info = 0;
  {
    const auto lock = lapack_lock();
    const char jobz = vectors ? 'V' : 'N', uplo = 'L';
    const int itype = 1;
    double query = 0.0;
    int iquery = 0, lwork = -1, liwork = -1;
    const auto call = [&](double* work, int* iwork) {
      if (b)
        dsygvd_(&itype, &jobz, &uplo, &n, work_a.data(), &n, work_b.data(), &n, out.values.data(), work, &lwork, iwork,
                &liwork, &info);
      else
        dsyevd_(&jobz, &uplo, &n, work_a.data(), &n, out.values.data(), work, &lwork, iwork, &liwork, &info);
    };
    call(&query, &iquery);
    if (info == 0) {
      lwork = work_size(query);
      liwork = std::max(1, iquery);
      std::vector<double> work(static_cast<std::size_t>(lwork));
      std::vector<int> iwork(static_cast<std::size_t>(liwork));
      call(work.data(), iwork.data());
    }
  }
  if (info != 0) return std::nullopt;
  if (vectors) out.vectors = std::move(work_a);
  return out;
}

}  // namespace

std::optional<SymmetricEigen> symmetric_eigen(const Matrix& a, bool vectors) { return symmetric(a, nullptr, vectors); }

std::optional<SymmetricEigen> generalized_symmetric_eigen(const Matrix& a, const Matrix& b) {
  return symmetric(a, &b, true);
}

}  // namespace shimmy::dense
