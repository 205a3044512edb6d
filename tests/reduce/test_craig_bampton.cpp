// Craig-Bampton reduction: exact Schur complement, orthogonality, rigid-body removal,
// convergence from above, momentum-free elastic modes, invariants against nodal sums, and
// CalculiX references (clamped-face frequencies and the stiffness ccx stores).
#include "io/check.h"
#include "io/error.h"
#include "mesh/assembly.h"
#include "mesh/fe_model.h"
#include "mesh/inp_writer.h"
#include "mesh/mass_properties.h"
#include "reduce/craig_bampton.h"
#include "reduce/invariants.h"
#include "reduce/modes_file.h"
#include "tests/support/box_mesh.h"
#include "tests/support/calculix.h"
#include "tests/support/modal.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

namespace shimmy::reduce {
namespace {

using mesh::Coupling;
using mesh::ElementType;

constexpr double k_len = 0.6, k_h = 0.06;
constexpr std::array<bool, 6> k_all = {true, true, true, true, true, true};

mesh::InterfaceSpec face(const std::string& name, double x, Coupling coupling) {
  mesh::InterfaceSpec s;
  s.name = name;
  s.where = "test";
  s.master = Vector3(x, k_h / 2, k_h / 2);
  s.dofs = k_all;
  s.coupling = coupling;
  s.selection.kind = mesh::SelectionKind::box;
  s.selection.box_min = Vector3(x - 1e-9, -1, -1);
  s.selection.box_max = Vector3(x + 1e-9, 1, 1);
  return s;
}

mesh::FeModel beam_model(const std::vector<mesh::InterfaceSpec>& specs,
                         const mesh::AssemblyOptions& options = {.progress = false},
                         std::array<int, 3> cells = {8, 2, 2}) {
  mesh::FeModel m;
  m.part_name = "beam";
  m.mesh = test::box_mesh(ElementType::tet10, Vector3(k_len, k_h, k_h), cells, 0.1, 9);
  m.material = mesh::Material{"steel", 2e11, 0.3, 7860};
  m.matrices = mesh::assemble(m.mesh, m.material, options);
  m.interfaces = mesh::build_interfaces(m.mesh, specs);
  m.coupling = mesh::build_coupling(m.mesh, m.interfaces);
  m.mass = mesh::mass_properties(m.mesh.nodes, m.matrices.mass);
  return m;
}

/// Dense K_hat = T^T K T and the Schur complement onto the boundary DOFs.
Matrix dense_schur(const SparseMatrix& k, const mesh::CouplingTransform& c) {
  const Matrix t = Matrix(c.T);
  const Matrix k_hat = t.transpose() * Matrix(k) * t;
  std::vector<bool> is_b(static_cast<std::size_t>(k_hat.rows()), false);
  for (Index b : c.boundary) is_b[static_cast<std::size_t>(b)] = true;
  std::vector<Index> bi;
  std::vector<Index> ii;
  for (Index d = 0; d < k_hat.rows(); ++d) (is_b[static_cast<std::size_t>(d)] ? bi : ii).push_back(d);
  bi = c.boundary;  // boundary order
  const Matrix kbb = k_hat(bi, bi);
  const Matrix kbi = k_hat(bi, ii);
  const Matrix kii = k_hat(ii, ii);
  return kbb - kbi * kii.ldlt().solve(kbi.transpose());
}

TEST(CraigBampton, PartitionGivesTheBlocksOfTheCoupledMatrices) {
  // An RBE2 holding translations only (its rotations become internal master DOFs) and an
  // RBE3 (whose dependent DOFs spread over the whole patch): every block against the dense
  // T^T K T and T^T M T.
  mesh::InterfaceSpec root = face("root", 0.0, Coupling::rbe2);
  root.dofs = {true, true, true, false, false, false};
  const auto model = beam_model({root, face("tip", k_len, Coupling::rbe3)});
  const PartitionedMatrices blocks = partition(model);
  const auto& c = model.coupling;
  const Matrix t = Matrix(c.T);
  std::vector<Index> internal;
  std::vector<bool> is_b(static_cast<std::size_t>(t.cols()), false);
  for (Index b : c.boundary) is_b[static_cast<std::size_t>(b)] = true;
  for (Index d = 0; d < t.cols(); ++d) {
    if (!is_b[static_cast<std::size_t>(d)]) internal.push_back(d);
  }
  ASSERT_EQ(blocks.internal, internal);
  for (const auto& [fe, ii, ib, bb] : {std::tuple{&model.matrices.stiffness, &blocks.k_ii, &blocks.k_ib, &blocks.k_bb},
                                       std::tuple{&model.matrices.mass, &blocks.m_ii, &blocks.m_ib, &blocks.m_bb}}) {
    const Matrix hat = t.transpose() * Matrix(*fe) * t;
    const double scale = hat.norm();
    const Matrix ii_full = Matrix(SparseMatrix(ii->selfadjointView<Eigen::Lower>()));
    EXPECT_LT((ii_full - hat(internal, internal)).norm(), 1e-13 * scale);
    EXPECT_LT((Matrix(*ib) - hat(internal, c.boundary)).norm(), 1e-13 * scale);
    EXPECT_LT((*bb - hat(c.boundary, c.boundary)).norm(), 1e-13 * scale);
    // Stored as a lower triangle, columns sorted, no duplicates.
    for (Index j = 0; j < ii->outerSize(); ++j) {
      Index last = -1;
      for (SparseMatrix::InnerIterator it(*ii, j); it; ++it) {
        EXPECT_GE(it.row(), j);
        EXPECT_GT(it.row(), last);
        last = it.row();
      }
    }
  }
}

// The same clamped beam 1 km along x: the boundary holds it as well. The check that it does
// took the rigid motions about the origin, where rotations are nearly translations at 1 km,
// and called the clamped part "free in a rotation about the axis (0, 0, 1)".
TEST(CraigBampton, APartFarFromTheOriginIsHeldByItsBoundaryAsNearIt) {
  const ModeSet near =
      craig_bampton(beam_model({face("root", 0.0, Coupling::rbe2)}), {.n_fixed_modes = 4, .progress = false});
  const Vector3 offset(1000.0, 0.0, 0.0);
  mesh::FeModel far = beam_model({face("root", 0.0, Coupling::rbe2)});
  far.mesh.nodes = far.mesh.nodes.colwise() + offset;
  far.interfaces = mesh::build_interfaces(far.mesh, {face("root", offset[0], Coupling::rbe2)});
  far.coupling = mesh::build_coupling(far.mesh, far.interfaces);
  far.mass = mesh::mass_properties(far.mesh.nodes, far.matrices.mass);
  const ModeSet moved = craig_bampton(far, {.n_fixed_modes = 4, .progress = false});
  ASSERT_EQ(moved.fixed_interface_hz.size(), near.fixed_interface_hz.size());
  for (Index k = 0; k < near.fixed_interface_hz.size(); ++k)
    EXPECT_NEAR(moved.fixed_interface_hz[k], near.fixed_interface_hz[k], 1e-6 * near.fixed_interface_hz[k]) << k;
}

TEST(CraigBampton, MassBlocksGivenAfterTheFactorGiveTheSameModeSet) {
  // The stage partitions K alone, factors K_ii, and only then reads M for its blocks (with a
  // shift, before the factorisation of K_ii - sigma M_ii).
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe3)});
  const PartitionedMatrices all = partition(model);
  const PartitionedMatrices k_only = partition(model, PartitionBlocks::stiffness);
  const PartitionedMatrices m_only = partition(model, PartitionBlocks::mass);
  EXPECT_EQ(k_only.m_ii.rows(), 0);
  EXPECT_EQ(m_only.k_ii.rows(), 0);
  EXPECT_EQ(Matrix(m_only.m_ii), Matrix(all.m_ii));
  EXPECT_EQ(Matrix(k_only.k_ii), Matrix(all.k_ii));
  const ModeSet first = craig_bampton(model, {.n_fixed_modes = 6, .progress = false});
  for (const double shift : {0.0, 0.5 * first.fixed_interface_hz[0]}) {
    const ReduceOptions o{.n_fixed_modes = 6, .shift_hz = shift, .progress = false};
    const ModeSet whole = craig_bampton(model, o);
    int calls = 0;
    const ModeSet later = craig_bampton(model, partition(model, PartitionBlocks::stiffness), o, [&] {
      ++calls;
      return partition(model, PartitionBlocks::mass);
    });
    EXPECT_EQ(calls, 1);
    EXPECT_LT((later.m_cb - whole.m_cb).norm(), 1e-14 * whole.m_cb.norm()) << shift;
    EXPECT_LT((later.k_cb - whole.k_cb).norm(), 1e-14 * whole.k_cb.norm()) << shift;
    EXPECT_LT((later.omega2 - whole.omega2).norm(), 1e-14 * whole.omega2.norm()) << shift;
  }
  EXPECT_THROW((void)craig_bampton(model, partition(model, PartitionBlocks::stiffness), {.progress = false}),
               InternalError);
}

TEST(CraigBampton, GuyanStiffnessIsTheExactSchurComplement) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe3)});
  const ModeSet modes = craig_bampton(model, {.progress = false});
  ASSERT_EQ(modes.n_boundary, 12);
  const Matrix schur = dense_schur(model.matrices.stiffness, model.coupling);
  EXPECT_LT((modes.k_cb - schur).norm(), 1e-9 * schur.norm());
  // The study's convention with n_k = 0: boundary DOFs - 6 elastic modes for a free part.
  EXPECT_EQ(modes.n_modes(), 12 - 6);
  EXPECT_EQ(modes.rigid_omega2.size(), 6);
}

TEST(CraigBampton, ModeSetIsOrthonormalAndRigidVectorsCarryNoStrainEnergy) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe2)});
  const ModeSet modes = craig_bampton(model, {.n_fixed_modes = 6, .progress = false});
  ASSERT_EQ(modes.n_modes(), 12 + 6 - 6);
  const Matrix mpp = modes.psi.transpose() * (model.matrices.mass * modes.psi);
  const Matrix kpp = modes.psi.transpose() * (model.matrices.stiffness * modes.psi);
  EXPECT_LT((mpp - Matrix::Identity(modes.n_modes(), modes.n_modes())).cwiseAbs().maxCoeff(), 1e-9);
  const Matrix diag = modes.omega2.asDiagonal();
  EXPECT_LT((kpp - diag).cwiseAbs().maxCoeff(), 1e-9 * modes.omega2.maxCoeff());
  for (Index k = 0; k < modes.rigid_xi.cols(); ++k) {
    const double energy = modes.rigid_xi.col(k).dot(modes.k_cb * modes.rigid_xi.col(k));
    EXPECT_LT(std::abs(energy), 1e-9 * modes.omega2.minCoeff()) << "rigid vector " << k;
    EXPECT_GT(modes.rigid_projection[k], 0.999);
  }
  // Elastic modes of a free body carry no momentum: R^T M Psi = 0 (mean-axis conditions).
  const Matrix r = mesh::rigid_body_modes(model.mesh.nodes);
  const Matrix momentum = r.transpose() * (model.matrices.mass * modes.psi);
  EXPECT_LT(momentum.cwiseAbs().maxCoeff(), 1e-8 * std::sqrt(model.mass.mass));
  // Fixed-interface modes ascend.
  for (Index k = 1; k < modes.fixed_interface_hz.size(); ++k)
    EXPECT_LE(modes.fixed_interface_hz[k - 1], modes.fixed_interface_hz[k]);
}

TEST(CraigBampton, TheFullFreeFreeTableOfASlenderBarKeepsItsLowElasticModes) {
  // A 3 m bar of 20 mm square section: its first free-free bending mode (Euler-Bernoulli
  // 4.730^2 / (2 pi L^2) sqrt(E I / (rho A)) = 11.5 Hz) lies far below 1e-8 of the
  // element scale max K_ii / M_ii, the fraction below which the full solve had called
  // eigenvalues rigid: it found 10 "rigid-body" values and refused (the nose gear's piston,
  // at 504 Hz, found 16).
  const double length = 3.0, h = 0.02;
  mesh::FeModel m;
  m.part_name = "bar";
  m.mesh = test::box_mesh(ElementType::tet10, Vector3(length, h, h), {60, 1, 1}, 0.0, 1);
  m.material = mesh::Material{"steel", 2e11, 0.3, 7860};
  m.matrices = mesh::assemble(m.mesh, m.material, {.progress = false});
  mesh::InterfaceSpec root = face("root", 0.0, Coupling::rbe2);
  root.master = Vector3(0.0, h / 2, h / 2);
  m.interfaces = mesh::build_interfaces(m.mesh, {root});
  m.coupling = mesh::build_coupling(m.mesh, m.interfaces);
  m.mass = mesh::mass_properties(m.mesh.nodes, m.matrices.mass);
  const double euler_bernoulli =
      4.730 * 4.730 / (2.0 * std::numbers::pi * length * length) * std::sqrt(2e11 * h * h / 12.0 / 7860.0);
  double scale = 0.0;
  for (Index i = 0; i < m.matrices.stiffness.rows(); ++i)
    scale = std::max(scale, m.matrices.stiffness.coeff(i, i) / m.matrices.mass.coeff(i, i));
  ASSERT_LT(std::pow(2.0 * std::numbers::pi * euler_bernoulli, 2), 1e-8 * scale) << "the bar tests nothing";
  const ModeSet modes = craig_bampton(m, {.n_fixed_modes = 4, .n_free_free = 4, .progress = false});
  ASSERT_EQ(modes.free_free_hz.size(), 4);
  // The two bending planes (equal sections) at the beam's frequency, to the mesh's accuracy.
  EXPECT_NEAR(modes.free_free_hz[0] / euler_bernoulli, 1.0, 0.03);
  EXPECT_NEAR(modes.free_free_hz[1] / modes.free_free_hz[0], 1.0, 1e-3);
}

TEST(CraigBampton, FreeFreeFrequenciesConvergeFromAboveWithFixedInterfaceModes) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2)});
  std::vector<bool> keep(static_cast<std::size_t>(model.mesh.n_dofs()), true);
  const test::Modes full = test::lowest_modes(model.matrices.stiffness, model.matrices.mass, keep, 10, -100.0);
  std::vector<double> exact;
  for (Index k = 6; k < 10; ++k) exact.push_back(full.frequency_hz(k));
  std::vector<double> previous(4, 1e300);
  for (int n_k : {4, 8, 16, 32}) {
    const ModeSet modes = craig_bampton(model, {.n_fixed_modes = n_k, .progress = false});
    const Vector f = modes.frequencies_hz();
    ASSERT_GE(f.size(), 4);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_GE(f[static_cast<Index>(k)], exact[k] * (1 - 1e-9)) << "n_k " << n_k << " mode " << k;
      EXPECT_LE(f[static_cast<Index>(k)], previous[k] * (1 + 1e-9)) << "n_k " << n_k << " mode " << k;
      previous[k] = f[static_cast<Index>(k)];
    }
  }
  for (std::size_t k = 0; k < 4; ++k) EXPECT_LT(previous[k] / exact[k] - 1.0, 1e-3) << "mode " << k;
  // The optional full free-free table equals the independent solve.
  const ModeSet with_full = craig_bampton(model, {.n_free_free = 4, .progress = false});
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(with_full.free_free_hz[static_cast<Index>(k)] / exact[k], 1.0, 1e-8);
}

/// The free steel block (20-node hexahedra, 4 x 4 x 80, 0.05 x 0.05 x 1 m) scaled by
/// `scale` in length, with one RBE2 interface of all six DOFs at x = 0.
mesh::FeModel block_model(double scale, ElementType type = ElementType::hex20, std::array<int, 3> cells = {80, 4, 4}) {
  mesh::FeModel m;
  m.part_name = "block";
  m.mesh = test::box_mesh(type, scale * Vector3(1.0, 0.05, 0.05), cells);
  m.material = mesh::Material{"steel", 2.1e11, 0.3, 7850};
  m.matrices = mesh::assemble(m.mesh, m.material, {.progress = false});
  mesh::InterfaceSpec end = face("end", 0.0, Coupling::rbe2);
  end.master = Vector3(0.0, 0.025, 0.025) * scale;
  end.selection.box_min = Vector3(-1e-9 * scale, -scale, -scale);
  end.selection.box_max = Vector3(1e-9 * scale, scale, scale);
  m.interfaces = mesh::build_interfaces(m.mesh, {end});
  m.coupling = mesh::build_coupling(m.mesh, m.interfaces);
  m.mass = mesh::mass_properties(m.mesh.nodes, m.matrices.mass);
  return m;
}

TEST(CraigBampton, OneFullInterfaceWithoutModesIsTheSixRigidMotionsAndNoElasticMode) {
  // Six constraint modes of one interface that holds all six DOFs are the six rigid motions:
  // the set has no elastic mode. Their eigenvalues are round-off (of either sign, 1e-5 to
  // 1e-4 1/s^2 here), which the set's own largest eigenvalue cannot tell from stiffness.
  const auto model = block_model(1.0);
  const ModeSet modes = craig_bampton(model, {.n_fixed_modes = 0, .progress = false});
  EXPECT_EQ(modes.n_modes(), 0) << "elastic " << modes.omega2.transpose();
  ASSERT_EQ(modes.rigid_omega2.size(), 6);
  for (Index k = 0; k < 6; ++k) EXPECT_GT(modes.rigid_projection[k], 0.999);
}

TEST(CraigBampton, FrequenciesDoNotDependOnThePartsSizeOrUnits) {
  // Lengths times s, same material: every eigenvalue scales as 1/s^2 exactly, so the
  // frequencies at s = 1e-3 (a 1 mm part, 1e5-1e6 Hz: the scale of a deck in mm-t-s) are
  // 1000 times those at s = 1. Both the reduced set and the full free-free solve, whose
  // rigid values must not leak into the table at either scale.
  const auto big = block_model(1.0, ElementType::tet10, {24, 2, 2});
  const auto small = block_model(1e-3, ElementType::tet10, {24, 2, 2});
  const ReduceOptions options{.n_fixed_modes = 8, .n_free_free = 4, .progress = false};
  const ModeSet a = craig_bampton(big, options);
  const ModeSet b = craig_bampton(small, options);
  ASSERT_EQ(a.n_modes(), b.n_modes());
  ASSERT_EQ(a.free_free_hz.size(), 4);
  ASSERT_EQ(b.free_free_hz.size(), 4);
  const Vector fa = a.frequencies_hz(), fb = b.frequencies_hz();
  for (Index k = 0; k < fa.size(); ++k) EXPECT_NEAR(fb[k] / (1e3 * fa[k]), 1.0, 1e-9) << "reduced mode " << k;
  for (Index k = 0; k < 4; ++k) {
    EXPECT_NEAR(b.free_free_hz[k] / (1e3 * a.free_free_hz[k]), 1.0, 1e-9) << "free-free mode " << k;
    // The free-free values bound the reduced set's from below (the full model is stiffer-free).
    EXPECT_LE(a.free_free_hz[k], fa[k] * (1 + 1e-9)) << k;
  }
  EXPECT_GT(a.free_free_hz[0], 10.0);  // an elastic mode, not a leaked rigid value
}

TEST(Invariants, EqualDirectNodalSums) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe2)});
  const ModeSet modes = craig_bampton(model, {.progress = false});
  const Vector m = node_masses(model);
  const Invariants inv = inertia_invariants(model.mesh.nodes, m, modes.psi);
  const Index n_m = modes.n_modes();
  double mass = 0;
  Vector3 s = Vector3::Zero();
  Matrix3 j = Matrix3::Zero();
  Matrix s_psi = Matrix::Zero(3, n_m);
  Matrix i_psi = Matrix::Zero(3, n_m);
  for (Index i = 0; i < model.mesh.n_nodes(); ++i) {
    const Vector3 x = model.mesh.nodes.col(i);
    mass += m[i];
    s += m[i] * x;
    j += m[i] * (x.squaredNorm() * Matrix3::Identity() - x * x.transpose());
    for (Index k = 0; k < n_m; ++k) {
      const Vector3 p = modes.psi.block<3, 1>(3 * i, k);
      s_psi.col(k) += m[i] * p;
      i_psi.col(k) += m[i] * x.cross(p);
    }
  }
  EXPECT_NEAR(inv.mass, 7860.0 * k_len * k_h * k_h, 1e-9);
  EXPECT_NEAR(inv.mass, mass, 1e-12);
  EXPECT_LT((inv.first_moment - s).norm(), 1e-12);
  EXPECT_LT((inv.first_moment / inv.mass - model.mass.center_of_mass).norm(), 1e-12);
  EXPECT_LT((inv.inertia - j).norm(), 1e-12 * j.norm());
  EXPECT_LT((inv.s_psi - s_psi).norm(), 1e-12 * (1 + s_psi.norm()));
  EXPECT_LT((inv.i_psi - i_psi).norm(), 1e-12 * (1 + i_psi.norm()));
  // J2_kl and J1_k against their definitions for one pair.
  const Index k = 0, l = n_m - 1;
  Matrix3 j1 = Matrix3::Zero();
  Matrix3 j2 = Matrix3::Zero();
  for (Index i = 0; i < model.mesh.n_nodes(); ++i) {
    const Matrix3 sx = skew(model.mesh.nodes.col(i));
    const Matrix3 sk = skew(modes.psi.block<3, 1>(3 * i, k));
    const Matrix3 sl = skew(modes.psi.block<3, 1>(3 * i, l));
    j1 += m[i] * (sx.transpose() * sk + sk.transpose() * sx);
    j2 += m[i] * sk.transpose() * sl;
  }
  EXPECT_LT((inv.j1[static_cast<std::size_t>(k)] - j1).norm(), 1e-12 * (1 + j1.norm()));
  EXPECT_LT((inv.j2[static_cast<std::size_t>(k * n_m + l)] - j2).norm(), 1e-12 * (1 + j2.norm()));
}

TEST(Invariants, ConsistentFormsEqualNodalSumsForALumpedMassAndTheBoxInertia) {
  // 12 modes: the consistent forms run in batches of 8 modes, so a remainder too.
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe2)});
  ReduceOptions options{.progress = false};
  options.n_fixed_modes = 6;
  const ModeSet modes = craig_bampton(model, options);
  ASSERT_EQ(modes.n_modes(), 12);
  const Index n_m = modes.n_modes();
  // (1) A diagonal (lumped) mass: the consistent forms are the nodal sums, term by term.
  const Vector m = node_masses(model);
  std::vector<Triplet> diagonal;
  for (Index i = 0; i < model.mesh.n_nodes(); ++i) {
    for (Index d = 0; d < 3; ++d) diagonal.emplace_back(3 * i + d, 3 * i + d, m[i]);
  }
  SparseMatrix lumped(model.mesh.n_dofs(), model.mesh.n_dofs());
  lumped.setFromTriplets(diagonal.begin(), diagonal.end());
  const Invariants sums = inertia_invariants(model.mesh.nodes, m, modes.psi);
  const Invariants forms = consistent_invariants(lumped, model.mesh.nodes, modes.psi);
  auto near = [](const auto& a, const auto& b) { return (a - b).norm() <= 1e-12 * (1.0 + b.norm()); };
  EXPECT_NEAR(forms.mass, sums.mass, 1e-12 * sums.mass);
  EXPECT_TRUE(near(forms.first_moment, sums.first_moment));
  EXPECT_TRUE(near(forms.inertia, sums.inertia));
  EXPECT_TRUE(near(forms.s_psi, sums.s_psi));
  EXPECT_TRUE(near(forms.i_psi, sums.i_psi));
  EXPECT_TRUE(near(forms.m_ee, sums.m_ee));
  for (Index k = 0; k < n_m; ++k) {
    EXPECT_TRUE(near(forms.j1[static_cast<std::size_t>(k)], sums.j1[static_cast<std::size_t>(k)])) << "J1 " << k;
    EXPECT_TRUE(near(forms.g[static_cast<std::size_t>(k)], sums.g[static_cast<std::size_t>(k)])) << "G " << k;
    for (Index l = 0; l < n_m; ++l) {
      const auto kl = static_cast<std::size_t>(k * n_m + l);
      EXPECT_TRUE(near(forms.j2[kl], sums.j2[kl])) << "J2 " << k << ", " << l;
    }
  }
  // (2) The consistent mass of straight-sided Tet10 integrates quadratic fields exactly:
  //     the box's mass and its inertia tensor about the origin in closed form.
  const Invariants exact = consistent_invariants(model.matrices.mass, model.mesh.nodes, modes.psi);
  const double rho = 7860.0, a = k_len, b = k_h, c = k_h;
  const double xx = a * a * a * b * c / 3, yy = a * b * b * b * c / 3, zz = a * b * c * c * c / 3;
  const double xy = a * a * b * b * c / 4, xz = a * a * b * c * c / 4, yz = a * b * b * c * c / 4;
  Matrix3 inertia;
  inertia << yy + zz, -xy, -xz, -xy, xx + zz, -yz, -xz, -yz, xx + yy;
  inertia *= rho;
  EXPECT_NEAR(exact.mass, rho * a * b * c, 1e-12 * rho * a * b * c);
  EXPECT_LT((exact.first_moment - rho * Vector3(a * a * b * c / 2, a * b * b * c / 2, a * b * c * c / 2)).norm(),
            1e-12 * exact.mass);
  EXPECT_LT((exact.inertia - inertia).norm(), 1e-12 * inertia.norm());
}

TEST(CraigBampton, SingularKiiNamesTheFreeMotion) {
  mesh::InterfaceSpec tip = face("tip", k_len, Coupling::rbe2);
  tip.dofs = {true, true, true, false, false, false};
  try {
    (void)craig_bampton(beam_model({tip}), {.progress = false});
    FAIL() << "a part held by translations at one point was reduced";
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("K_ii is singular"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rotation about the axis"), std::string::npos) << msg;
  }
  EXPECT_THROW((void)craig_bampton(beam_model({}), {.progress = false}), InputError);  // no boundary DOFs
  EXPECT_THROW((void)craig_bampton(beam_model({face("root", 0.0, Coupling::rbe2)}),
                                   {.n_fixed_modes = 1000000, .progress = false}),
               InputError);
}

TEST(CraigBampton, InnerMechanismNamesANodeOfTheLoosePiece) {
  // Two beams side by side, not touching; only the first is held. The whole part's rigid
  // motions are all held, so the up-front check passes and the factor finds the loose piece.
  mesh::FeModel m;
  m.part_name = "two";
  mesh::VolumeMesh a = test::box_mesh(ElementType::tet10, Vector3(k_len, k_h, k_h), {8, 2, 2}, 0.1, 9);
  const mesh::VolumeMesh b = test::box_mesh(ElementType::tet10, Vector3(k_len, k_h, k_h), {8, 2, 2}, 0.1, 3);
  const Index offset = a.n_nodes();
  a.nodes.conservativeResize(3, offset + b.n_nodes());
  a.nodes.rightCols(b.n_nodes()) = b.nodes.colwise() + Vector3(0.0, 2 * k_h, 0.0);
  for (Index k = 0; k < b.n_nodes(); ++k) a.node_ids.push_back(offset + k + 1);
  auto& block = a.blocks.front();
  const Index elements = block.size();
  block.connectivity.conservativeResize(Eigen::NoChange, elements + b.blocks.front().size());
  block.connectivity.rightCols(b.blocks.front().size()) = b.blocks.front().connectivity.array() + offset;
  for (Index e = 0; e < b.blocks.front().size(); ++e) block.ids.push_back(elements + e + 1);
  m.mesh = a;
  m.material = mesh::Material{"steel", 2e11, 0.3, 7860};
  m.matrices = mesh::assemble(m.mesh, m.material, {.progress = false});
  m.interfaces = mesh::build_interfaces(m.mesh, {face("root", 0.0, Coupling::rbe2)});
  m.interfaces.front().nodes.erase(std::remove_if(m.interfaces.front().nodes.begin(), m.interfaces.front().nodes.end(),
                                                  [&](Index n) { return n >= offset; }),
                                   m.interfaces.front().nodes.end());
  m.coupling = mesh::build_coupling(m.mesh, m.interfaces);
  m.mass = mesh::mass_properties(m.mesh.nodes, m.matrices.mass);
  auto expect_loose_node = [&](const mesh::FeModel& model, const char* what) {
    try {
      (void)craig_bampton(model, {.progress = false});
      ADD_FAILURE() << what << ": a part with a loose piece was reduced";
    } catch (const NumericalError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("not positive definite, first at node"), std::string::npos) << what << ": " << msg;
      // The node named belongs to the loose beam.
      const auto at = msg.find("at node ");
      ASSERT_NE(at, std::string::npos) << what << ": " << msg;
      EXPECT_GT(std::stol(msg.substr(at + 8)), offset) << what << ": " << msg;
    }
  };
  expect_loose_node(m, "in memory");
  // The same part through fe.h5, as shimmy-reduce sees it.
  const auto path = std::filesystem::temp_directory_path() / "shimmy-test-two-beams.fe.h5";
  io::Provenance provenance;
  provenance.program = "test";
  mesh::write_fe_file(path, m, provenance);
  expect_loose_node(mesh::read_fe_file(path), "read from fe.h5");
  std::filesystem::remove(path);
}

TEST(CraigBampton, AShiftInsideTheSpectrumGivesTheModesNearestIt) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2)});
  const ModeSet lowest = craig_bampton(model, {.n_fixed_modes = 8, .progress = false});
  const Vector& f = lowest.fixed_interface_hz;
  // Between f[3] and f[4], a little nearer f[4]: those two are the nearest.
  ASSERT_GT(f[4] - f[3], 1e-3 * f[4]);
  const double shift = 0.5 * (f[3] + f[4]) + 0.1 * (f[4] - f[3]);
  for (const Eigensolver solver : {Eigensolver::block_lanczos, Eigensolver::spectra}) {
    const ModeSet near =
        craig_bampton(model, {.n_fixed_modes = 3, .shift_hz = shift, .eigensolver = solver, .progress = false});
    ASSERT_EQ(near.fixed_interface_hz.size(), 3);
    const Vector& g = near.fixed_interface_hz;
    // The three nearest the shift in omega^2 (shift-invert), ascending.
    std::vector<double> expected(f.data(), f.data() + f.size());
    std::sort(expected.begin(), expected.end(),
              [&](double a, double b) { return std::abs(a * a - shift * shift) < std::abs(b * b - shift * shift); });
    expected.resize(3);
    std::sort(expected.begin(), expected.end());
    EXPECT_TRUE(std::find(expected.begin(), expected.end(), f[4]) != expected.end());
    for (Index k = 0; k < 3; ++k) EXPECT_NEAR(g[k], expected[static_cast<std::size_t>(k)], 1e-9 * g[k]) << k;
  }
}

TEST(CraigBampton, AShiftThatCannotGiveTheModesAskedForIsRefused) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2)});
  const ModeSet lowest = craig_bampton(model, {.n_fixed_modes = 4, .progress = false});
  const Vector& f = lowest.fixed_interface_hz;
  // --max-frequency wants every mode below it; a shift above some of them finds those
  // nearest itself (it kept none below the limit, with exit 0).
  EXPECT_THROW((void)craig_bampton(model, {.max_frequency_hz = f[2], .shift_hz = 1.5 * f[1], .progress = false}),
               InputError);
  // Below the lowest, the same modes as without a shift.
  const ModeSet plain = craig_bampton(model, {.max_frequency_hz = 1.01 * f[2], .progress = false});
  const ModeSet below =
      craig_bampton(model, {.max_frequency_hz = 1.01 * f[2], .shift_hz = 0.5 * f[0], .progress = false});
  ASSERT_GE(plain.fixed_interface_hz.size(), 3);
  ASSERT_EQ(below.fixed_interface_hz.size(), plain.fixed_interface_hz.size());
  for (Index k = 0; k < plain.fixed_interface_hz.size(); ++k)
    EXPECT_NEAR(below.fixed_interface_hz[k], plain.fixed_interface_hz[k], 1e-9 * plain.fixed_interface_hz[k]);
  // A shift far beyond the spectrum: the solver's modes are not all the part's modes in
  // their band (Sylvester's inertia counts them), which is a failure, not a mode set.
  for (const Eigensolver solver : {Eigensolver::block_lanczos, Eigensolver::spectra}) {
    EXPECT_THROW(
        (void)craig_bampton(model, {.n_fixed_modes = 3, .shift_hz = 1e12, .eigensolver = solver, .progress = false}),
        NumericalError);
  }
}

TEST(CraigBampton, BlockLanczosAndSpectraGiveTheSameModeSet) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe3)});
  const ModeSet block = craig_bampton(model, {.n_fixed_modes = 8, .progress = false});
  const ModeSet spectra =
      craig_bampton(model, {.n_fixed_modes = 8, .eigensolver = Eigensolver::spectra, .progress = false});
  ASSERT_EQ(block.fixed_interface_hz.size(), 8);
  ASSERT_EQ(spectra.fixed_interface_hz.size(), 8);
  for (Index k = 0; k < 8; ++k)
    EXPECT_NEAR(block.fixed_interface_hz[k], spectra.fixed_interface_hz[k], 1e-9 * spectra.fixed_interface_hz[k]) << k;
  ASSERT_EQ(block.n_modes(), spectra.n_modes());
  const Vector fb = block.frequencies_hz(), fs = spectra.frequencies_hz();
  for (Index k = 0; k < fb.size(); ++k) EXPECT_NEAR(fb[k], fs[k], 1e-9 * fs[k]) << k;
  // A frequency bound keeps exactly the modes below it.
  const double bound = 0.5 * (spectra.fixed_interface_hz[4] + spectra.fixed_interface_hz[5]);
  for (const Eigensolver solver : {Eigensolver::block_lanczos, Eigensolver::spectra}) {
    const ModeSet below = craig_bampton(model, {.max_frequency_hz = bound, .eigensolver = solver, .progress = false});
    ASSERT_EQ(below.fixed_interface_hz.size(), 5);
    EXPECT_NEAR(below.fixed_interface_hz[4], spectra.fixed_interface_hz[4], 1e-9 * spectra.fixed_interface_hz[4]);
  }
}

/// Writes the box mesh as a CalculiX deck with the node set ROOT (x = 0); `extra` follows
/// the material definitions.
void write_deck(const mesh::VolumeMesh& m, const std::filesystem::path& path, const std::string& extra) {
  mesh::VolumeMesh deck = m;
  deck.node_sets = {{"ROOT", test::nodes_on_plane(m, 0, 0.0)}};
  mesh::write_inp(
      deck, path,
      "*MATERIAL, NAME=STEEL\n*ELASTIC\n2.0e11, 0.3\n*DENSITY\n7860.\n*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n" +
          extra);
}

TEST(CalculixReference, FixedInterfaceFrequenciesEqualClampedFaceFrequencies) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2)}, {.tet10_mass_degree = 2, .progress = false});
  const ModeSet modes = craig_bampton(model, {.n_fixed_modes = 6, .progress = false});
  const auto dir = test::fresh_directory("ccx-clamped");
  write_deck(model.mesh, dir / "clamped.inp", "*BOUNDARY\nROOT, 1, 3\n*STEP\n*FREQUENCY\n6\n*END STEP\n");
  ASSERT_EQ(
      test::run(fmt::format("cd '{}' && OMP_NUM_THREADS=1 '{}' -i clamped > ccx.log 2>&1", dir.string(), SHIMMY_CCX)),
      0);
  const auto reference = test::read_ccx_frequencies(dir / "clamped.dat");
  ASSERT_EQ(reference.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_NEAR(modes.fixed_interface_hz[static_cast<Index>(k)] / reference[k], 1.0, 1e-5) << "mode " << k + 1;
  }
}

TEST(CalculixReference, GuyanStiffnessFromCcxMatrixStorageEqualsOurs) {
  const auto model = beam_model({face("root", 0.0, Coupling::rbe2), face("tip", k_len, Coupling::rbe3)});
  const ModeSet modes = craig_bampton(model, {.progress = false});
  const auto dir = test::fresh_directory("ccx-matrixstorage");
  write_deck(model.mesh, dir / "free.inp", "*STEP\n*FREQUENCY, SOLVER=MATRIXSTORAGE\n*END STEP\n");
  ASSERT_EQ(
      test::run(fmt::format("cd '{}' && OMP_NUM_THREADS=1 '{}' -i free > ccx.log 2>&1", dir.string(), SHIMMY_CCX)), 0);
  // .dof maps equation numbers to node.direction; .sti holds the upper triangle "row col value".
  std::vector<Index> dof_of_equation;
  {
    std::ifstream in(dir / "free.dof");
    std::string line;
    while (std::getline(in, line)) {
      const auto dot = line.find('.');
      dof_of_equation.push_back(3 * (std::stoll(line.substr(0, dot)) - 1) + (std::stoll(line.substr(dot + 1)) - 1));
    }
  }
  ASSERT_EQ(static_cast<Index>(dof_of_equation.size()), model.mesh.n_dofs());
  std::vector<Triplet> t;
  {
    std::ifstream in(dir / "free.sti");
    Index r = 0, c = 0;
    double v = 0;
    while (in >> r >> c >> v) {
      const auto a = static_cast<int>(dof_of_equation[static_cast<std::size_t>(r - 1)]);
      const auto b = static_cast<int>(dof_of_equation[static_cast<std::size_t>(c - 1)]);
      t.emplace_back(a, b, v);
      if (a != b) t.emplace_back(b, a, v);
    }
  }
  SparseMatrix k_ccx(model.mesh.n_dofs(), model.mesh.n_dofs());
  k_ccx.setFromTriplets(t.begin(), t.end());
  const Matrix schur_ccx = dense_schur(k_ccx, model.coupling);
  EXPECT_LT((modes.k_cb - schur_ccx).norm(), 1e-8 * schur_ccx.norm());
}

TEST(FrequencyTable, CheckFailsWhenAReferenceIsPerturbedOrMissing) {
  const FrequencyTable actual = {{"reduced_free_free", 1, 100.0}, {"reduced_free_free", 2, 250.0}};
  EXPECT_TRUE(compare_frequency_tables(actual, actual, 1e-9).empty());
  FrequencyTable perturbed = actual;
  perturbed[1].frequency_hz *= 1.0 + 1e-4;
  const auto drift = compare_frequency_tables(actual, perturbed, 1e-5);
  ASSERT_EQ(drift.size(), 1u);
  EXPECT_NE(drift[0].find("reduced_free_free mode 2"), std::string::npos) << drift[0];
  EXPECT_TRUE(compare_frequency_tables(actual, perturbed, 1e-3).empty());
  FrequencyTable more = actual;
  more.push_back({"reduced_free_free", 3, 400.0});
  const auto missing = compare_frequency_tables(actual, more, 1e-3);
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_NE(missing[0].find("missing"), std::string::npos);
}

TEST(Invariants, AMassThatNoBodyHasIsRefusedNamingTheDataset) {
  // Invariants as a reader hands them over: a body of 2 kg, two modes.
  Invariants inv;
  inv.mass = 2.0;
  inv.inertia = Eigen::Vector3d(1.0, 1.2, 2.0).asDiagonal();
  inv.m_ee = Matrix::Identity(2, 2);
  const InvariantNames names{"mass", "first_moment", "inertia", "s_psi", "i_psi", "M_ee", "J1", "J2", "G"};
  EXPECT_NO_THROW(check_invariants(inv, "part.modes.h5", names));
  auto refused = [&](const Invariants& bad, const std::string& needle) {
    try {
      check_invariants(bad, "part.modes.h5", names);
      ADD_FAILURE() << "accepted, expected: " << needle;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("part.modes.h5"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  // A zeroed modal mass (it passed the finiteness and symmetry checks and changed the
  // model's eigenvalues), and one that is only semi-definite.
  Invariants zero = inv;
  zero.m_ee.setZero();
  refused(zero, "M_ee has eigenvalues from 0 to 0: expected a positive definite modal mass matrix");
  Invariants singular = inv;
  singular.m_ee << 1.0, 1.0, 1.0, 1.0;
  refused(singular, "expected a positive definite modal mass matrix");
  // Principal moments that break the triangle inequality, or a negative one.
  Invariants needle = inv;
  needle.inertia = Eigen::Vector3d(0.1, 0.1, 10.0).asDiagonal();
  refused(needle, "inertia has principal moments 0.1, 0.1, 10 kg m^2");
  Invariants negative = inv;
  negative.inertia(0, 0) = -0.5;
  refused(negative, "expected none negative");
  // A flat plate's polar moment is the sum of the other two: allowed.
  Invariants plate = inv;
  plate.inertia = Eigen::Vector3d(1.0, 2.0, 3.0).asDiagonal();
  EXPECT_NO_THROW(check_invariants(plate, "part.modes.h5", names));
  // Coupling blocks that no mass distribution has: each block passes alone, the whole
  // reference mass matrix is indefinite (S_psi = 10 on a 0.6 kg part had given a divergence
  // of +1860 1/s with exit code 0). Small ones are a mass distribution's.
  Invariants coupled = inv;
  coupled.s_psi = Matrix::Zero(3, 2);
  coupled.i_psi = Matrix::Zero(3, 2);
  coupled.s_psi(0, 1) = 0.5;
  coupled.i_psi(2, 0) = 0.3;
  EXPECT_NO_THROW(check_invariants(coupled, "part.modes.h5", names));
  coupled.s_psi(0, 1) = 10.0;
  refused(coupled, "make an indefinite mass matrix");
  // A modal stiffness beyond any structure's (1e300 passed, and the spectrum held 1.8e43).
  EXPECT_NO_THROW(check_modal_stiffness(Vector::Constant(2, 4e10), "part.modes.h5", "omega2"));
  try {
    check_modal_stiffness(Vector::Constant(2, 1e300), "part.modes.h5", "omega2");
    ADD_FAILURE() << "omega2 = 1e300 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("omega2[0] = 1e+300 1/s^2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace shimmy::reduce
