#include "analyse/linear_algebra.h"

// GCC 12 reports a false -Wuse-after-free inside Eigen's aligned allocator when
// EigenSolver and PartialPivLU temporaries are inlined here.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif

#include "analyse/deflation.h"
#include "io/error.h"

#include <Spectra/GenEigsRealShiftSolver.h>
#include "io/dense.h"

#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <numeric>

namespace shimmy::analyse {

namespace {

/// y = (J - sigma B)^{-1} B x for Spectra's real shift-invert driver.
class PencilShiftInvert {
 public:
  using Scalar = double;
  PencilShiftInvert(const SparseMatrix& j, const SparseMatrix& b) : j_(j), b_(b) {}
  [[nodiscard]] Eigen::Index rows() const { return j_.rows(); }
  [[nodiscard]] Eigen::Index cols() const { return j_.cols(); }
  void set_shift(double sigma) {
    SparseMatrix a = j_ - sigma * b_;
    a.makeCompressed();
    if (!lu_.factor(a, true))
      throw Singular(fmt::format("stability: J - {} B is singular; choose another eigenvalue shift", sigma),
                     "J - sigma B");
  }
  void perform_op(const double* x, double* y) const {
    const Eigen::Map<const Vector> xin(x, j_.rows());
    Eigen::Map<Vector>(y, j_.rows()) = lu_.solve(Vector(b_ * xin));
  }

 private:
  const SparseMatrix& j_;
  const SparseMatrix& b_;
  LuSolver<double> lu_;
};

bool is_complex(Complex l) { return std::abs(l.imag()) > 1e-10 * std::max(1.0, std::abs(l)); }

void finish(Spectrum& s, double neutral_tolerance) {
  std::vector<int> order(s.values.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (s.values[a].real() != s.values[b].real()) return s.values[a].real() > s.values[b].real();
    return s.values[a].imag() > s.values[b].imag();
  });
  CVector v(order.size());
  CMatrix vec(s.vectors.rows(), s.vectors.cols() > 0 ? Eigen::Index(order.size()) : 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    v[k] = s.values[order[k]];
    if (vec.cols() > 0) vec.col(k) = s.vectors.col(order[k]);
  }
  s.values = v;
  s.vectors = vec;
  double rho = 0.0;
  for (const Complex& l : s.values) rho = std::max(rho, std::abs(l));
  s.neutral_band = neutral_tolerance * 1e-4 * rho;
  s.neutral = 0;
  for (const Complex& l : s.values) s.neutral += is_neutral(s, l, neutral_tolerance) ? 1 : 0;
  s.unstable = s.unstable_complex = 0;
  for (const Complex& l : s.values) {
    if (l.real() <= 0.0 || is_neutral(s, l, neutral_tolerance)) continue;
    ++s.unstable;
    if (is_complex(l)) ++s.unstable_complex;
  }
}

Spectrum dense_spectrum(const SparseMatrix& j, const SparseMatrix& b, bool identity_mass, int finite_count,
                        const EigenOptions& options) {
  Spectrum s;
  if (identity_mass) {
    auto es = dense::eigen(Matrix(j), options.vectors);
    if (!es) throw numerical_error("stability: the dense eigenvalue solver failed");
    s.values = std::move(es->values);
    if (options.vectors) s.vectors = std::move(es->vectors);
    finish(s, options.neutral_tolerance);
    return s;
  }
  // A constrained model in Hessenberg form: deflate the infinite eigenvalues exactly.
  if (auto d = deflate_hessenberg(Matrix(j), Matrix(b), options.vectors);
      d && (finite_count < 0 || d->values.size() == finite_count)) {
    s.values = std::move(d->values);
    s.vectors = std::move(d->vectors);
    finish(s, options.neutral_tolerance);
    return s;
  }
  // Equilibrate the pencil first (rows, then columns of [J B] to unit largest entry, in
  // powers of two, twice): the eigenvalues do not change, the eigenvectors are Dc x, and
  // the singularity test below then means what it says on a model whose rows span
  // 1e-4 rad to 1e5 N.
  const int n = static_cast<int>(j.rows());
  Matrix jd(j), bd(b);
  Vector dc = Vector::Ones(n);
  for (int sweep = 0; sweep < 2; ++sweep) {
    for (int i = 0; i < n; ++i) {
      const double f =
          detail::inverse_power_of_two(std::max(jd.row(i).cwiseAbs().maxCoeff(), bd.row(i).cwiseAbs().maxCoeff()));
      jd.row(i) *= f;
      bd.row(i) *= f;
    }
    for (int k = 0; k < n; ++k) {
      const double f =
          detail::inverse_power_of_two(std::max(jd.col(k).cwiseAbs().maxCoeff(), bd.col(k).cwiseAbs().maxCoeff()));
      jd.col(k) *= f;
      bd.col(k) *= f;
      dc[k] *= f;
    }
  }
  // Shift-invert: C = (J - sigma B)^{-1} B has nu = 1/(lambda - sigma); infinite
  // eigenvalues of the pencil map to nu = 0 and are discarded. When J - sigma B is
  // singular (a zero eigenvalue at the shift), move the shift by small, growing amounts.
  double sigma = options.shift;
  Eigen::PartialPivLU<Matrix> lu;
  for (int attempt = 0; attempt < 5; ++attempt) {
    lu.compute(jd - sigma * bd);
    const auto d = lu.matrixLU().diagonal().cwiseAbs();
    if (d.minCoeff() > 1e-13 * d.maxCoeff()) break;
    sigma = options.shift + 0.1234567 * std::pow(10.0, attempt) * (attempt % 2 == 0 ? -1.0 : 1.0);
  }
  const Matrix c = lu.solve(bd);
  const auto es = dense::eigen(c, options.vectors);
  if (!es) throw numerical_error("stability: the dense eigenvalue solver failed");
  const CVector& nu = es->values;
  std::vector<int> keep(nu.size());
  std::iota(keep.begin(), keep.end(), 0);
  std::sort(keep.begin(), keep.end(), [&](int a, int b2) { return std::abs(nu[a]) > std::abs(nu[b2]); });
  const double numax = nu.size() ? std::abs(nu[keep[0]]) : 0.0;
  int count = 0;
  if (finite_count >= 0) {
    count = std::min<int>(finite_count, nu.size());
  } else {
    while (count < nu.size() && std::abs(nu[keep[count]]) > options.infinite_tolerance * numax) ++count;
  }
  s.values.resize(count);
  if (options.vectors) s.vectors.resize(j.rows(), count);
  for (int k = 0; k < count; ++k) {
    s.values[k] = sigma + 1.0 / nu[keep[k]];
    if (options.vectors) s.vectors.col(k) = dc.cast<Complex>().cwiseProduct(es->vectors.col(keep[k]));
  }
  finish(s, options.neutral_tolerance);
  return s;
}

Spectrum sparse_spectrum(const SparseMatrix& j, const SparseMatrix& b, int finite_count, const EigenOptions& options) {
  const int n = static_cast<int>(j.rows());
  PencilShiftInvert op(j, b);
  // Never ask for more eigenvalues than the pencil has finite ones: the rest would be the
  // round-off images of its infinite eigenvalues, with real parts of either sign.
  const int most = finite_count >= 0 ? std::min(n - 2, finite_count - 2) : n - 2;
  int nev = std::min(options.sparse_count, most);
  for (;;) {
    const int ncv = std::min(n, std::max(2 * nev + 1, nev + 20));
    Spectra::GenEigsRealShiftSolver<PencilShiftInvert> solver(op, nev, ncv, options.shift);
    // Deterministic start vector so that runs repeat.
    Vector start(n);
    for (int i = 0; i < n; ++i) start[i] = 1.0 + 0.5 * std::sin(0.7 * i + 0.3);
    solver.init(start.data());
    solver.compute(Spectra::SortRule::LargestMagn, 2000, 1e-12);
    if (solver.info() != Spectra::CompInfo::Successful)
      throw numerical_error("stability: shift-invert Arnoldi did not converge for {} eigenvalues near {}", nev,
                            options.shift);
    Spectrum s;
    s.values = solver.eigenvalues();
    if (options.vectors) s.vectors = solver.eigenvectors();
    s.complete = false;
    // Keep whole conjugate pairs: the disk's edge may cut a pair, and half a pair would
    // change the unstable count by one.
    {
      std::vector<int> keep;
      for (int k = 0; k < s.values.size(); ++k) {
        const Complex l = s.values[k];
        const bool real = std::abs(l.imag()) <= 1e-10 * std::max(1.0, std::abs(l));
        bool paired = real;
        for (int m = 0; m < s.values.size() && !paired; ++m)
          paired = m != k && std::abs(s.values[m] - std::conj(l)) <= 1e-8 * std::max(1.0, std::abs(l));
        if (paired) keep.push_back(k);
      }
      CVector v(keep.size());
      CMatrix vec(options.vectors ? n : 0, options.vectors ? Eigen::Index(keep.size()) : 0);
      for (std::size_t k = 0; k < keep.size(); ++k) {
        v[k] = s.values[keep[k]];
        if (options.vectors) vec.col(k) = s.vectors.col(keep[k]);
      }
      s.values = v;
      s.vectors = vec;
    }
    for (const Complex& l : s.values) s.radius = std::max(s.radius, std::abs(l - options.shift));
    finish(s, options.neutral_tolerance);
    // Grow the set until it contains stable eigenvalues: then every unstable one lies
    // inside the disk, unless it is farther from the shift than all computed ones.
    if (s.unstable < static_cast<int>(s.values.size()) - 2 || nev >= most) return s;
    nev = std::min(most, 2 * nev);
  }
}

}  // namespace

bool is_neutral(const Spectrum& s, Complex lambda, double neutral_tolerance) {
  return std::abs(lambda.real()) <= std::max(neutral_tolerance * std::abs(lambda), s.neutral_band);
}

CMatrix dense_pencil(const SparseMatrix& j, const SparseMatrix& b, Complex s, int size) {
  CMatrix m = CMatrix::Zero(size, size);
  for (int k = 0; k < j.outerSize(); ++k) {
    for (SparseMatrix::InnerIterator it(j, k); it; ++it) m(it.row(), k) = it.value();
    for (SparseMatrix::InnerIterator it(b, k); it; ++it) m(it.row(), k) -= s * it.value();
  }
  return m;
}

CVector pencil_eigenvector(const SparseMatrix& j, const SparseMatrix& b, Complex lambda, bool sparse) {
  const int n = static_cast<int>(j.rows());
  if (n == 0 || !std::isfinite(lambda.real()) || !std::isfinite(lambda.imag())) return CVector();
  using CSparse = LuSolver<Complex>::Sparse;
  const Complex sigma = lambda + 1e-8 * std::max(std::abs(lambda), 1.0);
  LuSolver<Complex> lu;
  const bool regular = sparse ? lu.factor(CSparse(j.cast<Complex>() - sigma * b.cast<Complex>()), true)
                              : lu.factor_dense(dense_pencil(j, b, sigma, n));
  if (!regular) return CVector();
  const CSparse bc = b.cast<Complex>();
  CVector z(n);
  for (int i = 0; i < n; ++i) z[i] = Complex(1.0 + 0.1 * (i % 7), 0.5 - 0.05 * (i % 11));
  for (int step = 0; step < 2; ++step) {
    z = lu.solve(CVector(bc * z));
    const double size = z.norm();
    if (!(size > 0.0) || !std::isfinite(size)) return CVector();
    z /= size;
  }
  // J z - lambda B z row by row: within 1e-6 of the size of its terms,
  // (|J| |z| + |lambda| |B| |z|)_i, or within 1e-12 of the row's size times the vector's
  // (a row whose entries of z all vanish has terms of round-off only).
  const CVector residual = j.cast<Complex>() * z - lambda * (bc * z);
  const SparseMatrix ja = j.cwiseAbs(), ba = b.cwiseAbs();
  const Vector za = z.cwiseAbs(), ones = Vector::Ones(n);
  const Vector terms = ja * za + std::abs(lambda) * (ba * za);
  const Vector rows = ja * ones + std::abs(lambda) * (ba * ones);
  const double worst =
      (residual.cwiseAbs().array() / (terms.array() + 1e-6 * za.maxCoeff() * rows.array() + 1e-300)).maxCoeff();
  return worst <= 1e-6 ? z : CVector();
}

Spectrum pencil_spectrum(const SparseMatrix& j, const SparseMatrix& b, bool identity_mass, int finite_count,
                         const EigenOptions& options) {
  const bool sparse = options.method == EigenMethod::sparse ||
                      (options.method == EigenMethod::automatic && j.rows() > options.dense_limit);
  // A partial spectrum pays only when it is a small part of the finite one.
  const int finite = finite_count >= 0 ? finite_count : static_cast<int>(j.rows());
  if (sparse && finite > options.sparse_count + 4) return sparse_spectrum(j, b, finite_count, options);
  return dense_spectrum(j, b, identity_mass, finite_count, options);
}

}  // namespace shimmy::analyse
