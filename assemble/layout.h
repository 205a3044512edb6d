#pragma once
/// \file Where each state of a multibody model sits in the state vector.

#include <vector>

namespace shimmy::assemble {

/// State offsets of a model: all position blocks (r, e, eta per body), then all velocity
/// blocks (v, w, eta' per body), Euler multipliers, joint multipliers, tire states, the
/// joints' own coordinates (one s per point-on-curve joint) and, in the stabilised form,
/// the velocity multipliers and the rates of the joints' coordinates.
struct Layout {
  int bodies = 0, joint_equations = 0, tires = 0;
  int curve_coordinates = 0;  // the joints' own coordinates (point-on-curve: s)
  bool stabilized = false;    // GGL: velocity constraints with their own multipliers nu
  std::vector<int> modes;     // modal coordinates per body (0: rigid)
  std::vector<int> q_off, v_off;
  int euler_base = 0, lambda_base = 0, tire_base = 0, curve_base = 0, nu_base = 0, curve_rate_base = 0, total = 0;
  void finalize() {
    q_off.assign(bodies, 0);
    v_off.assign(bodies, 0);
    int at = 0;
    for (int b = 0; b < bodies; ++b) {
      q_off[b] = at;
      at += 7 + modes[b];
    }
    for (int b = 0; b < bodies; ++b) {
      v_off[b] = at;
      at += 6 + modes[b];
    }
    euler_base = at;
    lambda_base = euler_base + bodies;
    tire_base = lambda_base + joint_equations;
    curve_base = tire_base + 2 * tires;
    nu_base = curve_base + curve_coordinates;
    curve_rate_base = nu_base + (stabilized ? joint_equations : 0);
    total = curve_rate_base + (stabilized ? curve_coordinates : 0);
  }
  [[nodiscard]] int q(int b) const { return q_off[b]; }
  [[nodiscard]] int v(int b) const { return v_off[b]; }
  [[nodiscard]] int eta(int b) const { return q_off[b] + 7; }
  [[nodiscard]] int eta_dot(int b) const { return v_off[b] + 6; }
  [[nodiscard]] int velocities(int b) const { return 6 + modes[b]; }
  [[nodiscard]] int euler(int b) const { return euler_base + b; }
  [[nodiscard]] int lambda(int k) const { return lambda_base + k; }
  [[nodiscard]] int tire(int t) const { return tire_base + 2 * t; }
  [[nodiscard]] int nu(int k) const { return nu_base + k; }
  [[nodiscard]] int curve(int k) const { return curve_base + k; }
  /// Stabilised form: the rate of curve coordinate k (a massless velocity).
  [[nodiscard]] int curve_rate(int k) const { return curve_rate_base + k; }
  [[nodiscard]] int size() const { return total; }
  [[nodiscard]] int modal_coordinates() const {
    int n = 0;
    for (int m : modes) n += m;
    return n;
  }
};

}  // namespace shimmy::assemble
