#include "analyse/deflation.h"

#include "io/dense.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace shimmy::analyse {
namespace {

Matrix take(const Matrix& m, const std::vector<int>& rows, const std::vector<int>& cols) {
  Matrix out(rows.size(), cols.size());
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t k = 0; k < cols.size(); ++k) out(i, k) = m(rows[i], cols[k]);
  return out;
}

/// Numerical rank from singular values, relative to the largest.
int rank_of(const Vector& sigma, double rtol) {
  if (sigma.size() == 0 || sigma[0] == 0.0) return 0;
  int r = 0;
  while (r < sigma.size() && sigma[r] > rtol * sigma[0]) ++r;
  return r;
}

/// Balances a square matrix by a diagonal similarity in powers of two (Parlett-Reinsch),
/// so that its eigenvalues are computed to round-off relative to their own size rather
/// than to the largest stiffness over the smallest mass. Returns the scaling d (A <- D^-1 A D).
Vector balance(Matrix& a) {
  const int n = static_cast<int>(a.rows());
  Vector d = Vector::Ones(n);
  for (int sweep = 0; sweep < 20; ++sweep) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const double c = a.col(i).cwiseAbs().sum() - std::abs(a(i, i));
      const double r = a.row(i).cwiseAbs().sum() - std::abs(a(i, i));
      // (A non-finite sum would never settle.)
      if (!(c > 0.0 && r > 0.0 && std::isfinite(c) && std::isfinite(r))) continue;
      double f = 1.0;
      double cc = c, rr = r;
      while (cc < rr / 2.0) {
        cc *= 2.0;
        rr /= 2.0;
        f *= 2.0;
      }
      while (cc >= rr * 2.0) {
        cc /= 2.0;
        rr *= 2.0;
        f /= 2.0;
      }
      if ((c + r) * 0.95 > cc + rr) {
        changed = true;
        d[i] *= f;
        a.row(i) /= f;
        a.col(i) *= f;
      }
    }
    if (!changed) break;
  }
  return d;
}

}  // namespace

std::optional<DeflatedSpectrum> deflate_hessenberg(const Matrix& j, const Matrix& b, bool vectors) {
  if (!j.allFinite() || !b.allFinite()) return std::nullopt;
  const int n = static_cast<int>(j.rows());
  std::vector<int> dcols, acols, drows, arows;
  for (int k = 0; k < n; ++k) (b.col(k).cwiseAbs().maxCoeff() > 0.0 ? dcols : acols).push_back(k);
  for (int i = 0; i < n; ++i) (b.row(i).cwiseAbs().maxCoeff() > 0.0 ? drows : arows).push_back(i);
  const int ma = static_cast<int>(acols.size()), ny = n - ma;
  if (ma == 0 || static_cast<int>(arows.size()) != ma || ny <= 0) return std::nullopt;
  int m = ma;  // multipliers of the Hessenberg part
  const Matrix j22 = take(j, arows, acols);
  const double jscale = j.cwiseAbs().maxCoeff();

  // B11 is the identity on most of its rows (a multibody model's kinematic rows q' = ...,
  // a tire's relaxation rows): a unit row whose column is a unit column too needs no solve,
  // and only the rest (the bodies' mass matrices, 76 of the nose gear's 157 rows) is factored.
  const Matrix b11 = take(b, drows, dcols);
  std::vector<int> unit, rest;  // positions in drows and dcols
  for (int i = 0; i < ny; ++i) {
    // (Nonzeros counted, not summed: an entry of 1e-17 beside the 1 is not a unit row.)
    const bool is_unit =
        b11(i, i) == 1.0 && (b11.row(i).array() != 0.0).count() == 1 && (b11.col(i).array() != 0.0).count() == 1;
    (is_unit ? unit : rest).push_back(i);
  }
  Matrix a = take(j, drows, dcols);
  Matrix e = take(j, drows, acols);
  if (!rest.empty()) {
    Eigen::PartialPivLU<Matrix> lu(take(b11, rest, rest));
    const auto piv = lu.matrixLU().diagonal().cwiseAbs();
    const double largest = std::max(piv.maxCoeff(), unit.empty() ? 0.0 : 1.0);
    const double smallest = std::min(piv.minCoeff(), unit.empty() ? std::numeric_limits<double>::infinity() : 1.0);
    if (!(smallest > 1e-13 * largest)) return std::nullopt;
    const Matrix ar = lu.solve(Matrix(a(rest, Eigen::all))), er = lu.solve(Matrix(e(rest, Eigen::all)));
    a(rest, Eigen::all) = ar;
    e(rest, Eigen::all) = er;
  }
  Matrix c = take(j, arows, dcols);
  // y = Dy y^ with Dy balancing A (powers of two, so exactly): a flexible body's interface
  // stiffness puts entries of 1e10 in A beside rates of 1, and the orthonormal basis of S
  // below would mix the two scales, leaving round-off of 1e-16 of the largest entries in
  // the reduced matrix: on the nose gear, eigenvalues that QZ on the equilibrated pencil
  // gives to 1e-10 came out up to 1e-5 off. In the balanced coordinates they agree with QZ
  // to a few times their condition number times eps (at most 230 times, over those below
  // 3 000 rad/s at the 15 points of a branch at 20 kN).
  const Vector dy = balance(a);
  e = dy.cwiseInverse().asDiagonal() * e;
  c = c * dy.asDiagonal();

  // Algebraic unknowns that are not multipliers (a point-on-curve joint's coordinate s:
  // the constraint rows depend on it, and its own row t . lambda = 0 on the multipliers)
  // make J22 nonzero. Its range is solved for first: with J22 = U S V^T of rank r,
  // V1^T a = -S1^-1 U1^T (C y), and the rows U2 leave the constraints U2^T C y = 0 on the
  // remaining unknowns a2 = V2^T a, a pure Hessenberg pencil again:
  //   a = fixed y + basis a2,  A <- A + E fixed,  E <- E basis,  C <- U2^T C.
  Matrix fixed = Matrix::Zero(m, ny), basis = Matrix::Identity(m, m);
  const double j22_max = j22.size() > 0 ? j22.cwiseAbs().maxCoeff() : 0.0;
  if (j22_max > 1e-14 * jscale) {
    // J22 is zero but for the rows and columns of those few unknowns (12 entries of the nose
    // gear's 49 x 49): its SVD is that block's, with unit vectors for the zero rows and
    // columns in U2 and V2.
    std::vector<int> jr, jc;
    for (int i = 0; i < m; ++i)
      if (j22.row(i).cwiseAbs().maxCoeff() > 0.0) jr.push_back(i);
    for (int k = 0; k < m; ++k)
      if (j22.col(k).cwiseAbs().maxCoeff() > 0.0) jc.push_back(k);
    const dense::Svd svd22 = dense::svd(take(j22, jr, jc), true, true);
    const int r = rank_of(svd22.singular_values, 1e-10);
    if (r == 0 || r >= m) return std::nullopt;
    // The singular vectors of the block in its rows (columns), then the unit vectors.
    auto embed = [m, r](const Matrix& block, const std::vector<int>& at, Matrix& first, Matrix& second) {
      const int nb = static_cast<int>(at.size());
      first = Matrix::Zero(m, r);
      second = Matrix::Zero(m, m - r);
      std::vector<bool> used(static_cast<std::size_t>(m), false);
      for (int i = 0; i < nb; ++i) {
        used[static_cast<std::size_t>(at[i])] = true;
        first.row(at[i]) = block.row(i).head(r);
        second.row(at[i]).head(nb - r) = block.row(i).tail(nb - r);
      }
      int col = nb - r;
      for (int i = 0; i < m; ++i)
        if (!used[static_cast<std::size_t>(i)]) second(i, col++) = 1.0;
    };
    Matrix u1, u2, v1, v2;
    embed(svd22.u, jr, u1, u2);
    embed(svd22.v, jc, v1, v2);
    const Vector s1 = svd22.singular_values.head(r);
    fixed = -v1 * (s1.cwiseInverse().asDiagonal() * (u1.transpose() * c));
    basis = v2;
    a += e * fixed;
    e = (e * v2).eval();
    c = (u2.transpose() * c).eval();
    m -= r;
  }

  // Level 1: C E reaches the multipliers of the index-2 rows; the rest (U2) constrain y.
  const Matrix ce = c * e;
  const dense::Svd svd_ce = dense::svd(ce, true, false);
  const int k = rank_of(svd_ce.singular_values, 1e-10);
  const Matrix u1 = svd_ce.u.leftCols(k), u2 = svd_ce.u.rightCols(m - k);
  const Matrix c2 = u2.transpose() * c * a;

  // The multipliers: [U1^T C E; C2 E] a = -[U1^T C A; C2 A] y.
  Matrix kk(m, m), rr(m, ny);
  kk << u1.transpose() * ce, c2 * e;
  rr << u1.transpose() * c * a, c2 * a;
  Eigen::FullPivLU<Matrix> klu(kk);
  klu.setThreshold(1e-11);
  if (!klu.isInvertible()) return std::nullopt;
  const Matrix lambda = -klu.solve(rr);

  // The finite subspace S = null([C; C2]), equilibrated row by row so that the rank test
  // compares constraints of different units fairly.
  Matrix g(2 * m - k, ny);
  g << c, c2;
  for (int i = 0; i < g.rows(); ++i) {
    const double s = g.row(i).norm();
    if (s > 0) g.row(i) /= s;
  }
  // S and the rank (by g's singular values) from g's LQ factorisation: an 83 x 157 g of the
  // nose gear took 2.0 ms by the SVD with the right singular vectors, and takes 0.2 ms so
  // (a Householder QR of g^T from Eigen gave the same subspace, with frequencies of a
  // clamped flexible bar 1e-8 off instead of 4e-10), the rank by L's condition estimate
  // (L's SVD only near the threshold).
  bool full_rank = false;
  const Matrix y = dense::row_space_complement(g, 1e-10, full_rank);
  if (!full_rank) return std::nullopt;

  Matrix reduced = y.transpose() * (a + e * lambda) * y;
  const Vector d = balance(reduced);
  auto es = dense::eigen(reduced, vectors);
  if (!es) return std::nullopt;
  DeflatedSpectrum out;
  out.values = std::move(es->values);
  if (vectors) {
    // z = D z_balanced; y^ = Y z, y = Dy y^; multipliers Lambda y^.
    const CMatrix z = d.cast<Complex>().asDiagonal() * es->vectors;
    const CMatrix yy = y.cast<Complex>() * z;
    const CMatrix aa = (fixed + basis * lambda).cast<Complex>() * yy;
    out.vectors.resize(n, z.cols());
    for (int i = 0; i < ny; ++i) out.vectors.row(dcols[i]) = dy[i] * yy.row(i);
    for (int i = 0; i < ma; ++i) out.vectors.row(acols[i]) = aa.row(i);
    for (int col = 0; col < out.vectors.cols(); ++col) out.vectors.col(col).normalize();
  }
  return out;
}

}  // namespace shimmy::analyse
