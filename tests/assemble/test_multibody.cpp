// The multibody equations against closed forms: a compound pendulum's small-oscillation
// frequency, a four-bar linkage's DOF count and a redundant joint named, the exact
// Jacobian against finite differences, and a castering wheel on a yaw damper with a
// relaxation-length tire whose Routh-Hurwitz stability boundary in V the continuation of
// the assembled model must reproduce. Bad model files give file:line messages.
#include "analyse/bifurcation.h"
#include "analyse/deflation.h"
#include "analyse/derivative_check.h"
#include "assemble/budget.h"
#include "assemble/model_file.h"
#include "assemble/multibody.h"
#include "io/error.h"
#include "stages/multibody_ad.h"
#include "tests/support/multibody.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <fstream>
#include <sstream>

namespace shimmy::assemble {
namespace {

using analyse::AutoDiffSystem;
using analyse::Vector;

using test::as_vector;
using test::Caster;
using test::read_text;

std::string test_data(const std::string& name) { return read_text(std::string(SHIMMY_TEST_DATA) + "/" + name); }

const std::string kCaster = test::caster_text();

analyse::Spectrum spectrum(const analyse::System& s, const Vector& u, const Vector& p) {
  return test::dense_spectrum(s, u, p);
}

// --- compound pendulum ---------------------------------------------------------------------------

std::string pendulum(double d, const std::string& joint = "revolute") {
  return fmt::format(R"(
name = "pendulum"
gravity = [0, 0, -9.81]
[bodies.bob]
mass = 2.0
inertia = [0.03, 0.05, 0.07]
position = [0, 0, {0}]
[markers.hinge_ground]
body = "ground"
z = [0, 1, 0]
[markers.hinge_bob]
body = "bob"
position = [0, 0, {1}]
z = [0, 1, 0]
[joints.hinge]
type = "{2}"
i = "hinge_ground"
j = "hinge_bob"
)",
                     -d, d, joint);
}

TEST(Multibody, CompoundPendulumSmallOscillationFrequency) {
  const double d = 0.4, m = 2.0, iyy = 0.05, g = 9.81;
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(pendulum(d), "pendulum.toml")));
  const Vector u0 = as_vector(s.model().initial_state());
  const Vector p = Vector::Zero(0);
  Vector u = u0;
  const auto r = analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false);
  ASSERT_TRUE(r.converged);
  EXPECT_LT((u.head(7) - u0.head(7)).norm(), 1e-12);  // hanging straight down
  const analyse::Spectrum sp = spectrum(s, u, p);
  ASSERT_EQ(sp.values.size(), 2);
  const double omega = std::sqrt(m * g * d / (iyy + m * d * d));
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(sp.values[k].real(), 0.0, 1e-9);
    EXPECT_NEAR(std::abs(sp.values[k].imag()), omega, 1e-9);
  }
  // A spherical joint: the pendulum swings in x and y with the pivot-inertia frequencies
  // and spins freely about the vertical (two zero eigenvalues).
  AutoDiffSystem<Multibody> sph(Multibody(read_model_text(pendulum(d, "spherical"), "pendulum.toml")));
  EXPECT_EQ(sph.finite_eigenvalue_count(), 6);
  const analyse::Spectrum ss = spectrum(sph, as_vector(sph.model().initial_state()), p);
  std::vector<double> w;
  for (const auto& l : ss.values) w.push_back(std::abs(l));
  std::sort(w.begin(), w.end());
  EXPECT_NEAR(w[0], 0.0, 1e-6);
  EXPECT_NEAR(w[1], 0.0, 1e-6);
  EXPECT_NEAR(w[2], omega, 1e-9);  // about y: the larger pivot inertia
  EXPECT_NEAR(w[4], std::sqrt(m * g * d / (0.03 + m * d * d)), 1e-9);
}

TEST(Multibody, ExactJacobianAndMassMatchFiniteDifferences) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kCaster, "caster.toml")));
  const int n = s.dimension();
  Vector u = as_vector(s.model().initial_state());
  // A general state: yawed, moving, with multipliers and tire forces.
  for (int i = 0; i < n; ++i) u[i] += 0.05 * std::sin(1.7 * i + 0.3);
  const Vector p = as_vector(s.model().model().parameter_values());
  const analyse::JacobianCheck jc = analyse::check_jacobian(s, u, p, {.tolerance = 1e-7});
  EXPECT_TRUE(jc.fu.ok) << "F_u " << jc.fu.describe();
  EXPECT_TRUE(jc.fp.ok) << "F_p " << jc.fp.describe();
}

/// The multibody model without its sparsity declaration: the dense AD reference.
struct DenseMultibody {
  Multibody mb;
  int dimension() const { return mb.dimension(); }
  std::vector<std::string> parameter_names() const { return mb.parameter_names(); }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    mb.rhs<T>(u, p, f);
  }
};

// --- four-bar linkage ------------------------------------------------------------------------------

std::string four_bar(const std::string& coupler_rocker) {
  // Ground pivots at (0,0,0) and (0.4,0,0); crank 0.1 up to (0,0,0.1); coupler to
  // (0.4,0,0.3); rocker down to (0.4,0,0). Planar in x-z: hinge axes along y.
  return fmt::format(R"(
name = "four-bar"
[bodies.crank]
mass = 1.0
inertia = [0.01, 0.01, 0.01]
position = [0, 0, 0.05]
[bodies.coupler]
mass = 1.0
inertia = [0.01, 0.01, 0.01]
position = [0.2, 0, 0.2]
[bodies.rocker]
mass = 1.0
inertia = [0.01, 0.01, 0.01]
position = [0.4, 0, 0.15]
[markers.g1]
body = "ground"
z = [0, 1, 0]
[markers.g2]
body = "ground"
position = [0.4, 0, 0]
z = [0, 1, 0]
[markers.crank_a]
body = "crank"
position = [0, 0, -0.05]
z = [0, 1, 0]
[markers.crank_b]
body = "crank"
position = [0, 0, 0.05]
z = [0, 1, 0]
[markers.coupler_a]
body = "coupler"
position = [-0.2, 0, -0.1]
z = [0, 1, 0]
[markers.coupler_b]
body = "coupler"
position = [0.2, 0, 0.1]
z = [0, 1, 0]
[markers.rocker_a]
body = "rocker"
position = [0, 0, 0.15]
z = [{1}]
[markers.rocker_b]
body = "rocker"
position = [0, 0, -0.15]
z = [0, 1, 0]
[joints.ground_crank]
type = "revolute"
i = "g1"
j = "crank_a"
[joints.crank_coupler]
type = "spherical"
i = "crank_b"
j = "coupler_a"
[joints.coupler_rocker]
type = "{0}"
i = "coupler_b"
j = "rocker_a"
[joints.rocker_ground]
type = "revolute"
i = "g2"
j = "rocker_b"
)",
                     coupler_rocker, coupler_rocker == "universal" ? "1, 0, 0" : "0, 1, 0");
}

TEST(Multibody, DeclaredSparsityGivesTheDenseJacobianExactly) {
  for (bool stabilized : {false, true}) {
    const Model m = read_model_text(four_bar("universal") + kCaster.substr(kCaster.find("[parameters]")),
                                    "four_bar_and_caster.toml");
    AutoDiffSystem<Multibody> sparse(Multibody(m, stabilized));
    AutoDiffSystem<DenseMultibody> dense(DenseMultibody{Multibody(m, stabilized)});
    Vector u = as_vector(sparse.model().initial_state());
    for (int i = 0; i < u.size(); ++i) u[i] += 0.03 * std::cos(0.9 * i + 0.2);
    const Vector p = as_vector(m.parameter_values());
    analyse::SparseMatrix js, jd;
    sparse.jacobian(u, p, js, nullptr);
    dense.jacobian(u, p, jd, nullptr);
    EXPECT_EQ((analyse::Matrix(js) - analyse::Matrix(jd)).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT(sparse.colors(), u.size());  // two mechanisms side by side share colours
    // B from its own (body-block) pattern against its columns B e_j, product by product.
    const analyse::Matrix b(sparse.mass(u, p));
    analyse::Matrix columns(u.size(), u.size());
    for (int j = 0; j < u.size(); ++j) columns.col(j) = sparse.mass_times(u, p, Vector::Unit(u.size(), j));
    EXPECT_LE((b - columns).cwiseAbs().maxCoeff(), 1e-15 * columns.cwiseAbs().maxCoeff());
    EXPECT_GT(columns.cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Multibody, StabilisedVelocityRowsAreTheRatesOfTheJointEquations) {
  // Revolute, universal and spherical joints with a tire (the four-bar beside the caster),
  // and two point-on-curve bearings with their own coordinates (the piston).
  for (const auto& [text, name] :
       {std::pair{four_bar("universal") + kCaster.substr(kCaster.find("[parameters]")), "four_bar_and_caster.toml"},
        std::pair{test_data("piston.toml"), "piston.toml"}}) {
    SCOPED_TRACE(name);
    const Model m = read_model_text(text, name);
    AutoDiffSystem<Multibody> s(Multibody(m, /*stabilized=*/true));
    const Layout& l = s.model().layout();
    test::expect_velocity_rows_are_constraint_rates(s, l, test::moving(l, as_vector(s.model().initial_state())),
                                                    as_vector(m.parameter_values()));
  }
}

TEST(Multibody, FourBarHasOneDegreeOfFreedomAndARedundantJointIsNamed) {
  {
    const Multibody mb(read_model_text(four_bar("universal"), "four_bar.toml"));
    const auto u0 = mb.initial_state();
    const Budget b = dof_budget(mb, u0, {});
    EXPECT_EQ(b.body_coordinates, 21);
    EXPECT_EQ(b.joint_constraints, 5 + 3 + 4 + 5);
    EXPECT_EQ(b.rank, 17);
    EXPECT_EQ(b.independent, 1);
    EXPECT_EQ(b.independent_states, 2);
    EXPECT_TRUE(b.redundant.empty());
    EXPECT_TRUE(redundant_joints(mb, u0, {}).empty());
    EXPECT_EQ(b.free_motion.size(), 3u);  // all three links move in the one DOF
  }
  {
    // A deliberately redundant joint: a second hinge where the rocker already has one.
    const Multibody mb(read_model_text(four_bar("universal") + R"(
[joints.extra_hinge]
type = "revolute"
i = "g2"
j = "rocker_b"
)",
                                       "four_bar.toml"));
    const Budget b = dof_budget(mb, mb.initial_state(), {});
    ASSERT_EQ(b.redundant.size(), 1u);
    EXPECT_NE(b.redundant[0].find("extra_hinge"), std::string::npos) << b.redundant[0];
    EXPECT_NE(b.redundant[0].find("5 of its 5"), std::string::npos) << b.redundant[0];
    EXPECT_EQ(b.rank, 17);
    // The quick check names the same joint (its one rank test fails, then it goes by joint).
    EXPECT_EQ(redundant_joints(mb, mb.initial_state(), {}), b.redundant);
  }
  {
    // All-revolute in 3D: the planar loop closes with a dependent equation.
    const Multibody mb(read_model_text(four_bar("revolute"), "four_bar.toml"));
    const Budget b = dof_budget(mb, mb.initial_state(), {});
    ASSERT_EQ(b.redundant.size(), 1u);
    EXPECT_EQ(redundant_joints(mb, mb.initial_state(), {}), b.redundant);
    EXPECT_EQ(b.rank, 17);
    EXPECT_EQ(b.independent, 1);
  }
}

// --- point on curve -------------------------------------------------------------------------------

TEST(Multibody, PistonOnTwoPointOnCurveBearingsSlidesAndTurns) {
  // Two bearings on the piston slide on the cylinder's axis (a curve between two markers):
  // 2 x 2 DOFs removed, leaving the axial slide and the turn about the axis, whose
  // frequencies with an axial spring k and a torsion spring kt are sqrt(k/m) and sqrt(kt/Izz).
  const std::string text = test_data("piston.toml");
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "piston.toml")));
  const Budget b = dof_budget(s.model(), s.model().initial_state(), {});
  EXPECT_EQ(b.extra_joint_coordinates, 2);
  EXPECT_EQ(b.generalized, 7 + 2);
  EXPECT_EQ(b.rank, 6);
  EXPECT_EQ(b.independent, 2);
  EXPECT_TRUE(b.redundant.empty());
  EXPECT_EQ(s.finite_eigenvalue_count(), 4);
  Vector u = as_vector(s.model().initial_state());
  // The curve coordinates start at the bearings' projections.
  EXPECT_NEAR(u[s.model().layout().curve(0)], 0.4, 1e-12);
  EXPECT_NEAR(u[s.model().layout().curve(1)], 0.6, 1e-12);
  const Vector p(0);
  ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
  const analyse::Spectrum sp = spectrum(s, u, p);
  std::vector<double> w;
  for (const auto& l : sp.values) {
    EXPECT_NEAR(l.real(), 0.0, 1e-8);
    if (l.imag() > 0) w.push_back(l.imag());
  }
  std::sort(w.begin(), w.end());
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NEAR(w[0], std::sqrt(20.0 / 0.05), 1e-9);
  EXPECT_NEAR(w[1], std::sqrt(1000.0 / 2.0), 1e-9);

  // The curve coordinates are algebraic unknowns that are not multipliers (J22 != 0): the
  // exact deflation eliminates them instead of falling back to shift-invert, and its
  // eigenvectors are those of the full pencil, J q = lambda B q.
  analyse::SparseMatrix jac;
  s.jacobian(u, p, jac, nullptr);
  const analyse::Matrix jd(jac), bd(s.mass(u, p));
  const auto d = analyse::deflate_hessenberg(jd, bd, true);
  ASSERT_TRUE(d.has_value());
  ASSERT_EQ(d->values.size(), 4);
  for (int k = 0; k < 4; ++k) {
    const auto l = d->values[k];
    EXPECT_NEAR(l.real(), 0.0, 1e-9 * std::abs(l));
    EXPECT_TRUE(std::abs(std::abs(l) - w[0]) < 1e-9 * w[0] || std::abs(std::abs(l) - w[1]) < 1e-9 * w[1]) << l;
    const analyse::CVector q = d->vectors.col(k);
    const double res = (jd.cast<analyse::Complex>() * q - l * (bd.cast<analyse::Complex>() * q)).norm();
    EXPECT_LT(res, 1e-9 * (jd.norm() + std::abs(l) * bd.norm()) * q.norm());
  }
}

TEST(CasteringWheel, TireOffTheRunwayCarriesNoForceAndNoSpuriousStiffness) {
  // The caster with a radial-stiffness tire, the runway 0.1 m below its contact point: the
  // smoothed load is a vanishing positive number and the side force vanishes with it, so
  // the yaw is held by nothing but its spring: no tire stiffness of either sign appears
  // (a negative smoothed load used to give -5e11 N/rad, a spurious divergence).
  std::string text = kCaster;
  const auto at = text.find("load = \"Fz\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("load = \"Fz\"").size(), "radial_stiffness = 1e6\nrunway_height = -0.4");
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "lifted.toml")));
  Vector p = as_vector(s.model().model().parameter_values());
  Vector u = as_vector(s.model().initial_state());
  analyse::SparseMatrix j;
  s.jacobian(u, p, j, nullptr);
  const int y = s.model().layout().tire(0);
  const analyse::Matrix jd(j);
  // On the runway the tire's row has entries of C V = 2e5 (N/rad per s); off it, a
  // millionth of that at most.
  const double cv = 2e4 * 10.0;
  for (int c = 0; c < jd.cols(); ++c)
    if (c != y && c != y + 1) {
      EXPECT_LT(std::abs(jd(y, c)), 1e-6 * cv) << s.model().state_names()[c];
    }
  Vector f;
  s.residual(u, p, f);
  EXPECT_LT(std::abs(f[y]), 1e-9);
}

// --- castering wheel ---------------------------------------------------------------------------------
// The closed form (Routh-Hurwitz) is in tests/support/multibody.h.

/// The equilibrium branch of a caster model in V (parameter 0) from 1 m/s up to v_max.
analyse::Branch speed_branch(AutoDiffSystem<Multibody>& s, double v_max) {
  Vector p = as_vector(s.model().model().parameter_values());
  p[0] = 1.0;
  Vector u = as_vector(s.model().initial_state());
  if (!analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged) {
    ADD_FAILURE() << "no equilibrium at V = 1 m/s";
    return {};
  }
  analyse::BranchOptions o;
  o.continuation.parameter_max = v_max;
  o.continuation.max_step = 5.0;
  return analyse::continue_equilibria(s, u, p, 0, o);
}

TEST(CasteringWheel, LinearModesMatchTheClosedFormModel) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kCaster, "caster.toml")));
  EXPECT_EQ(s.finite_eigenvalue_count(), 4);
  const Caster ref;
  for (double v : {2.0, 10.0, 30.0}) {
    Vector p = as_vector(s.model().model().parameter_values());
    p[s.parameter_index("V")] = v;
    Vector u = as_vector(s.model().initial_state());
    ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
    const analyse::Spectrum sp = spectrum(s, u, p);
    test::expect_each_near_one_of(sp, ref.eigenvalues(v), 1e-8, fmt::format("V = {}", v));
  }
}

TEST(CasteringWheel, ContinuationInSpeedFindsTheRouthHurwitzHopfPoints) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kCaster, "caster.toml")));
  const Caster ref;
  const auto [v1, v2] = ref.hopf_speeds();
  ASSERT_NEAR(v1, 15 - std::sqrt(125.0), 1e-12);
  ASSERT_EQ(s.parameter_index("V"), 0);  // file order
  const analyse::Branch br = speed_branch(s, 40.0);
  std::vector<const analyse::SpecialPoint*> hb;
  for (const auto& sp : br.special)
    if (sp.type == analyse::PointType::hopf) hb.push_back(&sp);
  ASSERT_EQ(hb.size(), 2u);
  EXPECT_NEAR(hb[0]->p[0], v1, 1e-9 * v1);
  EXPECT_NEAR(hb[1]->p[0], v2, 1e-9 * v2);
  EXPECT_NEAR(hb[0]->omega, std::sqrt(ref.omega_squared(v1)), 1e-8);
  EXPECT_NEAR(hb[1]->omega, std::sqrt(ref.omega_squared(v2)), 1e-8);
  EXPECT_TRUE(std::isfinite(hb[0]->l1));
  // Stable, unstable between the Hopf speeds, stable again.
  EXPECT_EQ(br.unstable.front(), 0);
  EXPECT_EQ(br.unstable.back(), 0);
}

// A step over the whole unstable interval (3.82 to 26.18 m/s) has no unstable eigenvalue at
// either end: the counts alone found no Hopf point, and the branch to 40 m/s ended at 80.
// The yaw-tire pair moves by more than a quarter of its size in such a step, which is looked
// at in between; the branch ends on its bound.
TEST(CasteringWheel, AStepOverTheWholeUnstableIntervalStillFindsBothHopfPoints) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kCaster, "caster.toml")));
  const auto [v1, v2] = Caster{}.hopf_speeds();
  for (const double step : {30.0, 39.0}) {
    SCOPED_TRACE(step);
    Vector p = as_vector(s.model().model().parameter_values());
    p[0] = 1.0;
    Vector u = as_vector(s.model().initial_state());
    ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
    analyse::BranchOptions o;
    o.continuation.parameter_min = 1.0 - 1e-9;
    o.continuation.parameter_max = 40.0;
    o.continuation.initial_step = step;
    o.continuation.max_step = 40.0;
    const analyse::Branch br = analyse::continue_equilibria(s, u, p, 0, o);
    std::vector<double> hopf;
    for (const auto& sp : br.special)
      if (sp.type == analyse::PointType::hopf && sp.located) hopf.push_back(sp.p[0]);
    ASSERT_EQ(hopf.size(), 2u) << br.u.size() << " points";
    EXPECT_NEAR(hopf[0], v1, 1e-9 * v1);
    EXPECT_NEAR(hopf[1], v2, 1e-9 * v2);
    EXPECT_EQ(br.stop_reason, analyse::StopReason::parameter_bound);
    EXPECT_EQ(br.p.back()[0], 40.0);
  }
}

// Through V = 0 the aligning-moment lag -V/sigma crosses zero with F_V = 0 on the straight
// branch: a branch point at V = 0 exactly. Newton fails near it (the bordered Jacobian is
// singular there), so the bisection stops short: the point must then be reported detected,
// with a bracket that holds V = 0, not placed at the bisection's last point (it had been
// "located" at V = 0.015625, and at -0.015625 from the other side).
TEST(CasteringWheel, BranchPointAtZeroSpeedIsLocatedOrBracketedNeverMisplaced) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kCaster, "caster.toml")));
  for (const double from : {5.0, -5.0}) {
    SCOPED_TRACE(fmt::format("from V = {}", from));
    Vector p = as_vector(s.model().model().parameter_values());
    p[0] = from;
    Vector u = as_vector(s.model().initial_state());
    ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
    analyse::BranchOptions o;
    o.continuation.parameter_min = -5.0 - 1e-9;
    o.continuation.parameter_max = 5.0 + 1e-9;
    o.continuation.direction = from > 0 ? -1 : +1;
    o.continuation.max_step = 1.0;
    const analyse::Branch br = analyse::continue_equilibria(s, u, p, 0, o);
    std::vector<const analyse::SpecialPoint*> bp;
    for (const auto& sp : br.special)
      if (sp.type == analyse::PointType::branch_point) bp.push_back(&sp);
    ASSERT_EQ(bp.size(), 1u);
    if (bp[0]->located) {
      EXPECT_NEAR(bp[0]->p[0], 0.0, 1e-9);
    } else {
      EXPECT_LE(bp[0]->bracket_lo, 0.0);
      EXPECT_GE(bp[0]->bracket_hi, 0.0);
      EXPECT_LT(bp[0]->bracket_hi - bp[0]->bracket_lo, 0.1) << "the bisection's bracket, not the step's";
    }
    EXPECT_LE(bp[0]->bracket_lo, bp[0]->p[0]);
    EXPECT_GE(bp[0]->bracket_hi, bp[0]->p[0]);
  }
}

TEST(CasteringWheel, HopfCurveInSpeedAndDampingIsTheRouthHurwitzBoundary) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kCaster, "caster.toml")));
  const analyse::Branch br = speed_branch(s, 10.0);
  ASSERT_FALSE(br.special.empty());
  const int c_yaw = s.parameter_index("c_yaw");
  analyse::CurveOptions co;
  co.continuation.max_step = 2.0;
  co.continuation.max_points = 300;
  co.continuation.parameter_min = 0.5;
  co.continuation.parameter_max = 60.0;
  co.second_min = 2.0;
  co.second_max = 40.0;
  const analyse::Branch curve = analyse::continue_hopf_curve(s, br.special[0], 0, c_yaw, co);
  ASSERT_GT(curve.u.size(), 9u);  // points all along it to check (12, each step turning 0.2 rad)
  double c_max = 0;
  for (std::size_t i = 0; i < curve.u.size(); ++i) {
    Caster ref;
    ref.c = curve.p[i][c_yaw];
    const double v = curve.p[i][0];
    const double a2 = ref.c / ref.inertia + v / ref.sigma, a1 = ref.omega_squared(v),
                 a0 = (ref.k + ref.C * ref.e) * v / (ref.inertia * ref.sigma);
    EXPECT_NEAR(a2 * a1, a0, 1e-8 * a0) << "point " << i << ": V = " << v << ", c = " << ref.c;
    EXPECT_NEAR(curve.omega[i], std::sqrt(a1), 1e-8 * std::sqrt(a1));
    c_max = std::max(c_max, ref.c);
  }
  // The curve passes over its maximum damping (the most damping that still shimmies).
  EXPECT_GT(c_max, 24.0);
}

TEST(CasteringWheel, StretchedStringTireShiftsTheHopfSpeedsAsItsClosedFormSays) {
  // The straight-tangent string: the leading point a ahead of the contact slips at
  // (e - a) psi' + V psi, so a1 = (k + (c V + C e (e - a))/sigma)/I; the rest as before.
  const double a = 0.04;
  std::string text = kCaster;
  text.replace(text.find("pneumatic_trail = 0.0"), 21,
               fmt::format("pneumatic_trail = 0.0\nmodel = \"string\"\ncontact_half_length = {}", a));
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "string.toml")));
  const Caster ref;
  // a2 a1 = a0 with a2 = c/I + V/sigma, a1 = (k + (cV + C e (e-a))/sigma)/I, a0 = (k + C e) V/(I sigma):
  const double i = ref.inertia, sg = ref.sigma, c = ref.c, k = ref.k, e = ref.e, cc = ref.C;
  const double qa = c / (i * i * sg * sg),
               qb = c * c / (i * i * sg) + cc * e * (e - a) / (i * i * sg * sg) - (k + cc * e) / (i * sg) +
                    k / (i * i * sg),
               qc = c / (i * i) * (k + cc * e * (e - a) / sg);
  const double disc = std::sqrt(qb * qb - 4 * qa * qc);
  const double v1 = (-qb - disc) / (2 * qa), v2 = (-qb + disc) / (2 * qa);
  const analyse::Branch br = speed_branch(s, 60.0);
  std::vector<double> hb;
  for (const auto& sp : br.special)
    if (sp.type == analyse::PointType::hopf) hb.push_back(sp.p[0]);
  ASSERT_EQ(hb.size(), 2u);
  EXPECT_NEAR(hb[0], v1, 1e-8 * v1);
  EXPECT_NEAR(hb[1], v2, 1e-8 * v2);
  // The leading-point slip lowers the tire's yaw damping C e (e - a)/sigma: the shimmy range
  // is wider than with the relaxation tire (3.82 to 26.18 m/s).
  EXPECT_LT(hb[0], 15 - std::sqrt(125.0));
  EXPECT_GT(hb[1], 15 + std::sqrt(125.0));
}

// --- bad model files ------------------------------------------------------------------------------------

void expect_model_error(const std::string& text, const std::vector<std::string>& needles) {
  try {
    (void)read_model_text(text, "bad.toml");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "missing '" << n << "' in: " << msg;
  }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

TEST(ModelFile, AParametersRangeIsItsOwnNarrowedByTheKeysBoundToIt) {
  // c_yaw is a damping (0 .. 1e300), Fz a tire load (1e-300 .. 1e300), V a speed (any).
  const Model m = read_model_text(kCaster, "caster.toml");
  auto find = [&](const std::string& name) {
    for (const Parameter& p : m.parameters)
      if (p.name == name) return p;
    ADD_FAILURE() << name;
    return Parameter{};
  };
  EXPECT_EQ(find("c_yaw").min, 0.0);
  EXPECT_EQ(find("c_yaw").max, INFINITY);  // 1e300 stands for none
  EXPECT_NE(find("c_yaw").min_reason.find("key 'forces.yaw_damper.damping' takes 0 .. 1e+300"), std::string::npos)
      << find("c_yaw").min_reason;
  EXPECT_EQ(find("Fz").min, 1e-300);
  EXPECT_EQ(find("V").min, -INFINITY);
  EXPECT_EQ(find("V").max, INFINITY);
  // Its own min and max, narrowed by the keys: a V that may not be negative, a damping below 50.
  const Model own = read_model_text(replace(replace(kCaster, "V = { value = 10.0, unit = \"m/s\" }",
                                                    "V = { value = 10.0, unit = \"m/s\", min = 0.0 }"),
                                            "c_yaw = { value = 20.0, unit = \"N m s/rad\" }",
                                            "c_yaw = { value = 20.0, unit = \"N m s/rad\", min = -1.0, max = 50.0 }"),
                                    "caster.toml");
  EXPECT_EQ(own.parameters[0].min, 0.0);
  EXPECT_NE(own.parameters[0].min_reason.find("parameters.V.min"), std::string::npos) << own.parameters[0].min_reason;
  EXPECT_EQ(own.parameters[1].min, 0.0);  // the damping key's, above the parameter's own -1
  EXPECT_EQ(own.parameters[1].max, 50.0);
  expect_model_error(
      replace(kCaster, "V = { value = 10.0, unit = \"m/s\" }", "V = { value = 10.0, unit = \"m/s\", min = 20.0 }"),
      {"parameters.V.value", "outside the parameter's range [20, inf]"});
  expect_model_error(replace(kCaster, "V = { value = 10.0, unit = \"m/s\" }",
                             "V = { value = 10.0, unit = \"m/s\", min = 20.0, max = 5.0 }"),
                     {"parameters.V.min", "above max = 5"});
}

TEST(ModelFile, BadModelsGiveFileLineAndKey) {
  expect_model_error(replace(kCaster, "mass = 10.0", "mass = 10.0\ncolour = \"red\""),
                     {"bad.toml:", "colour", "bodies.fork"});
  expect_model_error(replace(kCaster, "mass = 10.0", "mass = -10.0"), {"bad.toml:", "bodies.fork.mass"});
  expect_model_error(replace(kCaster, "j = \"pivot_fork\"\n\n[forces", "j = \"nowhere\"\n\n[forces"),
                     {"bad.toml:", "joints.steering.j", "no marker 'nowhere'", "pivot_fork"});
  expect_model_error(replace(kCaster, "speed = \"V\"", "speed = \"W\""),
                     {"tires.wheel.speed", "'W'", "declared: V, c_yaw, k_yaw, Fz"});
  expect_model_error(replace(kCaster, "speed = \"V\"", "speed = \"Fz\""),
                     {"tires.wheel.speed", "expects a value in m/s", "'Fz' has unit 'N'"});
  expect_model_error(replace(kCaster, "unit = \"m/s\"", "unit = \"furlong\""), {"parameters.V.unit", "furlong"});
  expect_model_error(replace(kCaster, "type = \"revolute\"", "type = \"hinge\""), {"joints.steering.type", "hinge"});
  expect_model_error(replace(kCaster, "body = \"fork\"\nposition = [0.1", "body = \"frok\"\nposition = [0.1"),
                     {"markers.contact.body", "no body 'frok'"});
  expect_model_error(replace(kCaster, "friction = 0.8", "friction = nan"), {"tires.wheel.friction"});
  expect_model_error(replace(kCaster, "x = [1.0, 0.0, 0.0]", "x = [0.0, 0.0, 0.0]"),
                     {"bad.toml:33", "markers.contact.x", "the x axis is zero"});
  expect_model_error(replace(kCaster, "x = [1.0, 0.0, 0.0]", "x = [0.0, 0.0, 2.0]"),
                     {"bad.toml:33", "markers.contact.x", "parallel to z"});
}

}  // namespace
}  // namespace shimmy::assemble
