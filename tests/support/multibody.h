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
