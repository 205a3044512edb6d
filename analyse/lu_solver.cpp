#include "analyse/lu_solver.h"

// GCC 12 reports a false -Wuse-after-free inside Eigen's aligned allocator when
// PartialPivLU temporaries are inlined here.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif

#include <Eigen/LU>
#include <Eigen/UmfPackSupport>

#include <algorithm>
#include <array>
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
  /// x with A x = b from the factors alone, without UMFPACK's steps of iterative refinement
  /// (two by default, each a product with A and an error estimate).
  [[nodiscard]] bool solve_unrefined(const Eigen::Matrix<Scalar, -1, 1>& b, Eigen::Matrix<Scalar, -1, 1>& x) const {
    auto control = this->m_control;
    control(UMFPACK_IRSTEP) = 0;
    return solve_system(UMFPACK_A, control.data(), b, x);
  }
  /// x with A^H x = b (UMFPACK_At: the conjugate transpose for complex A, the transpose for
  /// real A), from the factors of A.
  [[nodiscard]] bool solve_adjoint(const Eigen::Matrix<Scalar, -1, 1>& b, Eigen::Matrix<Scalar, -1, 1>& x) const {
    return solve_system(UMFPACK_At, this->m_control.data(), b, x);
  }

 private:
  /// UMFPACK's solve of system `sys` (UMFPACK_A, UMFPACK_At) with these controls.
  bool solve_system(int sys, const double* control, const Eigen::Matrix<Scalar, -1, 1>& b,
                    Eigen::Matrix<Scalar, -1, 1>& x) const {
    x.resize(b.size());
    const int status = Eigen::umfpack_solve(sys, this->mp_matrix.outerIndexPtr(), this->mp_matrix.innerIndexPtr(),
                                            this->mp_matrix.valuePtr(), x.data(), b.data(), this->m_numeric, control,
                                            this->m_umfpackInfo.data());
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
    constexpr int panel = 16;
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

/// Dense complex LU that eliminates a diagonal block first: the unknowns whose diagonal
/// entry couples them to no other unknown of the block (A(i, j) = A(j, i) = 0 within it)
/// and is at least an eighth of its row's largest entry (which bounds the growth of the
/// Schur complement by 8 per pivot, as threshold pivoting does). On the pencil F_u - i w B
/// of a mechanical model these are the positions: their rows q' = G(q) v hold -i w on the
/// diagonal and the kinematic map G beside it. Eliminated, they leave the dynamic stiffness
/// of the velocities with the constraints (124 of the nose gear's 207 unknowns), whose LU
/// takes a quarter of the flops of the whole matrix's. Without such unknowns (F_u itself,
/// whose position rows have no diagonal) it is ComplexDenseLu on the whole matrix.
class EliminatingComplexLu {
 public:
  using Mat = Eigen::MatrixXcd;
  using Vec = Eigen::VectorXcd;
  /// Factors Dr A Dc for the diagonal scales Dr = diag(rs), Dc = diag(cs) (powers of two:
  /// the scaled entries are exact), taking the scaled entries from A as it needs them.
  /// A is read by columns only, as it is stored, and once for the choice of the unknowns:
  /// read by rows, each entry of the nose gear's 207 x 207 pencil was a cache line of its
  /// own, and together with a scaled copy of the whole matrix the passes took longer than
  /// the LU of the rest.
  void compute(const Mat& a, const Vector& rs, const Vector& cs) {
    const int n = static_cast<int>(a.rows());
    q_.clear();
    r_.clear();
    d_.resize(0);
    auto score = [](const Complex& z) { return std::abs(z.real()) + std::abs(z.imag()); };
    // Each row's largest off-diagonal entry of Dr A Dc is rs[i] max_k score(A(i, k)) cs[k]
    // (the scales are powers of two: the same numbers as on the scaled matrix), in one pass
    // down the columns without branches.
    std::vector<double> row_max(static_cast<std::size_t>(n), 0.0);
    for (int k = 0; k < n; ++k) {
      const Complex* col = a.col(k).data();
      const double ck = cs[k];
      double* m = row_max.data();
      for (int i = 0; i < k; ++i) m[i] = std::max(m[i], score(col[i]) * ck);
      for (int i = k + 1; i < n; ++i) m[i] = std::max(m[i], score(col[i]) * ck);
    }
    // Unknown i is taken when its diagonal dominates its row and it couples to none taken
    // before it: A(i, j) = 0 (i is not among the rows of a taken column j, which `coupled`
    // marks) and A(j, i) = 0 (no taken row j in column i).
    std::vector<char> coupled(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const Complex* col = a.col(i).data();
      const double aii = score(col[i]) * (rs[i] * cs[i]);
      bool diagonal = aii > 0.0 && aii >= k_dominance * (rs[i] * row_max[ui]) && !coupled[ui];
      for (std::size_t t = 0; diagonal && t < q_.size(); ++t)
        if (col[q_[t]] != Complex(0.0)) diagonal = false;
      if (!diagonal) {
        r_.push_back(i);
        continue;
      }
      q_.push_back(i);
      char* mark = coupled.data();
      for (int r = 0; r < n; ++r) mark[r] |= static_cast<char>(col[r] != Complex(0.0));
    }
    const int nq = static_cast<int>(q_.size()), nr = static_cast<int>(r_.size());
    if (nq == 0) {
      // Each entry scaled as every other entry of this class is, a (rs cs): the complex
      // diagonal products would round twice and touch the signs of zeros.
      Mat scaled(n, n);
      for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i) scaled(i, k) = a(i, k) * (rs[i] * cs[k]);
      inner_.compute(std::move(scaled));
      return;
    }
    // The sign of the permutation to the order [Q, R]: one transposition per pair out of order.
    int inversions = 0;
    for (int qi : q_)
      for (int ri : r_)
        if (ri < qi) ++inversions;
    order_sign_ = inversions % 2 == 0 ? 1 : -1;
    d_.resize(nq);
    l_.resize(nr, nq);       // A_RQ D^-1
    u_ = Mat::Zero(nq, nr);  // D^-1 A_QR: a few nonzeros per kinematic row
    Vec inv(nq);
    for (int k = 0; k < nq; ++k) {
      const int qk = q_[static_cast<std::size_t>(k)];
      d_[k] = a(qk, qk) * (rs[qk] * cs[qk]);
      inv[k] = 1.0 / d_[k];
      const Complex* col = a.col(qk).data();
      for (int r = 0; r < nr; ++r) {
        const int ri = r_[static_cast<std::size_t>(r)];
        l_(r, k) = col[ri] * (rs[ri] * cs[qk]) * inv[k];
      }
    }
    // S = A_RR - A_RQ D^-1 A_QR, column by column over the nonzeros of A_QR (in the order
    // of Q within each column).
    Mat s(nr, nr);
    for (int c = 0; c < nr; ++c) {
      const int rc = r_[static_cast<std::size_t>(c)];
      const Complex* col = a.col(rc).data();
      for (int r = 0; r < nr; ++r) {
        const int ri = r_[static_cast<std::size_t>(r)];
        s(r, c) = col[ri] * (rs[ri] * cs[rc]);
      }
      for (int k = 0; k < nq; ++k) {
        const int qk = q_[static_cast<std::size_t>(k)];
        if (col[qk] == Complex(0.0)) continue;
        const Complex aqc = col[qk] * (rs[qk] * cs[rc]);
        u_(k, c) = aqc * inv[k];
        s.col(c) -= l_.col(k) * aqc;
      }
    }
    inner_.compute(std::move(s));
  }
  /// A x = b: x_R from S x_R = b_R - A_RQ D^-1 b_Q, then x_Q = D^-1 b_Q - D^-1 A_QR x_R.
  template <typename B>
  [[nodiscard]] B solve(B b) const {
    if (q_.empty()) return inner_.solve(std::move(b));
    const int nq = static_cast<int>(q_.size()), nr = static_cast<int>(r_.size());
    B bq(nq, b.cols()), br(nr, b.cols());
    for (int k = 0; k < nq; ++k) bq.row(k) = b.row(q_[k]);
    for (int r = 0; r < nr; ++r) br.row(r) = b.row(r_[r]);
    br.noalias() -= l_ * bq;
    const B xr = inner_.solve(std::move(br));
    B xq = d_.cwiseInverse().asDiagonal() * bq;
    xq.noalias() -= u_ * xr;
    for (int k = 0; k < nq; ++k) b.row(q_[k]) = xq.row(k);
    for (int r = 0; r < nr; ++r) b.row(r_[r]) = xr.row(r);
    return b;
  }
  /// A^H y = b: y_R from S^H y_R = b_R - (D^-1 A_QR)^H b_Q, then y_Q = D^-H b_Q - (A_RQ D^-1)^H y_R.
  [[nodiscard]] Vec solve_adjoint(Vec b) const {
    if (q_.empty()) return inner_.solve_adjoint(std::move(b));
    const int nq = static_cast<int>(q_.size()), nr = static_cast<int>(r_.size());
    Vec bq(nq), br(nr);
    for (int k = 0; k < nq; ++k) bq[k] = b[q_[k]];
    for (int r = 0; r < nr; ++r) br[r] = b[r_[r]];
    br.noalias() -= u_.adjoint() * bq;
    const Vec yr = inner_.solve_adjoint(std::move(br));
    Vec yq = d_.conjugate().cwiseInverse().asDiagonal() * bq;
    yq.noalias() -= l_.adjoint() * yr;
    for (int k = 0; k < nq; ++k) b[q_[k]] = yq[k];
    for (int r = 0; r < nr; ++r) b[r_[r]] = yr[r];
    return b;
  }
  /// The pivots: the eliminated diagonal, then U's diagonal of the rest.
  [[nodiscard]] Vec pivots() const {
    Vec p(d_.size() + inner_.matrixLU().rows());
    p.head(d_.size()) = d_;
    p.tail(inner_.matrixLU().rows()) = inner_.matrixLU().diagonal();
    return p;
  }
  [[nodiscard]] int permutation_sign() const { return inner_.permutation_sign() * (q_.empty() ? 1 : order_sign_); }
  [[nodiscard]] int eliminated() const { return static_cast<int>(q_.size()); }

 private:
  static constexpr double k_dominance = 0.125;
  std::vector<int> q_, r_;  // the eliminated unknowns, the rest
  Vec d_;                   // A's diagonal on Q
  Mat l_, u_;               // A_RQ D^-1 and D^-1 A_QR
  ComplexDenseLu inner_;    // of the Schur complement on R
  int order_sign_ = 1;
};

/// Dense real LU that takes the singleton rows out first. A row with one nonzero entry
/// fixes its unknown outright (x_j = b_i / a_ij), and removing the row and the unknown
/// leaves the other entries as they are: no arithmetic, no growth, whatever the entry's
/// size. On F_u of a mechanical model, and on the augmented Jacobians built on it, these
/// are the kinematic rows q' = v of the translations and the modal coordinates (67 of the
/// nose gear's 206), and partial pivoting on the rest takes (1 - 67/206)^3 = 0.31 of the
/// whole matrix's flops. Of several singletons in one column (a singular matrix) only the
/// first is taken: the rest stay for the LU, whose zero pivot then shows it.
///   [D 0; X S] = P_r A P_c^T   (rows: singletons, rest; columns: theirs, rest).
class EliminatingRealLu {
 public:
  using Mat = Eigen::MatrixXd;
  using Vec = Eigen::VectorXd;
  /// Factors Dr A Dc for the diagonal scales Dr = diag(rs), Dc = diag(cs) (powers of two:
  /// the scaled entries are exact), taking the scaled entries from A as it needs them.
  void compute(const Mat& a, const Vector& rs, const Vector& cs) {
    const int n = static_cast<int>(a.rows());
    auto scaled = [&](int i, int k) { return a(i, k) * (rs[i] * cs[k]); };
    // Each row's nonzeros and the last column holding one, down the columns without
    // branches (a branch per entry of a matrix half full mispredicts half the time).
    std::vector<int> count(static_cast<std::size_t>(n), 0), where(static_cast<std::size_t>(n), -1);
    for (int k = 0; k < n; ++k) {
      const double* col = a.col(k).data();
      int* cnt = count.data();
      int* at = where.data();
      for (int i = 0; i < n; ++i) {
        const bool nonzero = col[i] != 0.0;
        cnt[i] += static_cast<int>(nonzero);
        at[i] = nonzero ? k : at[i];
      }
    }
    std::vector<char> taken_row(static_cast<std::size_t>(n), 0), taken_col(static_cast<std::size_t>(n), 0);
    srows_.clear();
    scols_.clear();
    for (int i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (count[ui] != 1 || taken_col[static_cast<std::size_t>(where[ui])]) continue;
      srows_.push_back(i);
      scols_.push_back(where[ui]);
      taken_row[ui] = 1;
      taken_col[static_cast<std::size_t>(where[ui])] = 1;
    }
    if (srows_.empty()) {
      rrows_.clear();
      rcols_.clear();
      d_.resize(0);
      x_.resize(0, 0);
      order_sign_ = 1;
      Mat whole(n, n);
      for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i) whole(i, k) = scaled(i, k);
      inner_.compute(whole);
      return;
    }
    rrows_.clear();
    rcols_.clear();
    for (int i = 0; i < n; ++i) {
      if (!taken_row[static_cast<std::size_t>(i)]) rrows_.push_back(i);
      if (!taken_col[static_cast<std::size_t>(i)]) rcols_.push_back(i);
    }
    order_sign_ = order_sign(srows_, rrows_) * order_sign(scols_, rcols_);
    const int ns = static_cast<int>(srows_.size()), nr = n - ns;
    d_.resize(ns);
    for (int k = 0; k < ns; ++k)
      d_[k] = scaled(srows_[static_cast<std::size_t>(k)], scols_[static_cast<std::size_t>(k)]);
    x_.resize(nr, ns);
    for (int k = 0; k < ns; ++k)
      for (int r = 0; r < nr; ++r)
        x_(r, k) = scaled(rrows_[static_cast<std::size_t>(r)], scols_[static_cast<std::size_t>(k)]);
    Mat s(nr, nr);
    for (int c = 0; c < nr; ++c)
      for (int r = 0; r < nr; ++r)
        s(r, c) = scaled(rrows_[static_cast<std::size_t>(r)], rcols_[static_cast<std::size_t>(c)]);
    inner_.compute(std::move(s));
  }
  /// A x = b: x_s = D^-1 b_s, then S x_r = b_r - X x_s.
  template <typename B>
  [[nodiscard]] B solve(const B& b) const {
    if (srows_.empty()) return inner_.solve(b);
    const int ns = static_cast<int>(srows_.size()), nr = static_cast<int>(rrows_.size());
    B xs(ns, b.cols()), br(nr, b.cols());
    for (int k = 0; k < ns; ++k) xs.row(k) = b.row(srows_[static_cast<std::size_t>(k)]) / d_[k];
    for (int r = 0; r < nr; ++r) br.row(r) = b.row(rrows_[static_cast<std::size_t>(r)]);
    if (nr > 0) br.noalias() -= x_ * xs;
    B x(b.rows(), b.cols());
    for (int k = 0; k < ns; ++k) x.row(scols_[static_cast<std::size_t>(k)]) = xs.row(k);
    if (nr > 0) {
      const B xr = inner_.solve(br);
      for (int r = 0; r < nr; ++r) x.row(rcols_[static_cast<std::size_t>(r)]) = xr.row(r);
    }
    return x;
  }
  /// A^T y = c: S^T y_r = c_r, then y_s = D^-1 (c_s - X^T y_r).
  [[nodiscard]] Vec solve_adjoint(const Vec& c) const {
    Vec y;
    if (srows_.empty()) {
      y = inner_.transpose().solve(c);  // assigned, not nested: Eigen evaluates transposed solves by assignment
      return y;
    }
    const int ns = static_cast<int>(srows_.size()), nr = static_cast<int>(rrows_.size());
    Vec cr(nr), ys(ns);
    for (int r = 0; r < nr; ++r) cr[r] = c[rcols_[static_cast<std::size_t>(r)]];
    for (int k = 0; k < ns; ++k) ys[k] = c[scols_[static_cast<std::size_t>(k)]];
    y.resize(c.size());
    if (nr > 0) {
      Vec yr;
      yr = inner_.transpose().solve(cr);
      ys.noalias() -= x_.transpose() * yr;
      for (int r = 0; r < nr; ++r) y[rrows_[static_cast<std::size_t>(r)]] = yr[r];
    }
    for (int k = 0; k < ns; ++k) y[srows_[static_cast<std::size_t>(k)]] = ys[k] / d_[k];
    return y;
  }
  /// The pivots: the singletons, then U's diagonal of the rest.
  [[nodiscard]] Vec pivots() const {
    const Eigen::Index nr = static_cast<Eigen::Index>(srows_.empty() ? inner_.rows() : rrows_.size());
    Vec p(d_.size() + nr);
    p.head(d_.size()) = d_;
    if (nr > 0) p.tail(nr) = inner_.matrixLU().diagonal();
    return p;
  }
  [[nodiscard]] int permutation_sign() const {
    const Eigen::Index nr = static_cast<Eigen::Index>(srows_.empty() ? inner_.rows() : rrows_.size());
    return (nr > 0 ? static_cast<int>(inner_.permutationP().determinant()) : 1) * order_sign_;
  }
  [[nodiscard]] int eliminated() const { return static_cast<int>(srows_.size()); }

 private:
  /// The sign of the permutation that puts `first` (in its order) before `rest`.
  static int order_sign(const std::vector<int>& first, const std::vector<int>& rest) {
    long inversions = 0;
    for (std::size_t a = 0; a < first.size(); ++a)
      for (std::size_t b = a + 1; b < first.size(); ++b)
        if (first[b] < first[a]) ++inversions;
    // rest is ascending; each of its entries below an entry of first is one inversion.
    for (const int f : first) inversions += std::lower_bound(rest.begin(), rest.end(), f) - rest.begin();
    return inversions % 2 == 0 ? 1 : -1;
  }
  std::vector<int> srows_, scols_, rrows_, rcols_;  // singleton rows and their columns; the rest
  Vec d_;                                           // A(srows_[k], scols_[k])
  Mat x_;                                           // A(rest rows, singleton columns)
  Eigen::PartialPivLU<Mat> inner_;                  // of S = A(rest rows, rest columns)
  int order_sign_ = 1;
};

template <typename Scalar>
using DenseFactors = std::conditional_t<std::is_same_v<Scalar, Complex>, EliminatingComplexLu, EliminatingRealLu>;

template <typename Scalar>
struct LuSolver<Scalar>::Impl {
  bool sparse = false;
  // Dense: the factors of Dr A Dc (rows, then columns equilibrated to unit largest entry in
  // powers of two), so that the singularity test compares pivots of like size on models
  // whose rows span many orders of magnitude.
  DenseFactors<Scalar> dense;
  // A itself, for a step of iterative refinement: Dr A Dc y = Dr (A (Dc y)) to the last
  // bit, the scales being powers of two, without a scaled copy of A.
  Mat matrix_dense;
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
    for (typename Sparse::InnerIterator it(a, k); it; ++it) d(it.row(), k) = it.value();
  impl_->dense.compute(d, impl_->row_scale, impl_->col_scale);
  impl_->matrix_dense = std::move(d);
  return pivot_ratio() > 1e-15;
}

template <typename Scalar>
bool LuSolver<Scalar>::factor_dense(Mat a) {
  assert(a.rows() == a.cols());
  rows_ = static_cast<int>(a.rows());
  impl_->sparse = false;
  // The same equilibration as from sparse entries, over the whole matrix (its zeros add
  // nothing to the maxima).
  impl_->row_scale.resize(rows_);
  impl_->col_scale.resize(rows_);
  Vector row_max = Vector::Zero(rows_);
  for (int k = 0; k < rows_; ++k)
    for (int i = 0; i < rows_; ++i) row_max[i] = std::max(row_max[i], magnitude(a(i, k)));
  for (int i = 0; i < rows_; ++i) impl_->row_scale[i] = detail::inverse_power_of_two(row_max[i]);
  for (int k = 0; k < rows_; ++k) {
    // The maximum in eight lanes, which the compiler vectorises (a running maximum of one
    // value it cannot: max is not associative for it, NaN aside); the same value.
    constexpr int lanes = 8;
    std::array<double, lanes> lane{};
    const Scalar* col = a.col(k).data();
    const double* rs = impl_->row_scale.data();
    const int whole = rows_ / lanes * lanes;
    for (int i = 0; i < whole; i += lanes)
      for (int l = 0; l < lanes; ++l) lane[l] = std::max(lane[l], magnitude(col[i + l]) * rs[i + l]);
    double col_max = *std::max_element(lane.begin(), lane.end());
    for (int i = whole; i < rows_; ++i) col_max = std::max(col_max, magnitude(col[i]) * rs[i]);
    impl_->col_scale[k] = detail::inverse_power_of_two(col_max);
  }
  impl_->dense.compute(a, impl_->row_scale, impl_->col_scale);
  impl_->matrix_dense = std::move(a);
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
  y += impl_->dense.solve(Vec(r.cwiseProduct(b - impl_->matrix_dense * c.cwiseProduct(y))));
  return c.cwiseProduct(y);
}

template <typename Scalar>
typename LuSolver<Scalar>::Vec LuSolver<Scalar>::solve_unrefined(const Vec& b) const {
  if (impl_->sparse) {
    Vec x;
    if (!impl_->umf.solve_unrefined(b, x)) x.setConstant(b.size(), Scalar(std::numeric_limits<double>::quiet_NaN()));
    return x;
  }
  const auto r = impl_->row_scale.template cast<Scalar>();
  const auto c = impl_->col_scale.template cast<Scalar>();
  return c.cwiseProduct(Vec(impl_->dense.solve(Vec(r.cwiseProduct(b)))));
}

template <typename Scalar>
typename LuSolver<Scalar>::Mat LuSolver<Scalar>::solve(const Mat& b) const {
  if (impl_->sparse) return impl_->umf.solve(b);
  const auto r = impl_->row_scale.template cast<Scalar>();
  const auto c = impl_->col_scale.template cast<Scalar>();
  const Mat rb = r.asDiagonal() * b;
  Mat y = impl_->dense.solve(rb);
  y += impl_->dense.solve(Mat(r.asDiagonal() * (b - impl_->matrix_dense * (c.asDiagonal() * y))));  // as for one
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
  auto adjoint_solve = [&](const Vec& rhs) { return impl_->dense.solve_adjoint(rhs); };
  Vec y = adjoint_solve(cb);
  y += adjoint_solve(Vec(c.cwiseProduct(b - impl_->matrix_dense.adjoint() * r.cwiseProduct(y))));  // as for solve
  return r.cwiseProduct(y);
}

template <typename Scalar>
std::pair<int, double> LuSolver<Scalar>::sign_log_determinant() const {
  if (impl_->sparse) return impl_->umf.sign_log_determinant();
  const auto pivots = impl_->dense.pivots();
  // The permutation's sign times the product of the pivots.
  int sign = impl_->dense.permutation_sign();
  double log_det = 0.0;
  for (int i = 0; i < pivots.size(); ++i) {
    const Scalar d = pivots[i];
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
  const auto pivots = impl_->dense.pivots();
  if (pivots.size() == 0) return 1.0;
  const auto d = pivots.cwiseAbs();
  const double mx = d.maxCoeff();
  return mx == 0.0 ? 0.0 : d.minCoeff() / mx;
}

template <typename Scalar>
int LuSolver<Scalar>::eliminated() const {
  return impl_->sparse ? 0 : impl_->dense.eliminated();
}

template class LuSolver<double>;
template class LuSolver<Complex>;

}  // namespace shimmy::analyse
