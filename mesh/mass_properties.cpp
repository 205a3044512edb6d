#include "mesh/mass_properties.h"

#include "mesh/interface.h"

namespace shimmy::mesh {
namespace {

MassProperties from_rigid_body_mass(const Eigen::Matrix<double, 6, 6>& rbm) {
  MassProperties p;
  p.rigid_body_mass = rbm;
  p.mass = rbm.topLeftCorner<3, 3>().trace() / 3.0;
  // Lower-left block is m [c]x = [[0, -m cz, m cy], [m cz, 0, -m cx], [-m cy, m cx, 0]].
  const Matrix3 mc = 0.5 * (rbm.bottomLeftCorner<3, 3>() - rbm.topRightCorner<3, 3>());
  if (p.mass > 0.0) p.center_of_mass = Vector3(mc(2, 1), mc(0, 2), mc(1, 0)) / p.mass;
  const Vector3& c = p.center_of_mass;
  const Matrix3 j_origin = rbm.bottomRightCorner<3, 3>();
  p.inertia = j_origin - p.mass * (c.squaredNorm() * Matrix3::Identity() - c * c.transpose());
  return p;
}

}  // namespace

Matrix rigid_body_modes(const Points& nodes) {
  Matrix r(3 * nodes.cols(), 6);
  for (Index a = 0; a < nodes.cols(); ++a) r.middleRows<3>(3 * a) = rigid_map(nodes.col(a));
  return r;
}

/// The properties from the rigid-body mass about a point of the part (its box's centre),
/// `about_ref(r)` = r^T M r for the rigid-body modes r about that point: about the origin,
/// the inertia about the centre of mass came out of m |c|^2 - (m |c|^2 - J), 2e-6 off for a
/// part 3.7 km away. The 6 x 6 matrix kept is the one about the origin, as documented.
template <typename AboutRef>
MassProperties properties(const Points& nodes, AboutRef about_ref) {
  const Vector3 ref =
      nodes.cols() > 0 ? Vector3(0.5 * (nodes.rowwise().maxCoeff() + nodes.rowwise().minCoeff())) : Vector3::Zero();
  const Points relative = nodes.colwise() - ref;
  const Eigen::Matrix<double, 6, 6> m_ref = about_ref(rigid_body_modes(relative));
  MassProperties p = from_rigid_body_mass(m_ref);
  p.center_of_mass += ref;
  // Motions about the origin (t, w) are (t - ref x w, w) about ref.
  Eigen::Matrix<double, 6, 6> t = Eigen::Matrix<double, 6, 6>::Identity();
  t.topRightCorner<3, 3>() << 0.0, ref[2], -ref[1], -ref[2], 0.0, ref[0], ref[1], -ref[0], 0.0;
  p.rigid_body_mass = t.transpose() * m_ref * t;
  return p;
}

MassProperties mass_properties(const Points& nodes, const SparseMatrix& mass) {
  return properties(nodes, [&](const Matrix& r) -> Eigen::Matrix<double, 6, 6> {
    const Matrix mr = mass * r;
    return r.transpose() * mr;
  });
}

MassProperties mass_properties(const Points& nodes, const Vector& lumped_mass) {
  return properties(nodes, [&](const Matrix& r) -> Eigen::Matrix<double, 6, 6> {
    return r.transpose() * lumped_mass.asDiagonal() * r;
  });
}

}  // namespace shimmy::mesh
