#pragma once
/// \file Forward-mode automatic differentiation: a dual number with N derivative lanes.
///
/// `Dual<T, N>` carries a value and N directional derivatives. T may itself be a Dual, so
/// `Dual<Dual<double, 1>, 8>` gives eight columns of the derivative of a directional
/// derivative (second derivatives), and three nesting levels give trilinear forms. Residuals
/// are written once as templates over the scalar type; the same code then yields F, exact
/// Jacobians in chunks of N columns, and the multilinear forms of normal-form theory.
///
/// Functions are found by argument-dependent lookup: write `using std::exp; exp(x)` in a
/// residual and it works for double and for every Dual.

#include <array>
#include <cmath>
#include <type_traits>
#include <utility>

namespace shimmy::analyse {

template <typename T, int N>
struct Dual {
  static_assert(N >= 1);
  T v{};
  std::array<T, N> d{};

  constexpr Dual() = default;
  constexpr Dual(double value) : v(value) {}  // NOLINT(google-explicit-constructor): constants mix freely
  template <typename U>
  requires(!std::is_same_v<U, double> && std::is_convertible_v<U, T>) constexpr Dual(const U& value)
      : v(value) {}  // NOLINT(google-explicit-constructor)

  [[gnu::always_inline]] Dual& operator+=(double o) {
    v += o;
    return *this;
  }
  [[gnu::always_inline]] Dual& operator-=(double o) {
    v -= o;
    return *this;
  }
  [[gnu::always_inline]] Dual& operator*=(double o) {
    v *= o;
    for (auto& x : d) x *= o;
    return *this;
  }
  [[gnu::always_inline]] Dual& operator+=(const Dual& o) {
    v += o.v;
    for (int i = 0; i < N; ++i) d[i] += o.d[i];
    return *this;
  }
  [[gnu::always_inline]] Dual& operator-=(const Dual& o) {
    v -= o.v;
    for (int i = 0; i < N; ++i) d[i] -= o.d[i];
    return *this;
  }
  [[gnu::always_inline]] Dual& operator*=(const Dual& o) {
    for (int i = 0; i < N; ++i) d[i] = d[i] * o.v + v * o.d[i];
    v *= o.v;
    return *this;
  }
  [[gnu::always_inline]] Dual& operator/=(const Dual& o) {
    const T inv = T(1.0) / o.v;
    v *= inv;
    for (int i = 0; i < N; ++i) d[i] = (d[i] - v * o.d[i]) * inv;
    return *this;
  }
};

template <typename T>
struct is_dual : std::false_type {};
template <typename T, int N>
struct is_dual<Dual<T, N>> : std::true_type {};

/// The plain double underneath any nesting of duals.
inline double value_of(double x) { return x; }
template <typename T, int N>
double value_of(const Dual<T, N>& x) {
  return value_of(x.v);
}

/// A dual built from a value and the chain-rule factor f'(x.v) applied to every lane.
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> chain(const Dual<T, N>& x, const T& f, const T& df) {
  Dual<T, N> r;
  r.v = f;
  for (int i = 0; i < N; ++i) r.d[i] = df * x.d[i];
  return r;
}

// Arithmetic. Mixed operands are promoted through the converting constructors.
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator+(Dual<T, N> a, const Dual<T, N>& b) {
  return a += b;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator-(Dual<T, N> a, const Dual<T, N>& b) {
  return a -= b;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator*(Dual<T, N> a, const Dual<T, N>& b) {
  return a *= b;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator/(Dual<T, N> a, const Dual<T, N>& b) {
  return a /= b;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator-(Dual<T, N> a) {
  a.v = -a.v;
  for (auto& x : a.d) x = -x;
  return a;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator+(const Dual<T, N>& a) {
  return a;
}

// Mixed with a constant: the constant's lanes are zero, so only the lanes that are not
// are computed (a product with a constant is N + 1 multiplications, not 2N + 1 and N
// additions; the results are the same to the last bit, signed zeros aside).
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator+(Dual<T, N> a, double b) {
  a.v += b;
  return a;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator+(double a, Dual<T, N> b) {
  b.v += a;
  return b;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator-(Dual<T, N> a, double b) {
  a.v -= b;
  return a;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator-(double a, Dual<T, N> b) {
  b.v = a - b.v;
  for (auto& x : b.d) x = -x;
  return b;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator*(Dual<T, N> a, double b) {
  a.v *= b;
  for (auto& x : a.d) x *= b;
  return a;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator*(double a, Dual<T, N> b) {
  return std::move(b) * a;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator/(Dual<T, N> a, double b) {
  const double inv = 1.0 / b;
  a.v *= inv;
  for (auto& x : a.d) x *= inv;
  return a;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> operator/(double a, const Dual<T, N>& b) {
  const T inv = T(1.0) / b.v;
  Dual<T, N> r;
  r.v = a * inv;
  for (int i = 0; i < N; ++i) r.d[i] = -(r.v * b.d[i]) * inv;
  return r;
}

// Comparisons act on the value (branches in residuals pick a smooth piece).
template <typename T, int N>
[[gnu::always_inline]] inline bool operator<(const Dual<T, N>& a, const Dual<T, N>& b) {
  return value_of(a) < value_of(b);
}
template <typename T, int N>
[[gnu::always_inline]] inline bool operator>(const Dual<T, N>& a, const Dual<T, N>& b) {
  return value_of(a) > value_of(b);
}
template <typename T, int N>
[[gnu::always_inline]] inline bool operator<(const Dual<T, N>& a, double b) {
  return value_of(a) < b;
}
template <typename T, int N>
[[gnu::always_inline]] inline bool operator>(const Dual<T, N>& a, double b) {
  return value_of(a) > b;
}
template <typename T, int N>
[[gnu::always_inline]] inline bool operator<(double a, const Dual<T, N>& b) {
  return a < value_of(b);
}
template <typename T, int N>
[[gnu::always_inline]] inline bool operator>(double a, const Dual<T, N>& b) {
  return a > value_of(b);
}

// Elementary functions.
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> exp(const Dual<T, N>& x) {
  using std::exp;
  const T e = exp(x.v);
  return chain(x, e, e);
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> log(const Dual<T, N>& x) {
  using std::log;
  return chain(x, log(x.v), T(1.0) / x.v);
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> sqrt(const Dual<T, N>& x) {
  using std::sqrt;
  const T s = sqrt(x.v);
  return chain(x, s, T(0.5) / s);
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> sin(const Dual<T, N>& x) {
  using std::cos;
  using std::sin;
  return chain(x, sin(x.v), cos(x.v));
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> cos(const Dual<T, N>& x) {
  using std::cos;
  using std::sin;
  return chain(x, cos(x.v), -sin(x.v));
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> tanh(const Dual<T, N>& x) {
  using std::tanh;
  const T t = tanh(x.v);
  return chain(x, t, T(1.0) - t * t);
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> atan(const Dual<T, N>& x) {
  using std::atan;
  return chain(x, atan(x.v), T(1.0) / (T(1.0) + x.v * x.v));
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> atan2(const Dual<T, N>& y, const Dual<T, N>& x) {
  using std::atan2;
  const T r2 = x.v * x.v + y.v * y.v;
  Dual<T, N> r;
  r.v = atan2(y.v, x.v);
  for (int i = 0; i < N; ++i) r.d[i] = (x.v * y.d[i] - y.v * x.d[i]) / r2;
  return r;
}
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> pow(const Dual<T, N>& x, double a) {
  using std::pow;
  return chain(x, pow(x.v, a), a * pow(x.v, a - 1.0));
}
/// |x| has a kink at 0; residuals that need smoothness should use a smooth absolute value.
template <typename T, int N>
[[gnu::always_inline]] inline Dual<T, N> abs(const Dual<T, N>& x) {
  return value_of(x) < 0.0 ? -x : x;
}

}  // namespace shimmy::analyse
