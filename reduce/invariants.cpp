#include "reduce/invariants.h"

namespace shimmy::reduce {

Matrix3 skew(const Vector3& a) {
  Matrix3 s;
  s << 0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0;
  return s;
}

Invariants inertia_invariants(const Points& nodes, const Vector& node_mass, const Matrix& psi) {
  const Index n_m = psi.cols();
  Invariants inv;
  inv.s_psi = Matrix::Zero(3, n_m);
  inv.i_psi = Matrix::Zero(3, n_m);
  inv.m_ee = Matrix::Zero(n_m, n_m);
  inv.j1.assign(static_cast<std::size_t>(n_m), Matrix3::Zero());
  inv.j2.assign(static_cast<std::size_t>(n_m * n_m), Matrix3::Zero());
  inv.g.assign(static_cast<std::size_t>(n_m), Matrix::Zero(3, n_m));
  std::vector<Matrix3> skews(static_cast<std::size_t>(n_m));
  for (Index i = 0; i < nodes.cols(); ++i) {
    const double m = node_mass[i];
    if (m == 0.0) continue;
    const Vector3 x = nodes.col(i);
    const Matrix3 sx = skew(x);
    const auto p = psi.middleRows(3 * i, 3);  // 3 x n_m
    inv.mass += m;
    inv.first_moment += m * x;
    inv.inertia += m * sx.transpose() * sx;
    inv.s_psi += m * p;
    inv.i_psi += m * sx * p;
    inv.m_ee.noalias() += m * p.transpose() * p;
    for (Index k = 0; k < n_m; ++k) skews[static_cast<std::size_t>(k)] = skew(p.col(k));
    for (Index k = 0; k < n_m; ++k) {
      const Matrix3& sk = skews[static_cast<std::size_t>(k)];
      inv.j1[static_cast<std::size_t>(k)] += m * (sx.transpose() * sk + sk.transpose() * sx);
      inv.g[static_cast<std::size_t>(k)].noalias() += m * sk * p;
      for (Index l = 0; l < n_m; ++l) {
        inv.j2[static_cast<std::size_t>(k * n_m + l)].noalias() += m * sk.transpose() * skews[static_cast<std::size_t>(l)];
      }
    }
  }
  return inv;
}

namespace {

/// Dense blocks over the nodes' DOFs stored by rows: a sparse M times such a block reads M
/// once and updates contiguous rows (column-major blocks would touch one cache line per
/// column for every entry of M).
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Columns [col, col + 3) of x = X(w): rows 3i..3i+2 = -[w_i]x, so that X(w) theta =
/// theta x w_i at every node.
void put_rotation_field(const Eigen::Ref<const Vector>& w, Rows& x, Index col) {
  for (Index i = 0; i < w.size() / 3; ++i) x.block<3, 3>(3 * i, col) = -skew(w.segment<3>(3 * i));
}

/// X(w)^T Y without forming X(w): the sum over nodes of -[w_i]x^T Y_i = [w_i]x Y_i, for
/// the `width` columns of y from `col`.
template <int Width>
Eigen::Matrix<double, 3, Width> rotation_field_transpose_times(const Eigen::Ref<const Vector>& w, const Rows& y, Index col,
                                                               Index width = Width) {
  Eigen::Matrix<double, 3, Width> out = Eigen::Matrix<double, 3, Width>::Zero(3, width);
  for (Index i = 0; i < w.size() / 3; ++i) {
    out.noalias() += skew(w.segment<3>(3 * i)) * y.block(3 * i, col, 3, width);
  }
  return out;
}

}  // namespace

Invariants consistent_invariants(const SparseMatrix& mass, const Points& nodes, const Matrix& psi) {
  // The 3-column fields M X(psi_l) are formed a batch of modes at a time: all of them at
  // once would take 2 n_m fields of 3 n_dof x 3 (463 MB each at 290k DOFs and 22 modes).
  constexpr Index k_batch = 8;
  const Index n = nodes.cols(), n_m = psi.cols();
  Invariants inv;
  Vector xs(3 * n);
  for (Index i = 0; i < n; ++i) xs.segment<3>(3 * i) = nodes.col(i);
  // [R_t | X(x) | Psi]: translations, rotations about the origin and the modes, one product.
  Rows fixed(3 * n, 6 + n_m);
  for (Index i = 0; i < n; ++i) fixed.block<3, 3>(3 * i, 0).setIdentity();
  put_rotation_field(xs, fixed, 3);
  fixed.rightCols(n_m) = psi;
  const Rows m_fixed = mass * fixed;
  const auto rt = fixed.leftCols(3), xx = fixed.middleCols(3, 3);
  const auto m_rt = m_fixed.leftCols(3), m_xx = m_fixed.middleCols(3, 3), m_psi = m_fixed.rightCols(n_m);
  inv.mass = (rt.transpose() * m_rt).trace() / 3.0;
  inv.first_moment = m_rt.transpose() * xs;
  inv.inertia = xx.transpose() * m_xx;
  inv.s_psi = rt.transpose() * m_psi;
  inv.i_psi = xx.transpose() * m_psi;
  inv.m_ee = psi.transpose() * m_psi;
  inv.j1.resize(static_cast<std::size_t>(n_m));
  inv.g.resize(static_cast<std::size_t>(n_m));
  inv.j2.resize(static_cast<std::size_t>(n_m * n_m));
  for (Index l = 0; l < n_m; ++l) {
    inv.g[static_cast<std::size_t>(l)] = rotation_field_transpose_times<Eigen::Dynamic>(psi.col(l), m_fixed, 6, n_m);
  }
  Rows x(3 * n, 3 * k_batch);
  for (Index l0 = 0; l0 < n_m; l0 += k_batch) {
    const Index nb = std::min(k_batch, n_m - l0);
    if (nb < k_batch) x.resize(3 * n, 3 * nb);
    for (Index b = 0; b < nb; ++b) put_rotation_field(psi.col(l0 + b), x, 3 * b);
    const Rows m_x = mass * x;
    for (Index b = 0; b < nb; ++b) {
      const Index l = l0 + b;
      const Matrix3 a = xx.transpose() * m_x.middleCols(3 * b, 3);
      inv.j1[static_cast<std::size_t>(l)] = a + a.transpose();
      for (Index k = 0; k < n_m; ++k) {
        inv.j2[static_cast<std::size_t>(k * n_m + l)] = rotation_field_transpose_times<3>(psi.col(k), m_x, 3 * b);
      }
    }
  }
  return inv;
}

}  // namespace shimmy::reduce
