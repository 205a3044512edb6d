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

MassProperties mass_properties(const Points& nodes, const SparseMatrix& mass) {
  const Matrix r = rigid_body_modes(nodes);
  const Matrix mr = mass * r;
  return from_rigid_body_mass(r.transpose() * mr);
}

MassProperties mass_properties(const Points& nodes, const Vector& lumped_mass) {
  const Matrix r = rigid_body_modes(nodes);
  return from_rigid_body_mass(r.transpose() * lumped_mass.asDiagonal() * r);
}

}  // namespace shimmy::mesh
