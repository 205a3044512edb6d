#pragma once
/// \file The small 3-vector algebra of the equations of motion, on any number type (double or
/// the engine's AD numbers): vectors and matrices as arrays, the rotation matrix of Euler
/// parameters, and a smooth |x|. Header-only: every function is instantiated for each AD type.
///
/// The vector operations are always inlined: GCC kept them as calls in the forward-mode
/// Jacobian (a V3 of Dual<double, 8> is 27 doubles, returned through memory), where cross,
/// dot, add and scale took 41 % of a nose-gear simulation's time. Inlined, a simulation's
/// Jacobian costs about 0.7 of what it did, for 6 s more compile time of the unit that
/// instantiates the model (stages/multibody_system.cpp: 18 -> 24 s).

#include "io/eigen_types.h"

#include <array>
#include <cmath>
#include <vector>

namespace shimmy::assemble {

template <typename T>
using V3 = std::array<T, 3>;
template <typename T>
using M3 = std::array<V3<T>, 3>;  // rows

namespace mb {

/// The plain double under any AD number (found by argument-dependent lookup of value_of).
inline double plain(double x) { return x; }
template <typename T>
double plain(const T& x) {
  return value_of(x);
}

template <typename T>
[[gnu::always_inline]] inline V3<T> add(const V3<T>& a, const V3<T>& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
template <typename T>
[[gnu::always_inline]] inline V3<T> sub(const V3<T>& a, const V3<T>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
template <typename T, typename S>
[[gnu::always_inline]] inline V3<T> scale(const S& s, const V3<T>& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
template <typename T>
[[gnu::always_inline]] inline T dot(const V3<T>& a, const V3<T>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <typename T>
[[gnu::always_inline]] inline V3<T> cross(const V3<T>& a, const V3<T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
template <typename T>
[[gnu::always_inline]] inline V3<T> mul(const M3<T>& m, const V3<T>& a) {
  return {dot(m[0], a), dot(m[1], a), dot(m[2], a)};
}
template <typename T>
[[gnu::always_inline]] inline V3<T> mul_t(const M3<T>& m, const V3<T>& a) {
  V3<T> r;
  for (int k = 0; k < 3; ++k) r[k] = m[0][k] * a[0] + m[1][k] * a[1] + m[2][k] * a[2];
  return r;
}
template <typename T>
[[gnu::always_inline]] inline V3<T> lift(const Vector3& v) {
  return {T(v[0]), T(v[1]), T(v[2])};
}

/// Rotation matrix of Euler parameters (e0, e1, e2, e3): A = (2 e0^2 - 1) I + 2 (e e^T + e0 [e]x).
template <typename T>
M3<T> rotation(const T* e) {
  const T e0 = e[0], e1 = e[1], e2 = e[2], e3 = e[3];
  M3<T> a;
  a[0] = {2.0 * (e0 * e0 + e1 * e1) - 1.0, 2.0 * (e1 * e2 - e0 * e3), 2.0 * (e1 * e3 + e0 * e2)};
  a[1] = {2.0 * (e1 * e2 + e0 * e3), 2.0 * (e0 * e0 + e2 * e2) - 1.0, 2.0 * (e2 * e3 - e0 * e1)};
  a[2] = {2.0 * (e1 * e3 - e0 * e2), 2.0 * (e2 * e3 + e0 * e1), 2.0 * (e0 * e0 + e3 * e3) - 1.0};
  return a;
}

/// Smooth |x|: sqrt(x^2 + eps^2) - eps, exact zero and zero slope at 0, C-infinity.
template <typename T>
T smooth_abs(const T& x, double eps) {
  using std::sqrt;
  return sqrt(x * x + eps * eps) - eps;
}

/// acc_c += sum_k m(row + c, k) x_k for c = 0, 1, 2: three rows of a modal matrix (S_psi, the
/// mode shapes at a master) times modal coordinates or rates.
template <typename T>
void add_modal(V3<T>& acc, const Matrix& m, int row, const std::vector<T>& x) {
  for (int c = 0; c < 3; ++c) {
    T sum = acc[c];  // a local: the compiler need not assume that acc aliases x or m
    for (std::size_t k = 0; k < x.size(); ++k) sum = sum + m(row + c, static_cast<Eigen::Index>(k)) * x[k];
    acc[c] = sum;
  }
}

/// q_k += sum_c m(row + c, k) w_c: the modal forces of a body-axes vector w through the same
/// three rows (the transpose of add_modal).
template <typename T>
void add_modal_transpose(std::vector<T>& q, const Matrix& m, int row, const V3<T>& w) {
  for (std::size_t k = 0; k < q.size(); ++k)
    for (int c = 0; c < 3; ++c) q[k] = q[k] + m(row + c, static_cast<Eigen::Index>(k)) * w[c];
}

}  // namespace mb
}  // namespace shimmy::assemble
