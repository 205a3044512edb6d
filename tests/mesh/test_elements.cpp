// Element kernels: shape-function identities, the patch test, rigid-body null space.
#include "io/error.h"
#include "mesh/assembly.h"
#include "mesh/shape_functions.h"
#include "mesh/volume_mesh.h"
#include "tests/support/box_mesh.h"

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <Eigen/SparseCholesky>

namespace shimmy::mesh {
namespace {

const ElementType k_all_types[] = {ElementType::tet4, ElementType::tet10, ElementType::hex8, ElementType::hex20,
                                   ElementType::hex20r};

template <class Shape>
void check_shape(ElementType type) {
  constexpr int n = Shape::n;
  ShapeValues<n> values;
  ShapeGradients<n> grads;
  // Kronecker property at the nodes.
  for (int a = 0; a < n; ++a) {
    Shape::eval(reference_node(type, a), values, grads);
    for (int b = 0; b < n; ++b) EXPECT_NEAR(values[b], a == b ? 1.0 : 0.0, 1e-14) << element_name(type) << a << b;
  }
  // Partition of unity, linear completeness and gradients against central differences.
  const Eigen::Vector3d x(0.21, 0.17, 0.33);
  Shape::eval(x, values, grads);
  EXPECT_NEAR(values.sum(), 1.0, 1e-14);
  Eigen::Vector3d interpolated = Eigen::Vector3d::Zero();
  for (int a = 0; a < n; ++a) interpolated += values[a] * reference_node(type, a);
  EXPECT_NEAR((interpolated - x).norm(), 0.0, 1e-14);
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    ShapeValues<n> plus;
    ShapeValues<n> minus;
    ShapeGradients<n> unused;
    Eigen::Vector3d xp = x;
    Eigen::Vector3d xm = x;
    xp[j] += h;
    xm[j] -= h;
    Shape::eval(xp, plus, unused);
    Shape::eval(xm, minus, unused);
    const ShapeValues<n> fd = (plus - minus) / (2 * h);
    EXPECT_LT((fd - grads.col(j)).cwiseAbs().maxCoeff(), 1e-8) << element_name(type) << " direction " << j;
  }
}

TEST(ShapeFunctions, InterpolateAndDifferentiateCorrectly) {
  check_shape<Tet4Shape>(ElementType::tet4);
  check_shape<Tet10Shape>(ElementType::tet10);
  check_shape<Hex8Shape>(ElementType::hex8);
  check_shape<Hex20Shape>(ElementType::hex20);
}

// Seams and pieces: a sound mesh has neither; a copy of a node within the tolerance is one
// pair, wherever it falls among the search's cells; a shifted copy of the mesh is a second
// piece until a tie joins them.
TEST(MeshTopology, CoincidentNodesAndConnectedPieces) {
  for (ElementType type : k_all_types) {
    SCOPED_TRACE(element_name(type));
    VolumeMesh m = test::box_mesh(type, Vector3(1.0, 0.8, 0.6), {3, 3, 3}, 0.25, 7);
    const double tol = 1e-6;
    EXPECT_EQ(coincident_nodes(m, tol).pairs, 0);
    const auto one = connected_pieces(m);
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(one[0].elements, m.n_elements());
    const Index n = m.n_nodes();
    for (const Index k : {Index{0}, n / 2, n - 1}) {
      for (const double d : {0.5 * tol, 0.999 * tol, 1.5 * tol}) {
        VolumeMesh c = m;
        c.nodes.conservativeResize(3, n + 1);
        c.nodes.col(n) = m.nodes.col(k) + Vector3(d, -0.3 * d, 0.2 * d).normalized() * d;
        const CoincidentNodes seam = coincident_nodes(c, tol);
        EXPECT_EQ(seam.pairs, d <= tol ? 1 : 0) << "node " << k << " at " << d;
        if (seam.pairs == 1) {
          EXPECT_EQ(seam.first, std::min(k, n));
          EXPECT_EQ(seam.second, n);
          EXPECT_NEAR(seam.distance, d, 1e-15);
        }
      }
    }
    // A second copy of the mesh, 2 m along x.
    VolumeMesh two = m;
    two.nodes.conservativeResize(3, 2 * n);
    two.nodes.rightCols(n) = m.nodes.colwise() + Vector3(2.0, 0.0, 0.0);
    ElementBlock copy = m.blocks.front();
    copy.connectivity.array() += n;
    two.blocks.push_back(copy);
    const auto apart = connected_pieces(two);
    ASSERT_EQ(apart.size(), 2u);
    EXPECT_EQ(apart[0].elements, m.n_elements());
    EXPECT_EQ(apart[1].elements, m.n_elements());
    // A tie joins them where it holds each at three nodes not on one line: not at one node
    // of each, nor at two (a line each piece could turn about).
    const Index a = 0, b = n / 2, c = n - 1;
    EXPECT_EQ(connected_pieces(two, {{a, b, c, a + n, b + n, c + n}}).size(), 1u);
    EXPECT_EQ(connected_pieces(two, {{a, a + n}}).size(), 2u);
    EXPECT_EQ(connected_pieces(two, {{a, c, a + n, c + n}}).size(), 2u);
    EXPECT_EQ(connected_pieces(two, {{a, b, c, a + n}}).size(), 2u);
    EXPECT_EQ(coincident_nodes(two, tol).pairs, 0);
  }
}

// Patch test: boundary nodes follow u = a + B x; interior nodes must follow it exactly.
TEST(PatchTest, ConstantStrainIsReproducedExactlyForEveryElementType) {
  Eigen::Matrix3d b;
  b << 1.0e-3, 2.0e-4, -3.0e-4, 5.0e-4, -7.0e-4, 1.1e-3, -2.0e-4, 4.0e-4, 9.0e-4;
  const Eigen::Vector3d a(1e-4, -2e-4, 3e-4);
  for (ElementType type : k_all_types) {
    const VolumeMesh m = test::box_mesh(type, Vector3(1.0, 0.8, 0.6), {3, 3, 3}, 0.25, 7);
    const Material steel{"steel", 2.1e11, 0.3, 7800.0};
    const FeMatrices fe = assemble(m, steel, {.progress = false});
    const auto on_boundary = boundary_nodes(m);
    const Index n_dof = m.n_dofs();
    Vector exact(n_dof);
    for (Index i = 0; i < m.n_nodes(); ++i) exact.segment<3>(3 * i) = a + b * m.nodes.col(i);
    std::vector<Index> interior;
    std::vector<Index> map(static_cast<std::size_t>(n_dof), -1);
    for (Index d = 0; d < n_dof; ++d) {
      if (!on_boundary[static_cast<std::size_t>(d / 3)]) {
        map[static_cast<std::size_t>(d)] = static_cast<Index>(interior.size());
        interior.push_back(d);
      }
    }
    ASSERT_FALSE(interior.empty());
    // K_ii u_i = -K_ib u_b
    std::vector<Eigen::Triplet<double>> t;
    Vector rhs = Vector::Zero(static_cast<Index>(interior.size()));
    for (Index j = 0; j < n_dof; ++j) {
      for (SparseMatrix::InnerIterator it(fe.stiffness, j); it; ++it) {
        const Index r = map[static_cast<std::size_t>(it.row())];
        if (r < 0) continue;
        const Index c = map[static_cast<std::size_t>(j)];
        if (c >= 0) {
          t.emplace_back(static_cast<int>(r), static_cast<int>(c), it.value());
        } else {
          rhs[r] -= it.value() * exact[j];
        }
      }
    }
    Eigen::SparseMatrix<double> kii(static_cast<Index>(interior.size()), static_cast<Index>(interior.size()));
    kii.setFromTriplets(t.begin(), t.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(kii);
    ASSERT_EQ(solver.info(), Eigen::Success) << element_name(type);
    const Vector ui = solver.solve(rhs);
    double err = 0.0;
    for (std::size_t k = 0; k < interior.size(); ++k)
      err = std::max(err, std::abs(ui[static_cast<Index>(k)] - exact[interior[k]]));
    EXPECT_LT(err, 1e-12 * exact.cwiseAbs().maxCoeff() * 1e3) << element_name(type);
    // The stresses are constant: K u_exact vanishes at interior DOFs (no residual forces).
    const Vector f = fe.stiffness * exact;
    double fmax = 0.0;
    for (Index d : interior) fmax = std::max(fmax, std::abs(f[d]));
    EXPECT_LT(fmax, 1e-9 * f.cwiseAbs().maxCoeff()) << element_name(type);
  }
}

// A free part has exactly six zero-energy modes: the rigid-body motions.
TEST(RigidBodyModes, FreeStiffnessHasExactlySixZeroEigenvalues) {
  for (ElementType type : k_all_types) {
    const VolumeMesh m = test::box_mesh(type, Vector3(1.0, 0.5, 0.4), {2, 2, 2}, 0.2, 3);
    const FeMatrices fe = assemble(m, Material{}, {.progress = false});
    const Eigen::MatrixXd k = Eigen::MatrixXd(fe.stiffness);
    EXPECT_LT((k - k.transpose()).cwiseAbs().maxCoeff(), 1e-12 * k.cwiseAbs().maxCoeff());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(k);
    const auto& ev = eig.eigenvalues();
    const double scale = ev.maxCoeff();
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(ev[i]), 1e-10 * scale) << element_name(type) << " mode " << i;
    EXPECT_GT(ev[6], 1e-6 * scale) << element_name(type) << ": spurious zero-energy mode";
    // and M is positive definite with total mass rho V per direction
    const Eigen::MatrixXd mm = Eigen::MatrixXd(fe.mass);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> meig(mm);
    EXPECT_GT(meig.eigenvalues().minCoeff(), 0.0) << element_name(type);
    EXPECT_NEAR(fe.lumped_mass.sum() / 3.0, 7860.0 * 0.2, 1e-9 * 7860.0);
    EXPECT_GT(fe.lumped_mass.minCoeff(), 0.0) << element_name(type) << ": HRZ lumping must stay positive";
  }
}

TEST(Assembly, InvertedElementIsReportedWithItsLabelAndFile) {
  VolumeMesh m = test::box_mesh(ElementType::tet4, Vector3(1, 1, 1), {1, 1, 1});
  m.source = "inverted.inp";
  std::swap(m.blocks[0].connectivity(1, 2), m.blocks[0].connectivity(2, 2));
  try {
    (void)assemble(m, Material{}, {.progress = false});
    FAIL() << "an inverted element was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("inverted.inp"), std::string::npos) << msg;
    EXPECT_NE(msg.find("element 3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("inverted"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace shimmy::mesh
