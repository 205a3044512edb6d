// The mass matrix reproduces rho V, the centre of mass and the inertia tensor of solids.
#include "mesh/assembly.h"
#include "mesh/mass_properties.h"
#include "tests/support/box_mesh.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace shimmy::mesh {
namespace {

// A part kilometres from the origin (within the 10 km the readers take): its inertia about
// its centre of mass is as accurate as at the origin. Taken about the origin and shifted,
// it had come out of m |c|^2 - (m |c|^2 - J), 2e-6 off at 3.7 km, with off-diagonals of 1e-10
// where they are 1e-20; the 6 x 6 rigid-body mass stays the one about the origin.
TEST(MassProperties, APartFarFromTheOriginKeepsItsInertiaDigits) {
  const double a = 0.2, b = 0.02, c = 0.02, rho = 7850.0;
  const VolumeMesh here = test::box_mesh(ElementType::tet10, Vector3(a, b, c), {8, 2, 2}, 0.2, 5);
  const FeMatrices fe = assemble(here, Material{"steel", 2.1e11, 0.3, rho}, {.progress = false});
  const MassProperties near = mass_properties(here.nodes, fe.mass);
  const Vector3 offset(3700.0, -2000.0, 1000.0);
  const Points far = here.nodes.colwise() + offset;
  const MassProperties p = mass_properties(far, fe.mass);
  EXPECT_NEAR(p.mass, near.mass, 1e-13 * near.mass);
  EXPECT_LT((p.center_of_mass - (near.center_of_mass + offset)).norm(), 1e-11);
  EXPECT_LT((p.inertia - near.inertia).norm(), 1e-10 * near.inertia.norm()) << p.inertia;
  // The rigid-body mass about the origin: m [c]x and J + m (|c|^2 I - c c^T) there.
  const Vector3 cm = p.center_of_mass;
  Matrix3 j_origin = p.inertia + p.mass * (cm.squaredNorm() * Matrix3::Identity() - cm * cm.transpose());
  EXPECT_LT((p.rigid_body_mass.bottomRightCorner<3, 3>() - j_origin).norm(), 1e-9 * j_origin.norm());
}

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
