// Interfaces: RBE2 ties move rigidly, RBE3 carries loads without stiffening, and bad
// selections are reported by interface name.
#include "io/error.h"
#include "mesh/assembly.h"
#include "mesh/interface.h"
#include "tests/support/box_mesh.h"

#include <gtest/gtest.h>
#include <Eigen/SparseCholesky>

#include <random>

namespace shimmy::mesh {
namespace {

constexpr double k_len = 0.6, k_h = 0.06;

VolumeMesh beam() { return test::box_mesh(ElementType::tet10, Vector3(k_len, k_h, k_h), {8, 2, 2}); }

InterfaceSpec face_interface(const std::string& name, double x, Coupling coupling, std::array<bool, 6> dofs) {
  InterfaceSpec s;
  s.name = name;
  s.where = "test.toml:1";
  s.master = Vector3(x, k_h / 2, k_h / 2);
  s.dofs = dofs;
  s.coupling = coupling;
  s.selection.kind = SelectionKind::box;
  s.selection.box_min = Vector3(x - 1e-9, -1, -1);
  s.selection.box_max = Vector3(x + 1e-9, 1, 1);
  return s;
}

constexpr std::array<bool, 6> k_all = {true, true, true, true, true, true};
constexpr std::array<bool, 6> k_translations = {true, true, true, false, false, false};

/// Solves K_hat u_hat = T^T f with the listed independent DOFs fixed; returns u = T u_hat.
Vector solve_coupled(const SparseMatrix& k, const CouplingTransform& c, const Vector& f_fe, const Vector& f_hat,
                     const std::vector<Index>& fixed_hat) {
  const SparseMatrix k_hat = SparseMatrix(c.T.transpose()) * k * c.T;
  Vector rhs = SparseMatrix(c.T.transpose()) * f_fe + f_hat;
  std::vector<bool> fixed(static_cast<std::size_t>(k_hat.rows()), false);
  for (Index d : fixed_hat) fixed[static_cast<std::size_t>(d)] = true;
  std::vector<int> map(fixed.size(), -1);
  int n = 0;
  for (std::size_t d = 0; d < fixed.size(); ++d) {
    if (!fixed[d]) map[d] = n++;
  }
  std::vector<Eigen::Triplet<double>> t;
  for (Index j = 0; j < k_hat.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(k_hat, j); it; ++it) {
      if (map[static_cast<std::size_t>(it.row())] >= 0 && map[static_cast<std::size_t>(j)] >= 0) {
        t.emplace_back(map[static_cast<std::size_t>(it.row())], map[static_cast<std::size_t>(j)], it.value());
      }
    }
  }
  Eigen::SparseMatrix<double> kr(n, n);
  kr.setFromTriplets(t.begin(), t.end());
  Eigen::VectorXd r(n);
  for (std::size_t d = 0; d < fixed.size(); ++d) {
    if (map[d] >= 0) r[map[d]] = rhs[static_cast<Index>(d)];
  }
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(kr);
  EXPECT_EQ(solver.info(), Eigen::Success);
  const Eigen::VectorXd x = solver.solve(r);
  Vector u_hat = Vector::Zero(k_hat.rows());
  for (std::size_t d = 0; d < fixed.size(); ++d) {
    if (map[d] >= 0) u_hat[static_cast<Index>(d)] = x[map[d]];
  }
  return c.T * u_hat;
}

TEST(Interfaces, Rbe2SlavesMoveRigidlyWithTheMaster) {
  const VolumeMesh m = beam();
  const auto itfs = build_interfaces(m, {face_interface("root", 0.0, Coupling::rbe2, k_all)});
  ASSERT_EQ(itfs.size(), 1u);
  EXPECT_EQ(itfs[0].nodes.size(), test::nodes_on_plane(m, 0, 0.0).size());
  const CouplingTransform c = build_coupling(m, itfs);
  EXPECT_EQ(c.n_independent(), m.n_dofs() - 3 * static_cast<Index>(itfs[0].nodes.size()) + 6);
  EXPECT_EQ(c.boundary.size(), 6u);
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  Vector u_hat(c.n_independent());
  for (Index i = 0; i < u_hat.size(); ++i) u_hat[i] = normal(rng);
  const Vector u = c.T * u_hat;
  Eigen::Matrix<double, 6, 1> master;
  for (int j = 0; j < 6; ++j) master[j] = u_hat[c.master_offset[0] + j];
  for (Index node : itfs[0].nodes) {
    const Vector3 expected = rigid_map(m.nodes.col(node) - itfs[0].spec.master) * master;
    EXPECT_LT((u.segment<3>(3 * node) - expected).norm(), 1e-14);
  }
}

TEST(Interfaces, Rbe2ClampThroughAFixedMasterEqualsADirectClamp) {
  const VolumeMesh m = beam();
  const FeMatrices fe = assemble(m, Material{}, {.progress = false});
  Vector f = Vector::Zero(m.n_dofs());
  const auto tip = test::nodes_on_plane(m, 0, k_len);
  for (Index node : tip) f[3 * node + 1] = 100.0 / static_cast<double>(tip.size());

  const auto itfs = build_interfaces(m, {face_interface("root", 0.0, Coupling::rbe2, k_all)});
  const CouplingTransform c = build_coupling(m, itfs);
  std::vector<Index> fixed;
  for (int j = 0; j < 6; ++j) fixed.push_back(c.master_offset[0] + j);
  const Vector u_rbe2 = solve_coupled(fe.stiffness, c, f, Vector::Zero(c.n_independent()), fixed);

  const CouplingTransform none = build_coupling(m, {});
  std::vector<Index> clamped;
  for (Index node : test::nodes_on_plane(m, 0, 0.0)) {
    for (int i = 0; i < 3; ++i) clamped.push_back(3 * node + i);
  }
  const Vector u_direct = solve_coupled(fe.stiffness, none, f, Vector::Zero(none.n_independent()), clamped);
  EXPECT_GT(u_direct.cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((u_rbe2 - u_direct).cwiseAbs().maxCoeff(), 1e-10 * u_direct.cwiseAbs().maxCoeff());
}

TEST(Interfaces, Rbe3CarriesTheLoadWithoutStiffening) {
  const VolumeMesh m = beam();
  const FeMatrices fe = assemble(m, Material{}, {.progress = false});
  std::vector<Index> clamped;
  for (Index node : test::nodes_on_plane(m, 0, 0.0)) {
    for (int i = 0; i < 3; ++i) clamped.push_back(3 * node + i);
  }
  const double load = 250.0;

  // (a) force on the RBE3 master at the tip-face centre.
  const auto rbe3 = build_interfaces(m, {face_interface("tip", k_len, Coupling::rbe3, k_translations)});
  const CouplingTransform c3 = build_coupling(m, rbe3);
  EXPECT_EQ(c3.n_independent(), m.n_dofs());  // 3 slave DOFs traded for 3 master DOFs
  Vector f_hat = Vector::Zero(c3.n_independent());
  f_hat[c3.master_offset[0] + 1] = load;
  // Fixed DOFs are FE DOFs; none of the clamped ones is an RBE3 dependent DOF here.
  std::vector<Index> fixed_hat;
  for (Index d : clamped) {
    const auto it = std::find(c3.free_fe_dofs.begin(), c3.free_fe_dofs.end(), d);
    ASSERT_NE(it, c3.free_fe_dofs.end());
    fixed_hat.push_back(it - c3.free_fe_dofs.begin());
  }
  const Vector u_rbe3 = solve_coupled(fe.stiffness, c3, Vector::Zero(m.n_dofs()), f_hat, fixed_hat);

  // (b) the same load spread as W^T F on the tip nodes of the uncoupled part.
  const CouplingTransform none = build_coupling(m, {});
  Vector f = Vector::Zero(m.n_dofs());
  for (std::size_t s = 0; s < rbe3[0].nodes.size(); ++s)
    f[3 * rbe3[0].nodes[s] + 1] = load * rbe3[0].weights[static_cast<Index>(s)];
  const Vector u_plain = solve_coupled(fe.stiffness, none, f, Vector::Zero(none.n_independent()), clamped);
  EXPECT_LT((u_rbe3 - u_plain).cwiseAbs().maxCoeff(), 1e-10 * u_plain.cwiseAbs().maxCoeff());

  // The master moves with the weighted mean of its patch (master at the patch centroid).
  Vector3 mean = Vector3::Zero();
  for (std::size_t s = 0; s < rbe3[0].nodes.size(); ++s)
    mean += rbe3[0].weights[static_cast<Index>(s)] * u_rbe3.segment<3>(3 * rbe3[0].nodes[s]);
  // (c) a rigid RBE2 tip stiffens the beam: smaller deflection under the same load.
  const auto rbe2 = build_interfaces(m, {face_interface("tip", k_len, Coupling::rbe2, k_all)});
  const CouplingTransform c2 = build_coupling(m, rbe2);
  Vector f2 = Vector::Zero(c2.n_independent());
  f2[c2.master_offset[0] + 1] = load;
  std::vector<Index> fixed2;
  for (Index d : clamped)
    fixed2.push_back(std::find(c2.free_fe_dofs.begin(), c2.free_fe_dofs.end(), d) - c2.free_fe_dofs.begin());
  const Vector u_rbe2 = solve_coupled(fe.stiffness, c2, Vector::Zero(m.n_dofs()), f2, fixed2);
  Vector3 mean2 = Vector3::Zero();
  for (Index node : rbe2[0].nodes) mean2 += u_rbe2.segment<3>(3 * node) / static_cast<double>(rbe2[0].nodes.size());
  EXPECT_LT(mean2[1], mean[1]);
  EXPECT_GT(mean2[1], 0.9 * mean[1]);  // but only slightly for a slender beam
}

TEST(Interfaces, SelectionMatchingNoNodeIsAnErrorNamingTheInterface) {
  const VolumeMesh m = beam();
  InterfaceSpec s = face_interface("hub", 5.0, Coupling::rbe2, k_all);
  try {
    (void)build_interfaces(m, {s});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'hub'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("matches no"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.toml:1"), std::string::npos) << e.what();
  }
}

TEST(Interfaces, SingleNodeCannotCarryRotations) {
  const VolumeMesh m = beam();
  InterfaceSpec s;
  s.name = "pin";
  s.where = "test.toml:9";
  s.master = Vector3(0, 0, 0);
  s.dofs = k_all;
  s.selection.kind = SelectionKind::sphere;
  s.selection.radius = 1e-6;
  try {
    (void)build_interfaces(m, {s});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot carry"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'pin'"), std::string::npos) << e.what();
  }
}

TEST(Interfaces, NamedNodeSetSelectsExactlyItsNodes) {
  VolumeMesh m = beam();
  m.node_sets["ROOT"] = test::nodes_on_plane(m, 0, 0.0);
  InterfaceSpec s = face_interface("root", 0.0, Coupling::rbe2, k_all);
  s.selection = Selection{};
  s.selection.kind = SelectionKind::node_set;
  s.selection.node_set = "ROOT";
  const auto itfs = build_interfaces(m, {s});
  EXPECT_EQ(itfs[0].nodes, m.node_sets["ROOT"]);
  // Deck set names are case-insensitive: "root" is ROOT...
  s.selection.node_set = "root";
  EXPECT_EQ(build_interfaces(m, {s})[0].nodes, m.node_sets["ROOT"]);
  // ...unless two sets differ only in case: then only the exact name selects.
  m.node_sets["Root"] = test::nodes_on_plane(m, 0, k_len);
  EXPECT_THROW((void)build_interfaces(m, {s}), InputError);
  s.selection.node_set = "Root";
  EXPECT_EQ(build_interfaces(m, {s})[0].nodes, m.node_sets["Root"]);
  m.node_sets.erase("Root");
  s.selection.node_set = "TIP";
  try {
    (void)build_interfaces(m, {s});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("node set 'TIP' is not in"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ROOT"), std::string::npos) << e.what();
  }
}

TEST(Interfaces, CylinderSelectionTakesTheBoreSurface) {
  // A square bar has no bore; select its four long edges by a cylinder through them.
  const VolumeMesh m = beam();
  InterfaceSpec s = face_interface("edges", 0.0, Coupling::rbe3, k_all);
  s.selection = Selection{};
  s.selection.kind = SelectionKind::cylinder;
  s.selection.center = Vector3(0, k_h / 2, k_h / 2);
  s.selection.axis = Vector3::UnitX();
  s.selection.radius = k_h / std::sqrt(2.0);
  s.selection.tolerance = 1e-9;
  s.selection.axial_min = 0.1;
  s.selection.axial_max = 0.5;
  s.master = Vector3(0.3, k_h / 2, k_h / 2);
  const auto itfs = build_interfaces(m, {s});
  for (Index node : itfs[0].nodes) {
    const Vector3 x = m.nodes.col(node);
    EXPECT_NEAR((Vector3(0, x[1], x[2]) - Vector3(0, k_h / 2, k_h / 2)).norm(), k_h / std::sqrt(2.0), 1e-9);
    EXPECT_GE(x[0], 0.1 - 1e-12);
    EXPECT_LE(x[0], 0.5 + 1e-12);
  }
  // Tet10 nodes every 0.0375 m along each edge: x = 0.1125 ... 0.4875, 11 per edge.
  EXPECT_EQ(itfs[0].nodes.size(), 4u * 11u);
}

TEST(Interfaces, OverlappingPatchesAreRejected) {
  const VolumeMesh m = beam();
  try {
    (void)build_interfaces(
        m, {face_interface("a", 0.0, Coupling::rbe2, k_all), face_interface("b", 0.0, Coupling::rbe3, k_all)});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already ties"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace shimmy::mesh
