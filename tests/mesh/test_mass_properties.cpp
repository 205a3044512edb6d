// The mass matrix reproduces rho V, the centre of mass and the inertia tensor of solids.
#include "mesh/assembly.h"
#include "mesh/mass_properties.h"
#include "tests/support/box_mesh.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace shimmy::mesh {
namespace {

TEST(MassProperties, RotatedOffsetBlockMatchesClosedForm) {
  const double a = 0.3, b = 0.2, c = 0.1, rho = 2700.0;
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(0.4, Vector3(1, 2, 3).normalized()) * Eigen::AngleAxisd(0.3, Vector3::UnitX()))
          .toRotationMatrix();
  const Vector3 offset(1.5, -0.7, 2.0);
  const double mass = rho * a * b * c;
  Matrix3 inertia_body = Matrix3::Zero();
  inertia_body.diagonal() << mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12;
  const Vector3 centre_body(a / 2, b / 2, c / 2);

  for (ElementType type : {ElementType::tet4, ElementType::tet10, ElementType::hex8, ElementType::hex20}) {
    VolumeMesh m = test::box_mesh(type, Vector3(a, b, c), {3, 2, 2}, 0.2, 11);
    for (Index i = 0; i < m.n_nodes(); ++i) m.nodes.col(i) = rotation * m.nodes.col(i) + offset;
    const FeMatrices fe = assemble(m, Material{"al", 7e10, 0.33, rho}, {.progress = false});
    const MassProperties p = mass_properties(m.nodes, fe.mass);
    EXPECT_NEAR(p.mass, mass, 1e-12 * mass) << element_name(type);
    EXPECT_LT((p.center_of_mass - (rotation * centre_body + offset)).norm(), 1e-12) << element_name(type);
    const Matrix3 expected = rotation * inertia_body * rotation.transpose();
    // Tet4/Hex8 consistent mass integrate x^2 exactly too (degree 2 within one element).
    EXPECT_LT((p.inertia - expected).norm(), 1e-10 * expected.norm()) << element_name(type) << "\n" << p.inertia;
    EXPECT_NEAR(mesh_volume(m), a * b * c, 1e-13) << element_name(type);

    const MassProperties lumped = mass_properties(m.nodes, fe.lumped_mass);
    EXPECT_NEAR(lumped.mass, mass, 1e-12 * mass);
    EXPECT_LT((lumped.center_of_mass - p.center_of_mass).norm(), 0.05 * a);
  }
}

}  // namespace
}  // namespace shimmy::mesh
