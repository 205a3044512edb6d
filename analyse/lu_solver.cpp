#include "analyse/lu_solver.h"

// GCC 12 reports a false -Wuse-after-free inside Eigen's aligned allocator when
// PartialPivLU temporaries are inlined here.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif

#include <Eigen/LU>
#include <Eigen/UmfPackSupport>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

namespace shimmy::analyse {

double detail::inverse_power_of_two(double m) {
  return m > 0.0 && std::isfinite(m) ? std::exp2(-std::round(std::log2(m))) : 1.0;
}
namespace {

/// UMFPACK through Eigen, with access to the numeric object for a determinant that does
/// not overflow (mantissa and base-10 exponent).
template <typename Scalar>
class Umfpack : public Eigen::UmfPackLU<Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int>> {
 public:
  [[nodiscard]] std::pair<int, double> sign_log_determinant() const {
    double info[UMFPACK_INFO];
    double mx[2] = {0.0, 0.0};
    double ex = 0.0;
    if constexpr (std::is_same_v<Scalar, double>)
      umfpack_di_get_determinant(mx, &ex, this->m_numeric, info);
    else
      umfpack_zi_get_determinant(mx, mx + 1, &ex, this->m_numeric, info);
    const double mag = std::hypot(mx[0], mx[1]);
    if (mag == 0.0) return {0, -INFINITY};
    const int sign = std::is_same_v<Scalar, double> ? (mx[0] > 0 ? 1 : -1) : 1;
    return {sign, std::log(mag) + ex * std::log(10.0)};
  }
  /// x with A^H x = b (UMFPACK_At: the conjugate transpose for complex A, the transpose for
  /// real A), from the factors of A.
  [[nodiscard]] bool solve_adjoint(const Eigen::Matrix<Scalar, -1, 1>& b, Eigen::Matrix<Scalar, -1, 1>& x) const {
    x.resize(b.size());
    const int status = Eigen::umfpack_solve(
        UMFPACK_At, this->mp_matrix.outerIndexPtr(), this->mp_matrix.innerIndexPtr(), this->mp_matrix.valuePtr(),
        x.data(), b.data(), this->m_numeric, this->m_control.data(), this->m_umfpackInfo.data());
    return status == UMFPACK_OK;
  }
};

}  // namespace

namespace {
/// A size of an entry for the equilibration: |x|, and max(|Re x|, |Im x|) for complex x
/// (within sqrt 2 of the modulus, and without the hypot that made the complex scaling
/// loops a tenth of a Hopf curve's time).
double magnitude(double x) { return std::abs(x); }
double magnitude(const Complex& x) { return std::max(std::abs(x.real()), std::abs(x.imag())); }
}  // namespace

/// Dense LU with partial pivoting, right-looking and blocked (one matrix product per panel
/// for the trailing update), pivots chosen by |Re z| + |Im z| as LAPACK's zgetrf chooses
/// them. Eigen's PartialPivLU scores complex pivots by |z|: a hypot for every entry below
/// the diagonal, 6 % of a map of the nose gear. P A = L U, P the row exchanges in order.
class ComplexDenseLu {
 public:
  using Mat = Eigen::MatrixXcd;
  using Vec = Eigen::VectorXcd;
  void compute(Mat a) {
    lu_ = std::move(a);
    const int n = static_cast<int>(lu_.rows());
    pivot_.assign(static_cast<std::size_t>(n), 0);
    sign_ = 1;
    constexpr int panel = 32;
    for (int k0 = 0; k0 < n; k0 += panel) {
      const int kb = std::min(panel, n - k0);
      for (int k = k0; k < k0 + kb; ++k) {
        int p = k;
        double best = -1.0;
        for (int i = k; i < n; ++i) {
          const double score = std::abs(lu_(i, k).real()) + std::abs(lu_(i, k).imag());
          if (score > best) {
            best = score;
            p = i;
          }
        }
        pivot_[static_cast<std::size_t>(k)] = p;
        if (p != k) {
          lu_.row(k).swap(lu_.row(p));
          sign_ = -sign_;
        }
        const Complex d = lu_(k, k);
        if (d == Complex(0.0)) continue;  // singular: the zero pivot stays, pivot_ratio sees it
        const int below = n - k - 1, rest = k0 + kb - k - 1;
        lu_.col(k).tail(below) /= d;
        if (rest > 0 && below > 0)
          lu_.block(k + 1, k + 1, below, rest).noalias() -= lu_.col(k).tail(below) * lu_.row(k).segment(k + 1, rest);
      }
      const int right = n - k0 - kb;
      if (right > 0) {
        lu_.block(k0, k0, kb, kb).triangularView<Eigen::UnitLower>().solveInPlace(lu_.block(k0, k0 + kb, kb, right));
        lu_.block(k0 + kb, k0 + kb, right, right).noalias() -=
            lu_.block(k0 + kb, k0, right, kb) * lu_.block(k0, k0 + kb, kb, right);
      }
    }
  }
  template <typename B>
  [[nodiscard]] B solve(B b) const {
    for (std::size_t k = 0; k < pivot_.size(); ++k)
      if (pivot_[k] != static_cast<int>(k)) b.row(static_cast<Eigen::Index>(k)).swap(b.row(pivot_[k]));
    lu_.triangularView<Eigen::UnitLower>().solveInPlace(b);
    lu_.triangularView<Eigen::Upper>().solveInPlace(b);
    return b;
  }
  /// A^H y = b: A^H = U^H L^H P, so y = P^T L^-H U^-H b.
  [[nodiscard]] Vec solve_adjoint(Vec b) const {
    lu_.triangularView<Eigen::Upper>().adjoint().solveInPlace(b);
    lu_.triangularView<Eigen::UnitLower>().adjoint().solveInPlace(b);
    for (std::size_t k = pivot_.size(); k-- > 0;)
      if (pivot_[k] != static_cast<int>(k)) std::swap(b[static_cast<Eigen::Index>(k)], b[pivot_[k]]);
    return b;
  }
  [[nodiscard]] const Mat& matrixLU() const { return lu_; }
  [[nodiscard]] int permutation_sign() const { return sign_; }

 private:
  Mat lu_;
  std::vector<int> pivot_;
  int sign_ = 1;
};

template <typename Scalar>
using DenseFactors = std::conditional_t<std::is_same_v<Scalar, Complex>, ComplexDenseLu,
                                        Eigen::PartialPivLU<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>>;

template <typename Scalar>
struct LuSolver<Scalar>::Impl {
  bool sparse = false;
  // Dense: the factors of Dr A Dc (rows, then columns equilibrated to unit largest entry in
  // powers of two), so that the singularity test compares pivots of like size on models
  // whose rows span many orders of magnitude.
  DenseFactors<Scalar> dense;
  Mat scaled;  // Dr A Dc itself, for a step of iterative refinement
  Vector row_scale, col_scale;
  Umfpack<Scalar> umf;
  Sparse matrix;  // UMFPACK's solve reads the matrix arrays again: keep them alive
};

template <typename Scalar>
LuSolver<Scalar>::LuSolver() : impl_(std::make_unique<Impl>()) {}
template <typename Scalar>
LuSolver<Scalar>::~LuSolver() = default;
template <typename Scalar>
LuSolver<Scalar>::LuSolver(LuSolver&&) noexcept = default;
template <typename Scalar>
LuSolver<Scalar>& LuSolver<Scalar>::operator=(LuSolver&&) noexcept = default;

template <typename Scalar>
bool LuSolver<Scalar>::factor(const Sparse& a, bool sparse) {
  assert(a.rows() == a.cols());
  rows_ = static_cast<int>(a.rows());
  impl_->sparse = sparse;
  if (sparse) {
    impl_->matrix = a;
    impl_->matrix.makeCompressed();
    impl_->umf.compute(impl_->matrix);
    return impl_->umf.info() == Eigen::Success && sign_log_determinant().first != 0;
  }
  // The scales from the sparse entries (column by column, in storage order), then the
  // scaled dense matrix in one pass.
  Vector row_max = Vector::Zero(rows_), col_max = Vector::Zero(rows_);
  for (int k = 0; k < rows_; ++k)
    for (typename Sparse::InnerIterator it(a, k); it; ++it)
      row_max[it.row()] = std::max(row_max[it.row()], magnitude(it.value()));
  impl_->row_scale.resize(rows_);
  for (int i = 0; i < rows_; ++i) impl_->row_scale[i] = detail::inverse_power_of_two(row_max[i]);
  for (int k = 0; k < rows_; ++k)
    for (typename Sparse::InnerIterator it(a, k); it; ++it)
      col_max[k] = std::max(col_max[k], magnitude(it.value()) * impl_->row_scale[it.row()]);
  impl_->col_scale.resize(rows_);
  for (int k = 0; k < rows_; ++k) impl_->col_scale[k] = detail::inverse_power_of_two(col_max[k]);
  Mat d = Mat::Zero(rows_, rows_);
  for (int k = 0; k < rows_; ++k)
    for (typename Sparse::InnerIterator it(a, k); it; ++it)
      d(it.row(), k) = it.value() * (impl_->row_scale[it.row()] * impl_->col_scale[k]);
  impl_->scaled = d;
  impl_->dense.compute(std::move(d));
  return pivot_ratio() > 1e-15;
}

template <typename Scalar>
typename LuSolver<Scalar>::Vec LuSolver<Scalar>::solve(const Vec& b) const {
  if (impl_->sparse) return impl_->umf.solve(b);
  const auto r = impl_->row_scale.template cast<Scalar>();
  const auto c = impl_->col_scale.template cast<Scalar>();
  const Vec rb = r.cwiseProduct(b);
  Vec y = impl_->dense.solve(rb);
  // One step of iterative refinement with the matrix itself (LAPACK's xGERFS): the Hopf
  // system of the simplified gear stalled near 1e-8 on the dense factors alone, and converges
  // quadratically to the sparse path's point (1e-15) with it.
  y += impl_->dense.solve(Vec(rb - impl_->scaled * y));
  return c.cwiseProduct(y);
}

template <typename Scalar>
typename LuSolver<Scalar>::Mat LuSolver<Scalar>::solve(const Mat& b) const {
  if (impl_->sparse) return impl_->umf.solve(b);
  const auto r = impl_->row_scale.template cast<Scalar>();
  const auto c = impl_->col_scale.template cast<Scalar>();
  const Mat rb = r.asDiagonal() * b;
  Mat y = impl_->dense.solve(rb);
  y += impl_->dense.solve(Mat(rb - impl_->scaled * y));  // refinement, as for one right-hand side
  return c.asDiagonal() * y;
}

template <typename Scalar>
typename LuSolver<Scalar>::Vec LuSolver<Scalar>::solve_adjoint(const Vec& b) const {
  if (impl_->sparse) {
    Vec x;
    if (!impl_->umf.solve_adjoint(b, x)) x.setConstant(b.size(), Scalar(std::numeric_limits<double>::quiet_NaN()));
    return x;
  }
  // A = Dr^-1 (Dr A Dc) Dc^-1 with real diagonal scales: A^-H b = Dr (Dr A Dc)^-H Dc b.
  const auto r = impl_->row_scale.template cast<Scalar>();
  const auto c = impl_->col_scale.template cast<Scalar>();
  const Vec cb = c.cwiseProduct(b);
  auto adjoint_solve = [&](const Vec& rhs) {
    Vec y;
    if constexpr (std::is_same_v<Scalar, Complex>)
      y = impl_->dense.solve_adjoint(rhs);
    else
      y = impl_->dense.adjoint().solve(rhs);  // assigned, not nested: Eigen evaluates adjoint solves by assignment
    return y;
  };
  Vec y = adjoint_solve(cb);
  y += adjoint_solve(Vec(cb - impl_->scaled.adjoint() * y));  // refinement, as for solve
  return r.cwiseProduct(y);
}

template <typename Scalar>
std::pair<int, double> LuSolver<Scalar>::sign_log_determinant() const {
  if (impl_->sparse) return impl_->umf.sign_log_determinant();
  const Mat& lu = impl_->dense.matrixLU();
  int sign = 1;
  double log_det = 0.0;
  // The permutation's sign times the product of U's diagonal.
  if constexpr (std::is_same_v<Scalar, Complex>)
    sign = impl_->dense.permutation_sign();
  else
    sign = impl_->dense.permutationP().determinant();
  for (int i = 0; i < lu.rows(); ++i) {
    const Scalar d = lu(i, i);
    const double m = std::abs(d);
    if (m == 0.0) return {0, -INFINITY};
    if constexpr (std::is_same_v<Scalar, double>)
      if (d < 0) sign = -sign;
    log_det += std::log(m);
  }
  // det A = det(Dr A Dc) / (prod Dr prod Dc), the scales positive.
  log_det -= impl_->row_scale.array().log().sum() + impl_->col_scale.array().log().sum();
  return {sign, log_det};
}

template <typename Scalar>
double LuSolver<Scalar>::pivot_ratio() const {
  if (impl_->sparse) {
    const auto [sign, log_det] = sign_log_determinant();
    return sign == 0 ? 0.0 : 1.0;
  }
  const Mat& lu = impl_->dense.matrixLU();
  if (lu.rows() == 0) return 1.0;
  const auto d = lu.diagonal().cwiseAbs();
  const double mx = d.maxCoeff();
  return mx == 0.0 ? 0.0 : d.minCoeff() / mx;
}

template class LuSolver<double>;
template class LuSolver<Complex>;

}  // namespace shimmy::analyse
