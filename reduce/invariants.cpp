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

/// A field of three columns over the nodes' DOFs (fixed width: the per-node blocks are
/// fixed-size 3 x 3 products).
using Field = Eigen::Matrix<double, Eigen::Dynamic, 3>;

/// X(w): rows 3i..3i+2 = -[w_i]x, so that X(w) theta = theta x w_i at every node.
Field rotation_field(const Eigen::Ref<const Vector>& w) {
  const Index n = w.size() / 3;
  Field x = Field::Zero(3 * n, 3);
  for (Index i = 0; i < n; ++i) x.middleRows(3 * i, 3) = -skew(w.segment<3>(3 * i));
  return x;
}

}  // namespace

/// X(w)^T Y without forming X(w): the sum over nodes of -[w_i]x^T Y_i = [w_i]x Y_i.
Matrix rotation_field_transpose_times(const Eigen::Ref<const Vector>& w, const Matrix& y) {
  Matrix out = Matrix::Zero(3, y.cols());
  for (Index i = 0; i < w.size() / 3; ++i) out.noalias() += skew(w.segment<3>(3 * i)) * y.middleRows(3 * i, 3);
  return out;
}
Matrix3 rotation_field_transpose_times(const Eigen::Ref<const Vector>& w, const Field& y) {
  Matrix3 out = Matrix3::Zero();
  for (Index i = 0; i < w.size() / 3; ++i) out.noalias() += skew(w.segment<3>(3 * i)) * y.middleRows<3>(3 * i);
  return out;
}

Invariants consistent_invariants(const SparseMatrix& mass, const Points& nodes, const Matrix& psi) {
  // One 3-column field M X(psi_l) at a time: storing all of them would take 2 n_m fields of
  // 3 n_dof x 3 (463 MB each at 290k DOFs and 22 modes).
  const Index n = nodes.cols(), n_m = psi.cols();
  Invariants inv;
  Vector xs(3 * n);
  for (Index i = 0; i < n; ++i) xs.segment<3>(3 * i) = nodes.col(i);
  Matrix rt = Matrix::Zero(3 * n, 3);
  for (Index i = 0; i < n; ++i) rt.middleRows(3 * i, 3).setIdentity();
  const Field xx = rotation_field(xs);
  const Matrix m_rt = mass * rt, m_xx = mass * xx, m_psi = mass * psi;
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
    const auto ll = static_cast<std::size_t>(l);
    const Field m_xl = mass * rotation_field(psi.col(l));
    const Matrix3 a = xx.transpose() * m_xl;
    inv.j1[ll] = a + a.transpose();
    inv.g[ll] = rotation_field_transpose_times(psi.col(l), m_psi);
    for (Index k = 0; k < n_m; ++k) {
      inv.j2[static_cast<std::size_t>(k * n_m + l)] = rotation_field_transpose_times(psi.col(k), m_xl);
    }
  }
  return inv;
}

}  // namespace shimmy::reduce
