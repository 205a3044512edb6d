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

}  // namespace shimmy::reduce
