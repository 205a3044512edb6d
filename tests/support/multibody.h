#pragma once
// Test support for the multibody tests: model texts, the dense spectrum of an assembled
// model, and the castering wheel of data/caster/model.toml in closed form.
//
// The caster: yaw psi about the pivot, inertia I, yaw spring k and damper c; the tire at
// trail e behind the pivot with cornering stiffness C and relaxation length sigma, runway
// speed V:
//   psi' = w,  I w' = -k psi - c w + e Y,  sigma Y' = -C (e w + V psi) - V Y.
// Characteristic polynomial s^3 + a2 s^2 + a1 s + a0 with
//   a2 = c/I + V/sigma,  a1 = (k + (c V + C e^2)/sigma)/I,  a0 = (k + C e) V/(I sigma).
// Routh-Hurwitz: stable iff a2 a1 > a0, whose boundary is the quadratic
//   (c/sigma^2) V^2 + (c^2/(I sigma) + C e^2/sigma^2 - C e/sigma) V + (c/I)(k + C e^2/sigma) = 0.

#include "analyse/bifurcation.h"
#include "assemble/layout.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace shimmy::test {

inline analyse::Vector as_vector(const std::vector<double>& v) {
  return Eigen::Map<const analyse::Vector>(v.data(), static_cast<Eigen::Index>(v.size()));
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The stabilised (GGL) form's velocity rows are the time derivatives of the joints'
/// equations along the motion. At u with nu = 0 the kinematic rows give the positions'
/// rates (r' = v, e' = L^T w / 2, eta' = eta_dot, s' = w_s); f[nu(k)] must be d/dt Phi_k,
/// with Phi_k = f[lambda(k)], which central differences along those rates check. The Euler
/// parameters of u must be unit and their multipliers zero (the normalising term mu e then
/// vanishes: rotation() does not normalise e).
///
/// `moving` sets such a state from the model's initial one: every velocity (rigid, modal,
/// the curve coordinates' rates) and, off the joints' manifold, the positions r, eta, s.
inline void expect_velocity_rows_are_constraint_rates(const analyse::System& s, const assemble::Layout& l,
                                                      const analyse::Vector& u, const analyse::Vector& p) {
  ASSERT_TRUE(l.stabilized);
  ASSERT_GT(l.joint_equations, 0);
  for (int k = 0; k < l.joint_equations; ++k) ASSERT_EQ(u[l.nu(k)], 0.0);
  for (int b = 0; b < l.bodies; ++b) {
    ASSERT_EQ(u[l.euler(b)], 0.0);
    ASSERT_NEAR(u.segment(l.q(b) + 3, 4).norm(), 1.0, 1e-14);
  }
  const analyse::SparseMatrix mass = s.mass(u, p);
  const analyse::Matrix rows_of_b = analyse::Matrix(mass);
  analyse::Vector f;
  s.residual(u, p, f);
  std::vector<int> positions;  // r, e, eta of each body, then the curve coordinates
  for (int b = 0; b < l.bodies; ++b)
    for (int i = l.q(b); i < l.eta(b) + l.modes[b]; ++i) positions.push_back(i);
  for (int c = 0; c < l.curve_coordinates; ++c) positions.push_back(l.curve(c));
  analyse::Vector rate = analyse::Vector::Zero(u.size());
  for (int i : positions) {
    // Rows of B u' = f whose B row is the unit row: their f is the rate itself.
    ASSERT_EQ(rows_of_b(i, i), 1.0) << "state " << i;
    ASSERT_EQ(rows_of_b.row(i).cwiseAbs().sum(), 1.0) << "state " << i << " has no unit row of B";
    rate[i] = f[i];
  }
  const double h = 1e-6;
  analyse::Vector fp, fm;
  s.residual(u + h * rate, p, fp);
  s.residual(u - h * rate, p, fm);
  double largest = 0.0;
  for (int k = 0; k < l.joint_equations; ++k) largest = std::max(largest, std::abs(f[l.nu(k)]));
  EXPECT_GT(largest, 1e-3) << "the motion moves no joint equation: a test that cannot fail";
  for (int k = 0; k < l.joint_equations; ++k) {
    const double difference = (fp[l.lambda(k)] - fm[l.lambda(k)]) / (2.0 * h);
    EXPECT_NEAR(f[l.nu(k)], difference, 1e-7 * (largest + 1.0)) << "joint equation " << k;
  }
}

inline analyse::Vector moving(const assemble::Layout& l, analyse::Vector u) {
  for (int b = 0; b < l.bodies; ++b) {
    for (int c = 0; c < 3; ++c) u[l.q(b) + c] += 0.01 * std::sin(1.7 * (b + c) + 0.3);
    for (int i = 0; i < l.modes[b]; ++i) u[l.eta(b) + i] += 1e-4 * std::cos(0.7 * i + b);
    for (int i = 0; i < l.velocities(b); ++i) u[l.v(b) + i] = 0.3 * std::cos(1.3 * (i + 7 * b) + 0.5);
  }
  for (int c = 0; c < l.curve_coordinates; ++c) {
    u[l.curve(c)] += 0.01 * (c + 1);
    u[l.curve_rate(c)] = 0.2 * std::cos(c + 0.4);
  }
  return u;
}

/// data/caster/model.toml.
inline std::string caster_text() { return read_text(std::string(SHIMMY_SOURCE_DIR) + "/data/caster/model.toml"); }

/// The finite eigenvalues of the pencil (F_u, B) at (u, p), by the dense solver.
inline analyse::Spectrum dense_spectrum(const analyse::System& s, const analyse::Vector& u, const analyse::Vector& p) {
  analyse::SparseMatrix j;
  s.jacobian(u, p, j, nullptr);
  analyse::EigenOptions eo;
  eo.method = analyse::EigenMethod::dense;
  return analyse::pencil_spectrum(j, s.mass(u, p), s.identity_mass(), s.finite_eigenvalue_count(), eo);
}

struct Caster {
  double inertia = 1.0, c = 20.0, k = 0.0, e = 0.1, C = 2e4, sigma = 0.5;
  [[nodiscard]] std::pair<double, double> hopf_speeds() const {
    const double a = c / (sigma * sigma), b = c * c / (inertia * sigma) + C * e * e / (sigma * sigma) - C * e / sigma,
                 cc = c / inertia * (k + C * e * e / sigma);
    const double disc = std::sqrt(b * b - 4 * a * cc);
    return {(-b - disc) / (2 * a), (-b + disc) / (2 * a)};
  }
  [[nodiscard]] double omega_squared(double v) const { return (k + (c * v + C * e * e) / sigma) / inertia; }
  /// The four eigenvalues at speed v: the three of (psi, w, Y) and the decoupled
  /// aligning-moment lag -V/sigma (r_p = 0), with the yaw damping raised by `extra_damping`.
  [[nodiscard]] Eigen::VectorXcd eigenvalues(double v, double extra_damping = 0.0) const {
    const double ce = c + extra_damping;
    Eigen::Matrix3d a;
    a << 0, 1, 0, -k / inertia, -ce / inertia, e / inertia, -C * v / sigma, -C * e / sigma, -v / sigma;
    Eigen::VectorXcd expected(4);
    expected.head(3) = Eigen::EigenSolver<Eigen::Matrix3d>(a).eigenvalues();
    expected[3] = -v / sigma;
    return expected;
  }
};

/// Every computed eigenvalue within relative `tolerance` of one expected.
inline void expect_each_near_one_of(const analyse::Spectrum& computed, const Eigen::VectorXcd& expected,
                                    double tolerance, const std::string& where) {
  ASSERT_EQ(computed.values.size(), expected.size()) << where;
  for (Eigen::Index k = 0; k < computed.values.size(); ++k) {
    double best = INFINITY;
    for (Eigen::Index m = 0; m < expected.size(); ++m)
      best = std::min(best, std::abs(computed.values[k] - expected[m]));
    EXPECT_LT(best, tolerance * (1 + std::abs(computed.values[k]))) << where << ": " << computed.values[k];
  }
}

}  // namespace shimmy::test
