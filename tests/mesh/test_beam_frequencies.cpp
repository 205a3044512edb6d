// A clamped steel block 0.05 x 0.05 x 1 m converges under refinement to the Timoshenko
// bending, St-Venant torsion and rod axial frequencies.
#include "mesh/assembly.h"
#include "tests/support/box_mesh.h"
#include "tests/support/modal.h"

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include <numbers>

namespace shimmy::mesh {
namespace {

constexpr double k_side = 0.05, k_length = 1.0, k_e = 2.0e11, k_nu = 0.3, k_rho = 7860.0;

/// Clamped-free Timoshenko frequencies from the exact transfer matrix of
/// y = [w, psi, M, Q]:  w' = psi + Q/(k G A), psi' = M/(E I), M' = -rho I w^2 psi - Q, Q' = -rho A w^2 w.
/// Clamped at 0 (w = psi = 0), free at L (M = Q = 0): det E[2:4, 2:4](omega) = 0.
std::vector<double> timoshenko_cantilever_hz(int n) {
  const double area = k_side * k_side;
  const double inertia = std::pow(k_side, 4) / 12.0;
  const double g = k_e / (2 * (1 + k_nu));
  const double kappa = 10.0 * (1 + k_nu) / (12.0 + 11.0 * k_nu);  // Cowper, rectangular section
  auto det = [&](double omega) {
    Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
    a(0, 1) = 1.0;
    a(0, 3) = 1.0 / (kappa * g * area);
    a(1, 2) = 1.0 / (k_e * inertia);
    a(2, 1) = -k_rho * inertia * omega * omega;
    a(2, 3) = -1.0;
    a(3, 0) = -k_rho * area * omega * omega;
    const Eigen::Matrix4d t = (a * k_length).exp();
    return t(2, 2) * t(3, 3) - t(2, 3) * t(3, 2);
  };
  std::vector<double> roots;
  double w0 = 1.0;
  double d0 = det(w0);
  for (double w1 = 1.0 + 0.5; roots.size() < static_cast<std::size_t>(n); w1 += 0.5) {
    const double d1 = det(w1);
    if ((d0 < 0) != (d1 < 0)) {
      double lo = w0, hi = w1, flo = d0;
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double fm = det(mid);
        if ((fm < 0) == (flo < 0)) {
          lo = mid;
          flo = fm;
        } else {
          hi = mid;
        }
      }
      roots.push_back(0.5 * (lo + hi) / (2 * std::numbers::pi));
    }
    w0 = w1;
    d0 = d1;
  }
  return roots;
}

struct Classified {
  std::vector<double> bending, torsion, axial;
};

Classified clamped_block_frequencies(int n_section, int n_length) {
  const VolumeMesh m =
      test::box_mesh(ElementType::tet10, Vector3(k_length, k_side, k_side), {n_length, n_section, n_section});
  const FeMatrices fe = assemble(m, Material{"steel", k_e, k_nu, k_rho}, {.progress = false});
  std::vector<bool> keep(static_cast<std::size_t>(m.n_dofs()), true);
  for (Index node : test::nodes_on_plane(m, 0, 0.0)) {
    for (int i = 0; i < 3; ++i) keep[static_cast<std::size_t>(3 * node + i)] = false;
  }
  const test::Modes modes = test::lowest_modes(fe.stiffness, fe.mass, keep, 12, -1.0);
  Classified out;
  for (Index k = 0; k < modes.eigenvalues.size(); ++k) {
    double total = 0, axial = 0, torsion = 0;
    Index r = 0;
    for (Index node = 0; node < m.n_nodes(); ++node) {
      Vector3 u = Vector3::Zero();
      for (int i = 0; i < 3; ++i) {
        if (keep[static_cast<std::size_t>(3 * node + i)]) u[i] = modes.vectors(r++, k);
      }
      const double w = fe.lumped_mass[3 * node];
      const Vector3 arm(0.0, m.nodes(1, node) - k_side / 2, m.nodes(2, node) - k_side / 2);
      const Vector3 t = Vector3::UnitX().cross(arm);
      total += w * u.squaredNorm();
      axial += w * u[0] * u[0];
      if (t.norm() > 1e-12) torsion += w * std::pow(u.dot(t.normalized()), 2);
    }
    const double f = modes.frequency_hz(k);
    if (axial / total > 0.8) {
      out.axial.push_back(f);
    } else if (torsion / total > 0.85) {
      out.torsion.push_back(f);
    } else {
      out.bending.push_back(f);
    }
  }
  return out;
}

TEST(BeamFrequencies, ClampedBlockConvergesToBeamTheory) {
  const auto timoshenko = timoshenko_cantilever_hz(2);
  const double g = k_e / (2 * (1 + k_nu));
  const double torsion_constant = 0.140577 * std::pow(k_side, 4);  // St-Venant, square section
  const double polar = std::pow(k_side, 4) / 6.0;
  const double torsion_hz = std::sqrt(g * torsion_constant / (k_rho * polar)) / (4 * k_length);
  const double axial_hz = std::sqrt(k_e / k_rho) / (4 * k_length);
  // Sanity of the reference: slender beam, so Timoshenko is just below Euler-Bernoulli.
  const double euler_1 = 1.875104 * 1.875104 / (2 * std::numbers::pi) *
                         std::sqrt(k_e * std::pow(k_side, 4) / 12 / (k_rho * k_side * k_side));
  ASSERT_LT(timoshenko[0], euler_1);
  ASSERT_GT(timoshenko[0], 0.99 * euler_1);

  const Classified coarse = clamped_block_frequencies(1, 10);
  const Classified fine = clamped_block_frequencies(3, 30);
  ASSERT_GE(fine.bending.size(), 4u);
  ASSERT_GE(fine.torsion.size(), 1u);
  ASSERT_GE(fine.axial.size(), 1u);
  ASSERT_GE(coarse.bending.size(), 4u);
  auto rel = [](double a, double b) { return std::abs(a - b) / b; };
  // Two equal bending modes (square section) per order.
  for (int order = 0; order < 2; ++order) {
    for (int pair = 0; pair < 2; ++pair) {
      const double f = fine.bending[static_cast<std::size_t>(2 * order + pair)];
      const double fc = coarse.bending[static_cast<std::size_t>(2 * order + pair)];
      EXPECT_LT(rel(f, timoshenko[static_cast<std::size_t>(order)]), 0.01)
          << "bending order " << order + 1 << ": " << f;
      EXPECT_LT(rel(f, timoshenko[static_cast<std::size_t>(order)]),
                rel(fc, timoshenko[static_cast<std::size_t>(order)]))
          << "no convergence under refinement";
      EXPECT_GT(f, 0.995 * timoshenko[static_cast<std::size_t>(order)]) << "a stiff FE model converges from above";
    }
  }
  EXPECT_LT(rel(fine.torsion[0], torsion_hz), 0.02) << fine.torsion[0] << " vs " << torsion_hz;
  EXPECT_LT(rel(fine.axial[0], axial_hz), 0.005) << fine.axial[0] << " vs " << axial_hz;
}

}  // namespace
}  // namespace shimmy::mesh
