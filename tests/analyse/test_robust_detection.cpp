// The engine on models shaped like real gears: states that span ten orders of magnitude
// (rotations of 1e-4 rad beside forces of 1e5 N), undamped modes and a spinning wheel's
// gyroscopic pair whose eigenvalues stay on the imaginary axis at every speed, mixed so
// that round-off scatters their real parts around zero. The Hopf points have a closed
// form; every one must be found and located, and nothing else reported.
#include "analyse/bifurcation.h"
#include "analyse/demos.h"
#include "io/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

namespace shimmy::analyse {
namespace {

constexpr double k_v1 = 5.8, k_v2 = 75.0;       // Hopf speeds [m/s] (the study's)
constexpr double k_omega = 2.0 * M_PI * 15.0;   // shimmy frequency [rad/s]
constexpr double k_omega0 = 2.0 * M_PI * 54.8;  // an undamped structural mode [rad/s]
constexpr double k_stiff = 4.0e4;               // gyroscopic pair: k [1/s^2]
constexpr double k_gyro = 8.0;                  // spin coupling per m/s of speed [1/s / (m/s)]

/// A shimmy-like normal form in (x, y), x' = mu x - w y - x r^2, y' = w x + mu y - y r^2 with
/// mu(V) = -(V - V1)(V - V2) / 400 (unstable between V1 and V2, supercritical), beside a
/// conservative block: an undamped oscillator at omega0 and a gyroscopic pair
/// a'' + g V b' + k a = 0, b'' - g V a' + k b = 0 (eigenvalues
/// +-i (sqrt(k + (g V / 2)^2) +- g V / 2): on the axis at every V). The conservative block's
/// six states are mixed by a fixed rotation, the physical states are u = S z with scales
/// S from 1e-4 to 1e5, and each equation is multiplied by a row scale R from 1e-3 to 1e6:
/// R S z' = R f(S z), a descriptor system with a diagonal, badly scaled B.
struct BadlyScaledShimmy {
  Vector s, r;
  Matrix q;  // 6 x 6 rotation of the conservative block
  BadlyScaledShimmy() : s(8), r(8), q(6, 6) {
    s << 1e-4, 1e5, 3e-3, 2e4, 1e-2, 5e2, 1e-4, 1e3;
    r << 1e6, 1e-3, 1e2, 1e-4, 1e3, 1e-1, 1e5, 1e-2;
    // A fixed rotation: product of Givens rotations over all pairs.
    q.setIdentity();
    for (int i = 0; i < 6; ++i)
      for (int j = i + 1; j < 6; ++j) {
        const double t = 0.37 + 0.61 * i + 0.23 * j;
        Matrix g = Matrix::Identity(6, 6);
        g(i, i) = g(j, j) = std::cos(t);
        g(i, j) = -std::sin(t);
        g(j, i) = std::sin(t);
        q = g * q;
      }
  }
  int dimension() const { return 8; }
  std::vector<std::string> parameter_names() const { return {"V"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    T z[8];
    for (int i = 0; i < 8; ++i) z[i] = u[i] * s[i];
    const T v = p[0];
    const T mu = -(v - k_v1) * (v - k_v2) / 400.0;
    const T r2 = z[0] * z[0] + z[1] * z[1];
    T g[8];
    g[0] = mu * z[0] - k_omega * z[1] - z[0] * r2;
    g[1] = k_omega * z[0] + mu * z[1] - z[1] * r2;
    // Conservative block in its own coordinates c = q^T z[2..7]: (osc, osc', a, b, a', b').
    T c[6], dc[6];
    for (int i = 0; i < 6; ++i) {
      c[i] = T(0.0);
      for (int k = 0; k < 6; ++k) c[i] += q(k, i) * z[2 + k];
    }
    const T gv = k_gyro * v;
    dc[0] = c[1];
    dc[1] = -k_omega0 * k_omega0 * c[0];
    dc[2] = c[4];
    dc[3] = c[5];
    dc[4] = -k_stiff * c[2] - gv * c[5];
    dc[5] = -k_stiff * c[3] + gv * c[4];
    for (int i = 0; i < 6; ++i) {
      g[2 + i] = T(0.0);
      for (int k = 0; k < 6; ++k) g[2 + i] += q(i, k) * dc[k];
    }
    for (int i = 0; i < 8; ++i) f[i] = r[i] * g[i];
  }
  template <typename T>
  void mass_times(std::span<const T> /*u*/, std::span<const T> /*p*/, std::span<const T> x, std::span<T> out) const {
    for (int i = 0; i < 8; ++i) out[i] = r[i] * s[i] * x[i];
  }
};

std::vector<const SpecialPoint*> hopf_points(const Branch& b) {
  std::vector<const SpecialPoint*> r;
  for (const auto& sp : b.special)
    if (sp.type == PointType::hopf) r.push_back(&sp);
  return r;
}

class BadlyScaled : public ::testing::TestWithParam<EigenMethod> {};

TEST_P(BadlyScaled, EveryHopfPointIsLocatedAndNeutralModesMakeNone) {
  AutoDiffSystem<BadlyScaledShimmy> system(BadlyScaledShimmy{});
  ASSERT_FALSE(system.identity_mass());
  BranchOptions o;
  o.eigen.method = GetParam();
  o.eigen.sparse_count = 4;  // the sparse path sees part of the spectrum only
  o.continuation.parameter_min = 1.0;
  o.continuation.parameter_max = 80.0;
  o.continuation.initial_step = 0.79;
  o.continuation.max_step = 7.9;
  const Branch br = continue_equilibria(system, Vector::Zero(8), Vector::Constant(1, 1.0), 0, o);
  EXPECT_EQ(br.stop_reason, StopReason::parameter_bound);
  EXPECT_NEAR(br.p.back()[0], 80.0, 1e-10);
  // Only the two Hopf points: the conservative pairs never count as crossings.
  ASSERT_EQ(br.special.size(), 2u);
  const auto hb = hopf_points(br);
  ASSERT_EQ(hb.size(), 2u);
  const double ref[2] = {k_v1, k_v2};
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE(k);
    EXPECT_TRUE(hb[k]->located) << hb[k]->note;
    EXPECT_NEAR(hb[k]->p[0], ref[k], 1e-10 * ref[k]);
    EXPECT_NEAR(hb[k]->omega, k_omega, 1e-9 * k_omega);
    EXPECT_LT(hb[k]->l1, 0.0);  // supercritical
    EXPECT_LE(hb[k]->bracket_lo, hb[k]->p[0]);
    EXPECT_GE(hb[k]->bracket_hi, hb[k]->p[0]);
    // Located to round-off in the scaled sense: the state is the origin to 1e-10 of
    // each component's scale (|u_i| <= 1e-10 (1 + ...) with u in the physical units).
    EXPECT_LT(hb[k]->u.cwiseAbs().maxCoeff(), 1e-10);
  }
  // Between the Hopf speeds the pair is unstable: two eigenvalues, never the neutral ones.
  for (std::size_t i = 0; i < br.p.size(); ++i) {
    const double v = br.p[i][0];
    if (v > k_v1 + 0.5 && v < k_v2 - 0.5) {
      EXPECT_EQ(br.unstable[i], 2) << "V = " << v;
    } else if (v < k_v1 - 0.5 || v > k_v2 + 0.5) {
      EXPECT_EQ(br.unstable[i], 0) << "V = " << v;
    }
  }
}

std::string method_name(const ::testing::TestParamInfo<EigenMethod>& m) {
  return m.param == EigenMethod::dense ? "dense" : "sparse";
}
INSTANTIATE_TEST_SUITE_P(DenseAndSparse, BadlyScaled, ::testing::Values(EigenMethod::dense, EigenMethod::sparse),
                         method_name);

/// The same with a second parameter c that the Hopf pair does not see: its Hopf curve in
/// (V, c) is V = V1 for every c.
struct WithSecond : BadlyScaledShimmy {
  std::vector<std::string> parameter_names() const { return {"V", "c"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    BadlyScaledShimmy::rhs<T>(u, p.first(1), f);
    f[7] += r[7] * 1e-9 * p[1] * u[6] * s[6];
  }
};

TEST(BadlyScaled, NewtonMeetsScaledTolerancesWhereAbsoluteOnesCannotBeMet) {
  // Equilibrium rows of 1e6 beside rows of 1e-3: round-off leaves an absolute residual far
  // above 1e-10 on the big rows, yet each row is met to round-off of its own terms.
  const BadlyScaledShimmy model;
  AutoDiffSystem<BadlyScaledShimmy> system(model);
  // Start at physical values of 0.3 (so the states from 3e3 down to 6e-4).
  Vector u = Vector::Constant(8, 0.3).cwiseQuotient(model.s);
  const NewtonResult r = solve_equilibrium(system, u, Vector::Constant(1, 30.0), {.max_iterations = 30}, false);
  ASSERT_TRUE(r.converged) << r.scaled_residual;
  EXPECT_LE(r.scaled_residual, 1e-8);
  // The only equilibrium is the origin.
  EXPECT_LT(u.cwiseAbs().maxCoeff(), 1e-8);
}

TEST(BadlyScaled, HopfCurveInSpeedAndAParameterCoversItsRange) {
  // Continue the V1 Hopf point in (V, c) where the conservative block's gyroscopic rate
  // does not change the Hopf condition: the curve is V = V1 exactly for every c, and
  // must reach both ends of c in [-1e4, 1e4] (a range 1e4 times the speeds').
  AutoDiffSystem<WithSecond> system(WithSecond{});
  BranchOptions o;
  o.continuation.parameter_min = 1.0;
  o.continuation.parameter_max = 80.0;
  o.continuation.max_step = 7.9;
  o.detect_fold = o.detect_branch_points = false;
  const Branch br = continue_equilibria(system, Vector::Zero(8), Vector::Zero(2).array() + 1.0, 0, o);
  const auto hb = hopf_points(br);
  ASSERT_FALSE(hb.empty());
  for (int direction : {+1, -1}) {
    CurveOptions co;
    co.continuation.parameter_min = 1.0;
    co.continuation.parameter_max = 80.0;
    co.continuation.direction = direction;
    co.second_min = -1e4;
    co.second_max = 1e4;
    const Branch curve = continue_hopf_curve(system, *hb[0], 0, 1, co);
    EXPECT_EQ(curve.stop_reason, StopReason::parameter_bound);
    const double end = curve.p.back()[1];
    EXPECT_NEAR(std::abs(end), 1e4, 1e-6) << "direction " << direction;
    // Steps are fractions of the range: tens of points, not thousands.
    EXPECT_LT(curve.u.size(), 200u);
    for (const Vector& p : curve.p) EXPECT_NEAR(p[0], k_v1, 1e-8);
  }
}

// --- Lyapunov coefficient with a configuration-dependent mass ------------------------------

/// An oscillator with a configuration-dependent inertia m(x) = m0 (1 + a x + b x^2) and a
/// nonlinear damping, Hopf at mu = 0:
///   m(x) x'' = -k x + mu x' - c3 x'^3 - c2 x^2 x' + e x^2 + g x x'.
/// Written as B(u) u' = F(u) with u = (x, v), B = diag(1, m(x)) (the descriptor form with a
/// u-dependent B, as a multibody mass matrix), and as the explicit ODE u' = (v, F_v / m(x))
/// with B = I. The vector fields are the same, so the first Lyapunov coefficients must be.
struct VariableInertia {
  double m0 = 2.0, a = 0.8, b = -1.5, k = 50.0, c3 = 0.7, c2 = 1.3, e = 4.0, g = 3.0;
  bool descriptor = true;
  int dimension() const { return 2; }
  std::vector<std::string> parameter_names() const { return {"mu"}; }
  template <typename T>
  T mass(const T& x) const {
    return m0 * (1.0 + a * x + b * x * x);
  }
  template <typename T>
  T force(std::span<const T> u, const T& mu) const {
    const T& x = u[0];
    const T& v = u[1];
    return -k * x + mu * v - c3 * v * v * v - c2 * x * x * v + e * x * x + g * x * v;
  }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    f[0] = u[1];
    f[1] = descriptor ? force(u, p[0]) : force(u, p[0]) / mass(u[0]);
  }
  template <typename T>
  void mass_times(std::span<const T> u, std::span<const T> /*p*/, std::span<const T> z, std::span<T> out) const {
    out[0] = z[0];
    out[1] = (descriptor ? mass(u[0]) : T(1.0)) * z[1];
  }
};

TEST(Lyapunov, ConfigurationDependentMassGivesTheSameCoefficientAsTheExplicitForm) {
  AutoDiffSystem<VariableInertia> descriptor(VariableInertia{.descriptor = true});
  AutoDiffSystem<VariableInertia> explicit_form(VariableInertia{.descriptor = false});
  // The mass pencil really varies with u in the descriptor form, and not in the other.
  const Vector u0 = Vector::Zero(2), p0 = Vector::Zero(1);
  EXPECT_GT(descriptor.mass_derivative(u0, p0, Vector::Unit(2, 0), Vector::Unit(2, 1)).norm(), 1.0);
  EXPECT_GT(
      descriptor.mass_second_derivative(u0, p0, Vector::Unit(2, 0), Vector::Unit(2, 0), Vector::Unit(2, 1)).norm(),
      1.0);
  EXPECT_EQ(explicit_form.mass_derivative(u0, p0, Vector::Unit(2, 0), Vector::Unit(2, 1)).norm(), 0.0);
  double l1[2];
  int i = 0;
  for (const System* s : {static_cast<const System*>(&descriptor), static_cast<const System*>(&explicit_form)}) {
    BranchOptions o;
    o.continuation.parameter_min = -1.0;
    o.continuation.parameter_max = 1.0;
    o.continuation.max_step = 0.2;
    const Branch br = continue_equilibria(*s, u0, Vector::Constant(1, -1.0), 0, o);
    const auto hb = hopf_points(br);
    ASSERT_EQ(hb.size(), 1u);
    ASSERT_TRUE(hb[0]->located) << hb[0]->note;
    EXPECT_NEAR(hb[0]->p[0], 0.0, 1e-12);
    EXPECT_NEAR(hb[0]->omega, std::sqrt(50.0 / 2.0), 1e-10);
    l1[i++] = hb[0]->l1;
  }
  EXPECT_NEAR(l1[0], l1[1], 1e-9 * std::abs(l1[1])) << l1[0] << " " << l1[1];
  // And with the mass terms left out (B taken at the point), the descriptor's value would
  // differ: the B(u) terms matter here.
  const double explicit_l1 = l1[1];
  EXPECT_LT(explicit_l1, 0.0);  // c3, c2 > 0 dominate: supercritical
}

/// Two coordinates with a full configuration-dependent mass matrix
///   M(x) = [[m1 (1 + a x1 + b x1^2), s x1 x2], [s x1 x2, m2 (1 + c x2^2)]]
/// and a circulatory coupling, so that the Hopf mode's coordinates are out of phase and
/// every term of the normal form, B2 included, enters l1.
struct CoupledInertia {
  bool descriptor = true;
  int dimension() const { return 4; }
  std::vector<std::string> parameter_names() const { return {"mu"}; }
  template <typename T>
  std::array<T, 4> mass(std::span<const T> u) const {
    const T& x1 = u[0];
    const T& x2 = u[1];
    return {2.0 * (1.0 + 0.8 * x1 - 1.5 * x1 * x1), 0.9 * x1 * x2, 0.9 * x1 * x2, 3.0 * (1.0 + 1.2 * x2 * x2)};
  }
  template <typename T>
  std::array<T, 2> force(std::span<const T> u, const T& mu) const {
    const T &x1 = u[0], &x2 = u[1], &v1 = u[2], &v2 = u[3];
    return {-50.0 * x1 + mu * v1 + 6.0 * x2 - 0.7 * v1 * v1 * v1 + 4.0 * x1 * x2 + 3.0 * x1 * v2,
            -80.0 * x2 - 1.0 * v2 - 6.0 * x1 - 1.1 * x2 * x2 * v2 + 2.0 * x1 * x1 + 1.5 * x2 * v1};
  }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    const auto q = force(u, p[0]);
    f[0] = u[2];
    f[1] = u[3];
    if (descriptor) {
      f[2] = q[0];
      f[3] = q[1];
    } else {
      const auto m = mass(u);
      const T det = m[0] * m[3] - m[1] * m[2];
      f[2] = (m[3] * q[0] - m[1] * q[1]) / det;
      f[3] = (m[0] * q[1] - m[2] * q[0]) / det;
    }
  }
  template <typename T>
  void mass_times(std::span<const T> u, std::span<const T> /*p*/, std::span<const T> z, std::span<T> out) const {
    out[0] = z[0];
    out[1] = z[1];
    if (descriptor) {
      const auto m = mass(u);
      out[2] = m[0] * z[2] + m[1] * z[3];
      out[3] = m[2] * z[2] + m[3] * z[3];
    } else {
      out[2] = z[2];
      out[3] = z[3];
    }
  }
};

TEST(Lyapunov, FullConfigurationDependentMassMatrixGivesTheSameCoefficientAsTheExplicitForm) {
  AutoDiffSystem<CoupledInertia> descriptor(CoupledInertia{.descriptor = true});
  AutoDiffSystem<CoupledInertia> explicit_form(CoupledInertia{.descriptor = false});
  std::vector<SpecialPoint> found;
  for (const System* s : {static_cast<const System*>(&descriptor), static_cast<const System*>(&explicit_form)}) {
    BranchOptions o;
    o.continuation.parameter_min = -2.0;
    o.continuation.parameter_max = 20.0;
    o.continuation.max_step = 0.5;
    const Branch br = continue_equilibria(*s, Vector::Zero(4), Vector::Constant(1, -2.0), 0, o);
    const auto hb = hopf_points(br);
    ASSERT_GE(hb.size(), 1u);
    ASSERT_TRUE(hb[0]->located) << hb[0]->note;
    found.push_back(*hb[0]);
  }
  EXPECT_NEAR(found[0].p[0], found[1].p[0], 1e-10);
  EXPECT_NEAR(found[0].omega, found[1].omega, 1e-10 * found[1].omega);
  EXPECT_NEAR(found[0].l1, found[1].l1, 1e-8 * std::abs(found[1].l1));
}

/// Ten independent index-3 pendulums of different lengths: 50 states, 20 finite eigenvalues.
struct PendulumBank {
  static constexpr int k_count = 10;
  demos::PendulumCartesian one;
  int dimension() const { return 5 * k_count; }
  std::vector<std::string> parameter_names() const { return {"mu"}; }
  int finite_eigenvalue_count() const { return 2 * k_count; }
  template <typename T>
  std::array<T, 6> params(std::span<const T> p, int k) const {
    return {p[0], T(2.0), T(0.5 + 0.1 * k), T(9.81), T(0.3), T(0.5)};
  }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    for (int k = 0; k < k_count; ++k) {
      const auto pk = params(p, k);
      one.rhs<T>(u.subspan(5 * k, 5), std::span<const T>(pk), f.subspan(5 * k, 5));
    }
  }
  template <typename T>
  void mass_times(std::span<const T> u, std::span<const T> p, std::span<const T> z, std::span<T> out) const {
    for (int k = 0; k < k_count; ++k) {
      const auto pk = params(p, k);
      one.mass_times<T>(u.subspan(5 * k, 5), std::span<const T>(pk), z.subspan(5 * k, 5), out.subspan(5 * k, 5));
    }
  }
};

/// The bank hanging at rest (every pendulum straight down, its multiplier its weight over
/// its length), and its Jacobian there.
struct BankAtRest {
  AutoDiffSystem<PendulumBank> s{PendulumBank{}};
  Vector u = Vector(50), p = Vector::Zero(1);
  SparseMatrix j;
  BankAtRest() {
    for (int k = 0; k < PendulumBank::k_count; ++k) {
      const double len = 0.5 + 0.1 * k;
      u.segment(5 * k, 5) << 0, -len, 0, 0, 2.0 * 9.81 / (2 * len);
    }
    s.jacobian(u, p, j, nullptr);
  }
};

TEST(SparseSpectrum, NeverReturnsTheRoundOffImagesOfInfiniteEigenvalues) {
  // Asked for 24 eigenvalues "nearest the shift" of a pencil with 20 finite ones, the
  // sparse path must not hand back perturbed infinite eigenvalues (whose real parts have
  // random signs: they made a gear branch report 676 special points).
  const BankAtRest bank;
  const auto& [s, u, p, j] = bank;
  Vector f;
  s.residual(u, p, f);
  ASSERT_LT(f.norm(), 1e-12);
  EigenOptions eo;
  eo.method = EigenMethod::sparse;
  const Spectrum sp = pencil_spectrum(j, s.mass(u, p), false, s.finite_eigenvalue_count(), eo);
  ASSERT_EQ(sp.values.size(), 20);
  for (const Complex& l : sp.values) EXPECT_LT(std::abs(l), 10.0);  // sqrt(g / L) <= 4.5 rad/s
  EXPECT_EQ(sp.unstable, 0);
}

TEST(PencilEigenvector, InverseIterationGivesTheVectorsOfTheFiniteEigenvaluesOfAConstrainedPencil) {
  // The bank of pendulums in Cartesian coordinates with multipliers (index 3): each finite
  // eigenvalue the spectrum gave without vectors has its vector J z = lambda B z from one
  // complex factorisation, dense or sparse; a number that is not an eigenvalue has none.
  const BankAtRest bank;
  const auto& [s, u, p, j] = bank;
  const SparseMatrix b = s.mass(u, p);
  const Spectrum sp = pencil_spectrum(j, b, false, s.finite_eigenvalue_count(), {});
  ASSERT_EQ(sp.values.size(), 20);
  const CMatrix jd = Matrix(j).cast<Complex>(), bd = Matrix(b).cast<Complex>();
  const double size = Matrix(j).norm() + Matrix(b).norm();
  for (bool sparse : {false, true}) {
    for (const Complex& l : sp.values) {
      const CVector z = pencil_eigenvector(j, b, l, sparse);
      ASSERT_EQ(z.size(), 50) << l;
      EXPECT_NEAR(z.norm(), 1.0, 1e-12);
      EXPECT_LT((jd * z - l * (bd * z)).norm(), 1e-10 * size * (1.0 + std::abs(l))) << l;
      EXPECT_GT((bd * z).norm(), 1e-3) << "a vector of an infinite eigenvalue for " << l;
    }
    EXPECT_EQ(pencil_eigenvector(j, b, Complex(0.3, 1.7), sparse).size(), 0);
  }
}

TEST(PencilSpectrum, ANonFiniteJacobianIsAnErrorNotAnAnswerOrAHang) {
  // An overflowed entry (an AD pass through a state far out of range) in a constrained
  // pencil: neither the deflation nor the shift-invert fallback may loop on it or return
  // eigenvalues.
  const BankAtRest bank;
  const auto& [s, u, p, j] = bank;
  // (0, 3): a kinematic row x' = vx with a vy entry, whose infinity would reach the
  // deflation's balance alone, no NaN beside it (before the deflation refused non-finite
  // pencils, its scaling loop ran for ever there); (7, 8): a dynamic row's. The sparse
  // path asked for 4 eigenvalues, so that it computes a part of the 20 (shift-invert
  // Arnoldi on UMFPACK's factors), not the dense spectrum.
  for (const auto& [row, col, bad] :
       {std::tuple{0, 3, INFINITY}, std::tuple{0, 3, -INFINITY}, std::tuple{7, 8, INFINITY}, std::tuple{7, 8, NAN}}) {
    SparseMatrix jb = j;
    jb.coeffRef(row, col) = bad;
    for (const EigenMethod method : {EigenMethod::dense, EigenMethod::sparse}) {
      EigenOptions eo;
      eo.method = method;
      eo.sparse_count = 4;
      EXPECT_THROW((void)pencil_spectrum(jb, s.mass(u, p), false, s.finite_eigenvalue_count(), eo),
                   shimmy::NumericalError)
          << bad << " at " << row << ", " << col;
    }
  }
}

}  // namespace
}  // namespace shimmy::analyse
