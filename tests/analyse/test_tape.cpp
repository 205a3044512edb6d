// Reverse-mode AD (tape.h): gradients of closed forms that use every elementary function,
// forward-over-reverse Hessian-vector products against the analytic Hessian, what the tape
// records (constants are not recorded, repeated seeds add up), and nested recordings.
#include "analyse/tape.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace shimmy::analyse {
namespace {

/// f(x, y, z) with every operation the tape knows, on any number type.
template <typename T>
T closed_form(const T& x, const T& y, const T& z) {
  using std::abs;
  using std::atan;
  using std::atan2;
  using std::cos;
  using std::exp;
  using std::log;
  using std::pow;
  using std::sin;
  using std::sqrt;
  using std::tanh;
  T r = x * y / z + exp(0.3 * x) - log(y) + sqrt(x * x + z * z) + sin(y) * cos(z);
  r += tanh(0.5 * x - y) + atan(z) + atan2(y, x) + pow(z, 2.5) + 2.0 / y - (3.0 - x) + abs(x - 2.0 * y);
  r -= y;
  r *= 1.5;
  r /= 2.0;
  return r;
}

/// The analytic gradient of closed_form (at points where x - 2 y < 0).
std::array<double, 3> closed_form_gradient(double x, double y, double z) {
  const double s = std::sqrt(x * x + z * z), t = std::tanh(0.5 * x - y), r2 = x * x + y * y;
  const double k = 0.75;  // 1.5 / 2
  const double gx = y / z + 0.3 * std::exp(0.3 * x) + x / s + 0.5 * (1 - t * t) - y / r2 + 1.0 - 1.0;
  const double gy = x / z - 1.0 / y + std::cos(y) * std::cos(z) - (1 - t * t) + x / r2 - 2.0 / (y * y) + 2.0 - 1.0;
  const double gz = -x * y / (z * z) + z / s - std::sin(y) * std::sin(z) + 1.0 / (1 + z * z) + 2.5 * std::pow(z, 1.5);
  return {k * gx, k * gy, k * gz};
}

TEST(Tape, HugePageBuffersKeepTheirContentsAsTheyGrowAndAreAligned) {
  // Below 2 MiB from the heap, from then on mapped in 2 MiB-aligned blocks: growing across
  // the threshold and by doubling past it copies every element.
  std::vector<std::array<double, 3>, HugePageAllocator<std::array<double, 3>>> v;
  for (int i = 0; i < 300000; ++i) {  // 7.2 MB at the end
    v.push_back({double(i), -double(i), 0.5 * i});
    if (v.capacity() * sizeof(v[0]) >= HugePageAllocator<char>::k_huge && v.size() == v.capacity()) {
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % HugePageAllocator<char>::k_huge, 0u);
    }
  }
  for (int i = 0; i < 300000; i += 997) {
    EXPECT_EQ(v[i][0], double(i));
    EXPECT_EQ(v[i][1], -double(i));
    EXPECT_EQ(v[i][2], 0.5 * i);
  }
  v.assign(10, {1.0, 2.0, 3.0});
  v.shrink_to_fit();  // back to a heap block
  EXPECT_EQ(v[9][2], 3.0);
}

TEST(Tape, GradientOfAClosedFormWithEveryElementaryFunction) {
  const double x = 0.7, y = 1.3, z = 0.9;  // x - 2 y < 0: |x - 2 y| = 2 y - x
  Tape<double> tape;
  TapeRecording<double> recording(tape);
  const Taped<double> tx = tape.input(x), ty = tape.input(y), tz = tape.input(z);
  const Taped<double> f = closed_form(tx, ty, tz);
  EXPECT_DOUBLE_EQ(f.v, closed_form(x, y, z));
  const auto adj = tape.sweep<1>({{f.index, {1.0}}});
  ASSERT_EQ(adj.size(), 3u);
  const auto g = closed_form_gradient(x, y, z);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(adj[k][0], g[k], 1e-14 * (1.0 + std::abs(g[k]))) << "input " << k;
}

TEST(Tape, ForwardOverReverseGivesTheHessianTimesAVector) {
  // Inputs carry a direction v in their lane: the adjoints' lanes are H v. Against the
  // Hessian of closed_form by central differences of its analytic gradient.
  const double x0[3] = {0.7, 1.3, 0.9};
  const double v[3] = {0.4, -1.1, 0.25};
  using I = Dual<double, 1>;
  Tape<I> tape;
  TapeRecording<I> recording(tape);
  std::array<Taped<I>, 3> t;
  for (int k = 0; k < 3; ++k) {
    I a(x0[k]);
    a.d[0] = v[k];
    t[k] = tape.input(a);
  }
  const Taped<I> f = closed_form(t[0], t[1], t[2]);
  const auto adj = tape.sweep<1>({{f.index, {I(1.0)}}});
  const double h = 1e-5;
  std::array<double, 3> p, m;
  for (int k = 0; k < 3; ++k) p[k] = x0[k] + h * v[k], m[k] = x0[k] - h * v[k];
  const auto gp = closed_form_gradient(p[0], p[1], p[2]), gm = closed_form_gradient(m[0], m[1], m[2]);
  const auto g = closed_form_gradient(x0[0], x0[1], x0[2]);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(adj[k][0].v, g[k], 1e-14 * (1.0 + std::abs(g[k])));
    const double hv = (gp[k] - gm[k]) / (2 * h);
    EXPECT_NEAR(adj[k][0].d[0], hv, 1e-8 * (1.0 + std::abs(hv))) << "input " << k;
  }
}

TEST(Tape, TwoSeedsInOneSweepAreTwoGradients) {
  // F = (x y, x + sin y); seeds (1, 0) and (2, -1): gradients of F_0 and 2 F_0 - F_1.
  Tape<double> tape;
  TapeRecording<double> recording(tape);
  const Taped<double> x = tape.input(0.5), y = tape.input(-0.8);
  const Taped<double> f0 = x * y, f1 = x + sin(y);
  const auto adj = tape.sweep<2>({{f0.index, {1.0, 2.0}}, {f1.index, {0.0, -1.0}}});
  EXPECT_DOUBLE_EQ(adj[0][0], -0.8);
  EXPECT_DOUBLE_EQ(adj[1][0], 0.5);
  EXPECT_DOUBLE_EQ(adj[0][1], 2.0 * -0.8 - 1.0);
  EXPECT_DOUBLE_EQ(adj[1][1], 2.0 * 0.5 - std::cos(-0.8));
}

TEST(Tape, ConstantsAreNotRecordedAndRepeatedSeedsAddUp) {
  Tape<double> tape;
  TapeRecording<double> recording(tape);
  const Taped<double> x = tape.input(2.0);
  const Taped<double> c = Taped<double>(3.0) * 4.0 + sin(Taped<double>(1.0));  // depends on no input
  EXPECT_EQ(c.index, -1);
  EXPECT_EQ(tape.size(), 1);
  const Taped<double> f = x * x;  // one node with both operands the same input
  EXPECT_EQ(tape.size(), 2);
  // The same output seeded twice, and a constant output (skipped): d/dx (x^2 + x^2) = 4 x.
  const auto adj = tape.sweep<1>({{f.index, {1.0}}, {f.index, {1.0}}, {c.index, {5.0}}});
  EXPECT_DOUBLE_EQ(adj[0][0], 8.0);
}

TEST(Tape, ANestedRecordingRestoresTheOuterTape) {
  Tape<double> outer, inner;
  TapeRecording<double> a(outer);
  const Taped<double> x = outer.input(1.5);
  {
    TapeRecording<double> b(inner);
    const Taped<double> y = inner.input(2.0);
    const Taped<double> g = y * y;
    EXPECT_EQ(inner.size(), 2);
    EXPECT_DOUBLE_EQ(inner.sweep<1>({{g.index, {1.0}}})[0][0], 4.0);
  }
  const Taped<double> f = exp(x);
  EXPECT_EQ(outer.size(), 2);
  EXPECT_DOUBLE_EQ(outer.sweep<1>({{f.index, {1.0}}})[0][0], std::exp(1.5));
}

}  // namespace
}  // namespace shimmy::analyse
