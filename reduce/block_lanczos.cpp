#include "reduce/block_lanczos.h"

#include "io/dense.h"
#include "io/error.h"
#include "reduce/blas.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

namespace shimmy::reduce {
namespace {

/// Below this many rows the whole space is projected when the Lanczos basis reaches its
/// limit (a 3000 x 3000 dense generalised eigenproblem takes a few seconds).
constexpr Index k_dense_fallback = 3000;
constexpr Index k_dense_for_count = 10000;

/// Deterministic start block in [-0.5, 0.5): the raw output of mt19937_64 is specified by
/// the standard (its distributions are not), so every platform draws the same block.
Matrix start_block(Index n, Index p, std::uint64_t seed) {
  std::mt19937_64 engine(seed);
  Matrix x(n, p);
  for (Index k = 0; k < p; ++k) {
    for (Index i = 0; i < n; ++i) x(i, k) = static_cast<double>(engine() >> 11) * 0x1.0p-53 - 0.5;
  }
  return x;
}

/// Which Ritz values are wanted: indices into theta ordered by |theta| descending (the
/// eigenvalues nearest the shift first), and how many of them are needed.
struct Wanted {
  std::vector<Index> order;
  Index needed = 0;
};
Wanted wanted_pairs(const Vector& theta, double sigma, Index count, double max_eigenvalue) {
  Wanted w;
  w.order.resize(static_cast<std::size_t>(theta.size()));
  std::iota(w.order.begin(), w.order.end(), Index{0});
  std::stable_sort(w.order.begin(), w.order.end(),
                   [&](Index a, Index b) { return std::abs(theta[a]) > std::abs(theta[b]); });
  if (max_eigenvalue > 0.0) {
    Index below = 0;
    for (Index k : w.order) {
      if (sigma + 1.0 / theta[k] > max_eigenvalue) break;
      ++below;
    }
    w.needed = below + 1;  // and the first one beyond, to know the list is complete
  } else {
    w.needed = count;
  }
  return w;
}

BlockLanczosResult finish(const Vector& theta, const std::vector<Index>& chosen, double sigma, Matrix vectors) {
  // Ascending lambda.
  std::vector<Index> k(chosen.size());
  std::iota(k.begin(), k.end(), Index{0});
  auto lambda = [&](Index i) { return sigma + 1.0 / theta[chosen[static_cast<std::size_t>(i)]]; };
  std::stable_sort(k.begin(), k.end(), [&](Index a, Index b) { return lambda(a) < lambda(b); });
  BlockLanczosResult r;
  r.values.resize(static_cast<Index>(k.size()));
  r.vectors.resize(vectors.rows(), static_cast<Index>(k.size()));
  for (std::size_t i = 0; i < k.size(); ++i) {
    r.values[static_cast<Index>(i)] = lambda(k[i]);
    r.vectors.col(static_cast<Index>(i)) = vectors.col(k[i]);
  }
  return r;
}

/// Small operators: the whole space at once, M S M x = theta M x with S = (K - sigma M)^-1.
BlockLanczosResult dense(Index n, const std::function<Matrix(const Matrix&)>& solve,
                         const std::function<Matrix(const Matrix&)>& apply_m, Index count,
                         const BlockLanczosOptions& o) {
  const Matrix m = apply_m ? apply_m(Matrix::Identity(n, n)) : Matrix::Identity(n, n);
  Matrix msm = m * solve(m);
  msm = 0.5 * (msm + msm.transpose()).eval();
  const auto eig = dense::generalized_symmetric_eigen(msm, 0.5 * (m + m.transpose()));
  if (!eig) throw numerical_error("block Lanczos: the dense {} x {} eigenproblem failed", n, n);
  const Vector& theta = eig->values;
  Wanted w = wanted_pairs(theta, o.sigma, count, o.max_eigenvalue);
  w.needed = std::min<Index>(w.needed, n);
  if (o.max_eigenvalue > 0.0 && w.needed <= n) {
    // Everything up to the bound; the one beyond is not returned.
    Index below = 0;
    while (below < n && o.sigma + 1.0 / theta[w.order[static_cast<std::size_t>(below)]] <= o.max_eigenvalue) ++below;
    w.needed = below;
  }
  std::vector<Index> chosen(w.order.begin(), w.order.begin() + w.needed);
  Matrix vectors(n, w.needed);
  for (Index k = 0; k < w.needed; ++k) vectors.col(k) = eig->vectors.col(chosen[static_cast<std::size_t>(k)]);
  BlockLanczosResult r = finish(theta, chosen, o.sigma, std::move(vectors));
  r.block_solves = 1;
  r.basis_size = n;
  return r;
}

}  // namespace

namespace {
/// Solved whole (dense): small, or the count a large part of it or more than the basis
/// holds, but not beyond k_dense_for_count rows (a few n x n matrices, about 3 GB there):
/// 100,000 pairs asked of a part of 37,746 DOFs went dense and exhausted the memory.
bool solved_whole(Index n, Index count, Index p, Index limit) {
  return n <= 300 || (n <= k_dense_for_count && (n <= 4 * (count + p) || count + p > limit));
}
}  // namespace

Index block_lanczos_capacity(Index n, const BlockLanczosOptions& options) {
  if (n <= k_dense_for_count) return n;
  const Index p = std::min(std::max<Index>(options.block_size, 1), n);
  return std::min(options.max_basis, n - p) - p;
}

BlockLanczosResult block_lanczos(Index n, const std::function<Matrix(const Matrix&)>& solve,
                                 const std::function<Matrix(const Matrix&)>& apply_m, Index count,
                                 const BlockLanczosOptions& options) {
  const Index p = std::min(std::max<Index>(options.block_size, 1), n);
  if (count > n) throw numerical_error("block Lanczos: {} eigenpairs asked for, of an operator of {} rows", count, n);
  const Index limit = std::min(options.max_basis, n - p);
  if (solved_whole(n, count, p, limit)) return dense(n, solve, apply_m, count, options);
  if (count > block_lanczos_capacity(n, options))  // at once, not after filling the basis
    throw numerical_error("block Lanczos: {} eigenpairs asked for, more than a basis of {} vectors holds", count,
                          limit);

  const bool euclidean = !apply_m;
  std::vector<Matrix> q;   // M-orthonormal blocks Q_0 ... Q_j
  std::vector<Matrix> mq;  // M Q_i (none in the Euclidean inner product)
  auto b_image = [&](std::size_t i) -> const Matrix& { return euclidean ? q[i] : mq[i]; };
  Matrix h = Matrix::Zero(0, 0);  // V^T M A V, grown block by block
  std::uint64_t seed = 20261215;

  // M-orthogonalises w against every block (block classical Gram-Schmidt, twice), adding the
  // coefficients to column block `col` of h when col >= 0, then M-orthonormalises its
  // columns among themselves (modified Gram-Schmidt, twice) and returns R with w_in = Q R
  // beyond the basis. A column that vanishes (below 1e-12 of its norm on entry: it lay in
  // the basis) is replaced by a fresh random direction with a zero in R, which keeps the
  // Lanczos relation exact while the basis grows.
  //
  // Both products go to BLAS: c = B_i^T w is a tall-skinny product that Eigen's kernel,
  // made for squarer shapes, runs at a third of the memory bandwidth (290k DOFs: the
  // orthonormalisations of the whole Lanczos took 1.04 s with Eigen, 0.69 s with BLAS).
  auto against_basis = [&](Matrix& w, Index col) {
    const int rows = static_cast<int>(n);
    const int cols = static_cast<int>(w.cols());
    const int width = static_cast<int>(p);
    constexpr double one = 1.0, zero = 0.0, minus_one = -1.0;
    Matrix c(p, w.cols());
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t i = 0; i < q.size(); ++i) {
        dgemm_("T", "N", &width, &cols, &rows, &one, b_image(i).data(), &rows, w.data(), &rows, &zero, c.data(),
               &width);
        dgemm_("N", "N", &rows, &cols, &width, &minus_one, q[i].data(), &rows, c.data(), &width, &one, w.data(), &rows);
        if (col >= 0) h.block(static_cast<Index>(i) * p, col * p, p, p) += c;
      }
    }
  };
  auto orthonormalise = [&](Matrix& w, Matrix& mw, Index col) -> Matrix {
    const Vector entry_norm = w.colwise().norm().transpose();
    against_basis(w, col);
    mw = euclidean ? w : apply_m(w);
    Matrix r = Matrix::Zero(p, p);
    for (Index k = 0; k < p; ++k) {
      for (int pass = 0; pass < 2; ++pass) {
        for (Index l = 0; l < k; ++l) {
          const double c = mw.col(l).dot(w.col(k));
          w.col(k) -= c * w.col(l);
          mw.col(k) -= c * mw.col(l);
          r(l, k) += c;
        }
      }
      double norm = std::sqrt(std::max(w.col(k).dot(mw.col(k)), 0.0));
      if (!(norm > 0.0 && w.col(k).norm() > 1e-12 * entry_norm[k])) {
        // Vanished: a fresh direction, M-orthogonal to the basis and to this block.
        for (int attempt = 0; attempt < 3; ++attempt) {
          Matrix fresh = start_block(n, 1, seed++);
          const double fresh_norm = fresh.norm();
          against_basis(fresh, -1);
          Matrix mfresh = euclidean ? fresh : apply_m(fresh);
          for (int pass = 0; pass < 2; ++pass) {
            for (Index l = 0; l < k; ++l) {
              const double c = mw.col(l).dot(fresh.col(0));
              fresh.col(0) -= c * w.col(l);
              mfresh.col(0) -= c * mw.col(l);
            }
          }
          norm = std::sqrt(std::max(fresh.col(0).dot(mfresh.col(0)), 0.0));
          w.col(k) = fresh.col(0);
          mw.col(k) = mfresh.col(0);
          if (norm > 0.0 && fresh.norm() > 1e-8 * fresh_norm) break;
          norm = 0.0;
        }
        if (norm == 0.0) throw numerical_error("block Lanczos: no new direction at basis size {}", q.size() * p);
        w.col(k) /= norm;
        mw.col(k) /= norm;
        continue;  // r(k, k) = 0
      }
      w.col(k) /= norm;
      mw.col(k) /= norm;
      r(k, k) = norm;
    }
    return r;
  };

  BlockLanczosResult result;
  {
    Matrix w = start_block(n, p, seed++);
    Matrix mw;
    (void)orthonormalise(w, mw, -1);
    q.push_back(std::move(w));
    if (!euclidean) mq.push_back(std::move(mw));
  }
  for (Index j = 0;; ++j) {
    const Index m = (j + 1) * p;
    {
      Matrix grown = Matrix::Zero(m + p, m + p);
      grown.topLeftCorner(h.rows(), h.cols()) = h;
      h = std::move(grown);
    }
    Matrix w = solve(b_image(q.size() - 1));
    ++result.block_solves;
    Matrix mw;
    const Matrix r = orthonormalise(w, mw, j);
    h.block(m, j * p, p, p) = r;

    // Rayleigh-Ritz on the m-dimensional basis.
    Matrix hs = h.topLeftCorner(m, m);
    hs = 0.5 * (hs + hs.transpose()).eval();
    const auto eig = dense::symmetric_eigen(hs);
    if (!eig) throw numerical_error("block Lanczos: the {} x {} Rayleigh-Ritz eigenproblem failed", m, m);
    const Vector& theta = eig->values;
    const Wanted wanted = wanted_pairs(theta, options.sigma, count, options.max_eigenvalue);
    bool converged = wanted.needed <= m;
    for (Index k = 0; converged && k < wanted.needed; ++k) {
      const Index i = wanted.order[static_cast<std::size_t>(k)];
      const double residual = (r * eig->vectors.col(i).tail(p)).norm();
      converged = residual <= options.tolerance * std::abs(theta[i]);
    }
    q.push_back(std::move(w));
    if (!euclidean) mq.push_back(std::move(mw));
    if (converged) {
      // With a bound, the one beyond it was only needed to close the list.
      const Index keep = options.max_eigenvalue > 0.0 ? wanted.needed - 1 : wanted.needed;
      std::vector<Index> chosen(wanted.order.begin(), wanted.order.begin() + keep);
      Matrix s(m, keep);
      for (Index k = 0; k < keep; ++k) s.col(k) = eig->vectors.col(chosen[static_cast<std::size_t>(k)]);
      Matrix y = Matrix::Zero(n, keep);
      for (Index b = 0; b <= j; ++b) y.noalias() += q[static_cast<std::size_t>(b)] * s.middleRows(b * p, p);
      const Index solves = result.block_solves;
      result = finish(theta, chosen, options.sigma, std::move(y));
      result.block_solves = solves;
      result.basis_size = m;
      return result;
    }
    if (m + p > limit) {
      // The basis may not grow: a part of moderate size is solved whole instead.
      if (n <= k_dense_fallback) return dense(n, solve, apply_m, count, options);
      throw numerical_error("block Lanczos: {} eigenpairs not converged with a basis of {} vectors (limit {})",
                            wanted.needed, m, limit);
    }
  }
}

}  // namespace shimmy::reduce
