#pragma once
/// \file Textbook systems with closed-form bifurcations: the tests, the benchmark and
/// `shimmy-analyse --system demo:<name>` use them. Each is a `ResidualModel` (system.h).

#include "analyse/system.h"

#include <cmath>
#include <span>

namespace shimmy::analyse::demos {

/// AUTO-07p's `ab` demo: x1' = -x1 + D(1-x1)e^{x2}, x2' = -x2 + D B (1-x1) e^{x2} - beta x2.
struct AB {
  [[nodiscard]] int dimension() const { return 2; }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return {"D", "B", "beta"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    using std::exp;
    const T e = p[0] * (1.0 - u[0]) * exp(u[1]);
    f[0] = -u[0] + e;
    f[1] = -u[1] + p[1] * e - p[2] * u[1];
  }
};

/// Lorenz: x' = s(y - x), y' = r x - y - x z, z' = x y - b z.
struct Lorenz {
  [[nodiscard]] int dimension() const { return 3; }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return {"rho", "sigma", "b"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    f[0] = p[1] * (u[1] - u[0]);
    f[1] = p[0] * u[0] - u[1] - u[0] * u[2];
    f[2] = u[0] * u[1] - p[2] * u[2];
  }
};

/// Brusselator chain of N cells (n = 2N states, ordered u_1, v_1, u_2, v_2, ...):
///   u_i' = A - (B+1) u_i + u_i^2 v_i + du (u_{i-1} - 2u_i + u_{i+1}),
///   v_i' = B u_i - u_i^2 v_i + dv (v_{i-1} - 2v_i + v_{i+1}),
/// with Dirichlet ends u = A, v = B/A. The homogeneous state u = A, v = B/A is an
/// equilibrium; its Hopf points are B_k = 1 + A^2 + (du + dv) lambda_k with
/// lambda_k = 4 sin^2(k pi / (2(N+1))), where A^2 + A^2 (du - dv) lambda_k > dv^2 lambda_k^2.
struct Brusselator {
  int cells = 10;
  [[nodiscard]] int dimension() const { return 2 * cells; }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return {"B", "A", "du", "dv"}; }
  /// The study's scaling: diffusion ~ (N+1)^2 so that B_k barely move with N.
  [[nodiscard]] static std::vector<double> default_parameters(int cells, double b = 4.5) {
    const double s = double(cells + 1) * double(cells + 1);
    return {b, 2.0, 0.006 * s, 0.002 * s};
  }
  [[nodiscard]] static double hopf_value(int k, int cells, const std::vector<double>& p) {
    const double l = 4.0 * std::pow(std::sin(k * M_PI / (2.0 * (cells + 1))), 2);
    return 1.0 + p[1] * p[1] + (p[2] + p[3]) * l;
  }
  template <typename T>
  void rhs(std::span<const T> x, std::span<const T> p, std::span<T> f) const {
    const T& b = p[0];
    const T& a = p[1];
    const T ub = a, vb = b / a;
    for (int i = 0; i < cells; ++i) {
      const T& u = x[2 * i];
      const T& v = x[2 * i + 1];
      const T ul = i > 0 ? x[2 * i - 2] : ub, ur = i + 1 < cells ? x[2 * i + 2] : ub;
      const T vl = i > 0 ? x[2 * i - 1] : vb, vr = i + 1 < cells ? x[2 * i + 3] : vb;
      const T uuv = u * u * v;
      f[2 * i] = a - (b + 1.0) * u + uuv + p[2] * (ul - 2.0 * u + ur);
      f[2 * i + 1] = b * u - uuv + p[3] * (vl - 2.0 * v + vr);
    }
  }
  [[nodiscard]] std::vector<std::pair<int, int>> sparsity() const {
    std::vector<std::pair<int, int>> e;
    const int n = dimension();
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - 3); j <= std::min(n - 1, i + 3); ++j) e.emplace_back(i, j);
    return e;
  }
};

/// A pendulum of mass m and length L with velocity-dependent damping force
/// (mu - c0 - kappa |v|^2) v: for mu > c0 it pumps energy in at small amplitude, so the
/// hanging equilibrium has a Hopf point at mu = c0 with omega = sqrt(g/L).
/// Minimal coordinates: (theta, theta').
struct PendulumMinimal {
  [[nodiscard]] int dimension() const { return 2; }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return {"mu", "m", "L", "g", "c0", "kappa"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    using std::sin;
    const T& m = p[1];
    const T& len = p[2];
    const T speed2 = len * len * u[1] * u[1];
    f[0] = u[1];
    f[1] = (-m * p[3] * sin(u[0]) + (p[0] - p[4] - p[5] * speed2) * len * u[1]) / (m * len);
  }
};

/// The same pendulum in Cartesian coordinates with a Lagrange multiplier (index 3):
/// states (x, y, vx, vy, lambda), B = diag(1, 1, m, m, 0),
///   x' = vx, y' = vy, m vx' = -2 x lambda + d vx, m vy' = -2 y lambda - m g + d vy,
///   0 = x^2 + y^2 - L^2, with d = mu - c0 - kappa (vx^2 + vy^2).
struct PendulumCartesian {
  bool declare_finite_count = true;
  [[nodiscard]] int dimension() const { return 5; }
  [[nodiscard]] std::vector<std::string> parameter_names() const { return {"mu", "m", "L", "g", "c0", "kappa"}; }
  [[nodiscard]] int finite_eigenvalue_count() const { return declare_finite_count ? 2 : -1; }
  template <typename T>
  void rhs(std::span<const T> s, std::span<const T> p, std::span<T> f) const {
    const T d = p[0] - p[4] - p[5] * (s[2] * s[2] + s[3] * s[3]);
    f[0] = s[2];
    f[1] = s[3];
    f[2] = -2.0 * s[0] * s[4] + d * s[2];
    f[3] = -2.0 * s[1] * s[4] - p[1] * p[3] + d * s[3];
    f[4] = s[0] * s[0] + s[1] * s[1] - p[2] * p[2];
  }
  template <typename T>
  void mass_times(std::span<const T> /*s*/, std::span<const T> p, std::span<const T> z, std::span<T> out) const {
    out[0] = z[0];
    out[1] = z[1];
    out[2] = p[1] * z[2];
    out[3] = p[1] * z[3];
    out[4] = 0.0 * z[4];
  }
};

}  // namespace shimmy::analyse::demos
