#include "reduce/invariants.h"

#include "io/dense.h"
#include "io/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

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
        inv.j2[static_cast<std::size_t>(k * n_m + l)].noalias() +=
            m * sk.transpose() * skews[static_cast<std::size_t>(l)];
      }
    }
  }
  return inv;
}

namespace {

/// The largest modal stiffness a mode set may hold: a 16 GHz mode, far beyond any
/// structure's (a part's element frequencies are below a megahertz).
constexpr double k_largest_omega2 = 1e22;

/// Dense blocks over the nodes' DOFs stored by rows: a sparse M times such a block reads M
/// once and updates contiguous rows (column-major blocks would touch one cache line per
/// column for every entry of M).
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Columns [col, col + 3) of x = X(w): rows 3i..3i+2 = -[w_i]x, so that X(w) theta =
/// theta x w_i at every node.
void put_rotation_field(const Eigen::Ref<const Vector>& w, Rows& x, Index col) {
  for (Index i = 0; i < w.size() / 3; ++i) x.block<3, 3>(3 * i, col) = -skew(w.segment<3>(3 * i));
}

/// X(psi_k)^T Y for every mode k at once, without forming X: the sum over nodes of
/// -[w_i]x^T Y_i = [w_i]x Y_i with w = psi_k, for the `width` columns of y from `col`. With
/// P_c the c-components of the modes at the nodes (n x n_m) and Y_r the r-rows of the
/// nodes' blocks (n x width), row r of mode k's 3 x width result is row k of
///   R_0 = P_1^T Y_2 - P_2^T Y_1,  R_1 = P_2^T Y_0 - P_0^T Y_2,  R_2 = P_0^T Y_1 - P_1^T Y_0:
/// six matrix products instead of n_m loops over the nodes.
std::array<Matrix, 3> rotation_field_transposes_times(const std::array<Matrix, 3>& p, const Rows& y, Index col,
                                                      Index width) {
  const Index n = p[0].rows();
  using Strided = Eigen::Map<const Rows, 0, Eigen::OuterStride<>>;
  auto y_r = [&](Index r) {
    return Strided(y.data() + r * y.cols() + col, n, width, Eigen::OuterStride<>(3 * y.cols()));
  };
  const Strided y0 = y_r(0), y1 = y_r(1), y2 = y_r(2);
  return {Matrix(p[1].transpose() * y2 - p[2].transpose() * y1), Matrix(p[2].transpose() * y0 - p[0].transpose() * y2),
          Matrix(p[0].transpose() * y1 - p[1].transpose() * y0)};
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
  std::array<Matrix, 3> p;  // components of the modes at the nodes
  for (Index c = 0; c < 3; ++c) {
    p[static_cast<std::size_t>(c)].resize(n, n_m);
    for (Index i = 0; i < n; ++i) p[static_cast<std::size_t>(c)].row(i) = psi.row(3 * i + c);
  }
  {
    const std::array<Matrix, 3> r = rotation_field_transposes_times(p, m_fixed, 6, n_m);
    for (Index l = 0; l < n_m; ++l) {
      Matrix g(3, n_m);
      for (Index row = 0; row < 3; ++row) g.row(row) = r[static_cast<std::size_t>(row)].row(l);
      inv.g[static_cast<std::size_t>(l)] = g;
    }
  }
  Rows x(3 * n, 3 * k_batch);
  for (Index l0 = 0; l0 < n_m; l0 += k_batch) {
    const Index nb = std::min(k_batch, n_m - l0);
    if (nb < k_batch) x.resize(3 * n, 3 * nb);
    for (Index b = 0; b < nb; ++b) put_rotation_field(psi.col(l0 + b), x, 3 * b);
    const Rows m_x = mass * x;
    const std::array<Matrix, 3> r = rotation_field_transposes_times(p, m_x, 0, 3 * nb);
    for (Index b = 0; b < nb; ++b) {
      const Index l = l0 + b;
      const Matrix3 a = xx.transpose() * m_x.middleCols(3 * b, 3);
      inv.j1[static_cast<std::size_t>(l)] = a + a.transpose();
      for (Index k = 0; k < n_m; ++k) {
        Matrix3& j2 = inv.j2[static_cast<std::size_t>(k * n_m + l)];
        for (Index row = 0; row < 3; ++row) j2.row(row) = r[static_cast<std::size_t>(row)].block(k, 3 * b, 1, 3);
      }
    }
  }
  return inv;
}

bool possible_principal_moments(double a, double b, double c, double scale) {
  const double largest = std::max({a, b, c}), smallest = std::min({a, b, c});
  const double others = a + b + c - largest;
  return largest > 0.0 && smallest >= -std::max(1e-12 * largest, 1e-9 * scale) &&
         largest <= others * (1.0 + 1e-9) + 1e-9 * scale;
}

void check_invariants(const Invariants& inv, const std::string& file, const InvariantNames& names) {
  auto finite = [&](const auto& a, const std::string& what) { check_finite(a, file, what); };
  finite(inv.first_moment, names.first_moment);
  finite(inv.inertia, names.inertia);
  finite(inv.s_psi, names.s_psi);
  finite(inv.i_psi, names.i_psi);
  finite(inv.m_ee, names.m_ee);
  for (const auto& a : inv.j1) finite(a, names.j1);
  for (const auto& a : inv.j2) finite(a, names.j2);
  for (const auto& a : inv.g) finite(a, names.g);
  if (!(inv.mass > 0.0) || !std::isfinite(inv.mass))
    throw input_error("{}: {} = {}; expected a finite positive mass [kg]", file, names.mass, inv.mass);
  auto symmetric = [&](const auto& a, const std::string& what) {
    if (a.size() == 0) return;  // a mode set without elastic modes has an empty M_ee
    const double scale = a.cwiseAbs().maxCoeff();
    if ((a - a.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
      throw input_error("{}: {} is not symmetric (to 1e-9 of its largest entry)", file, what);
  };
  symmetric(inv.m_ee, names.m_ee);
  symmetric(inv.inertia, names.inertia);
  // A body's mass is positive in every motion: M_ee positive definite (the modes are
  // independent), the inertia tensor positive semi-definite (masses on one line have none
  // about it), its principal moments each at most the sum of the other two, as every mass
  // distribution's are. (A zeroed M_ee passed the checks above and gave other eigenvalues.)
  auto eigenvalues = [&](const Matrix& a, const std::string& what) {
    const auto e = dense::symmetric_eigen(a, false);
    if (!e) throw input_error("{}: {}: no eigenvalues (LAPACK failed)", file, what);
    return e->values;  // ascending
  };
  if (inv.m_ee.size() > 0) {
    const Vector l = eigenvalues(inv.m_ee, names.m_ee);
    if (!(l[0] > 1e-12 * l[l.size() - 1]))
      throw input_error("{}: {} has eigenvalues from {:.3g} to {:.3g}: expected a positive definite modal mass matrix",
                        file, names.m_ee, l[0], l[l.size() - 1]);
  }
  {
    const Vector l = eigenvalues(Matrix(inv.inertia), names.inertia);
    if (!possible_principal_moments(l[0], l[1], l[2]))
      throw input_error(
          "{}: {} has principal moments {:.6g}, {:.6g}, {:.6g} kg m^2: expected none negative, each at most the sum "
          "of the other two",
          file, names.inertia, l[0], l[1], l[2]);
    // About the centre of mass (first_moment / mass) as well: a first moment that puts the
    // centre of mass 1.6 m off a 0.1 m part leaves a negative inertia there, and the model
    // got unstable real eigenvalues of +2275 1/s with exit 0. The subtraction's round-off
    // is allowed for, against the inertia about the origin.
    const Vector3 c = inv.first_moment / inv.mass;
    const Matrix3 about_cm = inv.inertia - inv.mass * (c.squaredNorm() * Matrix3::Identity() - c * c.transpose());
    const Vector m = eigenvalues(Matrix(about_cm), names.inertia);
    if (!possible_principal_moments(m[0], m[1], m[2], l[2]))
      throw input_error(
          "{}: {} and {} put the centre of mass at ({:.4g}, {:.4g}, {:.4g}) m, where the principal moments would be "
          "{:.6g}, {:.6g}, {:.6g} kg m^2: expected the first moment and inertia of one mass distribution",
          file, names.first_moment, names.inertia, c[0], c[1], c[2], m[0], m[1], m[2]);
  }
  // The whole reference mass matrix, [R_t X Psi]^T M [R_t X Psi] in (translation, rotation,
  // modes): positive semi-definite whatever its blocks are alone (S_psi = 10 on a 0.6 kg
  // part with M_ee = I passed every check above, and the model got a divergence of
  // +1860 1/s with exit 0). Judged on its Jacobi-scaled form, whose entries are all of 1.
  if (inv.s_psi.rows() == 3 && inv.i_psi.rows() == 3 && inv.s_psi.cols() == inv.m_ee.rows() &&
      inv.i_psi.cols() == inv.m_ee.rows()) {
    const Index nm = inv.m_ee.rows();
    Matrix m = Matrix::Zero(6 + nm, 6 + nm);
    m.topLeftCorner<3, 3>() = inv.mass * Matrix3::Identity();
    m.block<3, 3>(0, 3) = -skew(inv.first_moment);
    m.block<3, 3>(3, 0) = skew(inv.first_moment);
    m.block<3, 3>(3, 3) = inv.inertia;
    m.block(0, 6, 3, nm) = inv.s_psi;
    m.block(3, 6, 3, nm) = inv.i_psi;
    m.block(6, 0, nm, 3) = inv.s_psi.transpose();
    m.block(6, 3, nm, 3) = inv.i_psi.transpose();
    m.bottomRightCorner(nm, nm) = inv.m_ee;
    Vector d = m.diagonal().cwiseAbs();
    for (Index i = 0; i < d.size(); ++i) d[i] = d[i] > 0.0 ? 1.0 / std::sqrt(d[i]) : 1.0;
    const Vector l = eigenvalues(Matrix(d.asDiagonal() * m * d.asDiagonal()), names.s_psi);
    if (l[0] < -1e-9)
      throw input_error(
          "{}: {}, {} and the body's mass, first moment, inertia and {} make an indefinite mass matrix (its "
          "Jacobi-scaled eigenvalues from {:.3g} to {:.3g}): a motion of negative kinetic energy; expected the "
          "invariants of one mass distribution (S_psi and I_psi about 0 for modes free of rigid motion)",
          file, names.s_psi, names.i_psi, names.m_ee, l[0], l[l.size() - 1]);
  }
  const auto n = static_cast<std::size_t>(inv.j1.size());
  double j1_max = 0.0, j2_max = 0.0;
  for (const Matrix3& a : inv.j1) j1_max = std::max(j1_max, a.cwiseAbs().maxCoeff());
  for (const Matrix3& a : inv.j2) j2_max = std::max(j2_max, a.cwiseAbs().maxCoeff());
  for (std::size_t k = 0; k < n; ++k)
    if ((inv.j1[k] - inv.j1[k].transpose()).cwiseAbs().maxCoeff() > 1e-9 * j1_max)
      throw input_error("{}: {} of mode {} is not symmetric (to 1e-9 of the largest J1 entry)", file, names.j1, k + 1);
  if (inv.j2.size() != n * n) return;  // the shapes are the reader's to check
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t l = k; l < n; ++l)
      if ((inv.j2[k * n + l] - inv.j2[l * n + k].transpose()).cwiseAbs().maxCoeff() > 1e-9 * j2_max)
        throw input_error(
            "{}: {} of modes {} and {} is not the transpose of that of modes {} and {} (to 1e-9 of the largest "
            "J2 entry): expected the invariants of a symmetric mass matrix",
            file, names.j2, k + 1, l + 1, l + 1, k + 1);
}

void check_modal_stiffness(const Vector& omega2, const std::string& file, const std::string& name) {
  check_finite(omega2, file, name);
  // Elastic modes only: omega^2 >= 0 (to round-off of the largest).
  const double top = omega2.size() > 0 ? omega2.cwiseAbs().maxCoeff() : 0.0;
  for (Index k = 0; k < omega2.size(); ++k) {
    if (omega2[k] < -1e-9 * top)
      throw input_error(
          "{}: {}[{}] = {} < 0: a negative modal stiffness is no elastic mode "
          "(expected omega^2 >= 0)",
          file, name, k, omega2[k]);
    // (1e300 passed, and the model's spectrum held +1.8e43 while it counted no unstable mode.)
    if (omega2[k] > k_largest_omega2)
      throw input_error(
          "{}: {}[{}] = {:g} 1/s^2, a mode at {:.3g} Hz: expected omega^2 at most {:g} 1/s^2 ({:.3g} Hz, beyond any "
          "structural mode)",
          file, name, k, omega2[k], std::sqrt(omega2[k]) / (2.0 * std::numbers::pi), k_largest_omega2,
          std::sqrt(k_largest_omega2) / (2.0 * std::numbers::pi));
  }
}

}  // namespace shimmy::reduce
