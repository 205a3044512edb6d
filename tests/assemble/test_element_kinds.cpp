// The element kinds added through the registries (assemble/joints/registry.h,
// assemble/tires/registry.h), each against a closed form:
//  - a block on a planar joint with two springs: one translation in the plane on its own
//    spring, the other translation and the rotation about the normal coupled through an
//    off-centre spring; the reaction of the plane carries the weight;
//  - the castering wheel on a tire with the tread-width moment -kappa psi'/V, which is the
//    caster with its yaw damping raised by kappa/V.
#include "analyse/bifurcation.h"
#include "analyse/derivative_check.h"
#include "assemble/budget.h"
#include "assemble/model_file.h"
#include "assemble/multibody.h"
#include "io/error.h"
#include "stages/multibody_ad.h"
#include "tests/support/multibody.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace shimmy::assemble {
namespace {

using analyse::AutoDiffSystem;
using analyse::Vector;

using test::as_vector;
using test::caster_text;

analyse::Spectrum spectrum(const analyse::System& s, const Vector& u, const Vector& p) {
  return test::dense_spectrum(s, u, p);
}

std::vector<double> sorted_magnitudes(const analyse::Spectrum& s) {
  std::vector<double> w;
  for (const auto& l : s.values) w.push_back(std::abs(l));
  std::sort(w.begin(), w.end());
  return w;
}

// --- planar joint ---------------------------------------------------------------------------------
// A block (mass m, inertia Iyy about the plane's normal y) in the plane y = 0 (x-z), gravity
// along -y, so that the plane carries the weight. Spring 1 (k1) along x at the centre of
// mass; spring 2 (k2) along z at x = a. Both springs at their free lengths. Linear modes:
//   x:         omega^2 = k1 / m,
//   (z, th_y): K = k2 [1, -a; -a, a^2], M = diag(m, Iyy): omega^2 = k2 (1/m + a^2/Iyy) and 0.
struct Block {
  double m = 3.0, ixx = 0.2, iyy = 0.5, izz = 0.3, k1 = 1200.0, k2 = 800.0, a = 0.25, g = 9.81, len = 0.4;
};

std::string block_model(const Block& b) {
  return fmt::format(R"(
name = "block on a plane"
gravity = [0, {g}, 0]
[bodies.block]
mass = {m}
inertia = [{ixx}, {iyy}, {izz}]
[markers.plane]
body = "ground"
z = [0, 1, 0]
[markers.pad]
body = "block"
z = [0, 1, 0]
[markers.anchor1]
body = "ground"
position = [{nl}, 0, 0]
[markers.anchor2]
body = "ground"
position = [{a}, 0, {nl}]
[markers.tip]
body = "block"
position = [{a}, 0, 0]
[joints.slide]
type = "planar"
i = "plane"
j = "pad"
[forces.spring1]
type = "translational"
i = "anchor1"
j = "pad"
stiffness = {k1}
free_length = {len}
[forces.spring2]
type = "translational"
i = "anchor2"
j = "tip"
stiffness = {k2}
free_length = {len}
)",
                     fmt::arg("g", -b.g), fmt::arg("m", b.m), fmt::arg("ixx", b.ixx), fmt::arg("iyy", b.iyy),
                     fmt::arg("izz", b.izz), fmt::arg("nl", -b.len), fmt::arg("a", b.a), fmt::arg("k1", b.k1),
                     fmt::arg("k2", b.k2), fmt::arg("len", b.len));
}

TEST(PlanarJoint, LeavesTwoTranslationsAndOneRotationWithTheirClosedFormModes) {
  const Block b;
  const Model model = read_model_text(block_model(b), "block.toml");
  ASSERT_EQ(model.joints.size(), 1u);
  EXPECT_EQ(model.joints[0].equations(), 3);
  AutoDiffSystem<Multibody> s{Multibody(model)};
  EXPECT_EQ(s.finite_eigenvalue_count(), 2 * 3);
  const Budget budget = dof_budget(s.model(), s.model().initial_state(), {});
  EXPECT_EQ(budget.joint_constraints, 3);
  EXPECT_EQ(budget.independent, 3);
  EXPECT_TRUE(budget.redundant.empty());

  Vector u = as_vector(s.model().initial_state());
  const Vector p = Vector::Zero(0);
  ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
  // The block stays where it is; the plane's multiplier carries the whole weight.
  EXPECT_LT((u.head(3)).norm(), 1e-12);
  const int lambda = s.model().layout().lambda(0);  // the along(z) row: (A_i z) . (P_j - P_i)
  EXPECT_NEAR(std::abs(u[lambda]), b.m * b.g, 1e-9 * b.m * b.g);
  EXPECT_NEAR(u[lambda + 1], 0.0, 1e-9);
  EXPECT_NEAR(u[lambda + 2], 0.0, 1e-9);

  const analyse::Spectrum sp = spectrum(s, u, p);
  ASSERT_EQ(sp.values.size(), 6);
  for (const auto& l : sp.values) EXPECT_NEAR(l.real(), 0.0, 1e-8);
  const std::vector<double> w = sorted_magnitudes(sp);
  const double w_x = std::sqrt(b.k1 / b.m), w_zt = std::sqrt(b.k2 * (1 / b.m + b.a * b.a / b.iyy));
  EXPECT_NEAR(w[0], 0.0, 1e-6);
  EXPECT_NEAR(w[1], 0.0, 1e-6);
  const double lo = std::min(w_x, w_zt), hi = std::max(w_x, w_zt);
  EXPECT_NEAR(w[2], lo, 1e-9 * lo);
  EXPECT_NEAR(w[3], lo, 1e-9 * lo);
  EXPECT_NEAR(w[4], hi, 1e-9 * hi);
  EXPECT_NEAR(w[5], hi, 1e-9 * hi);
}

TEST(PlanarJoint, ExactJacobianMatchesFiniteDifferencesAwayFromRest) {
  AutoDiffSystem<Multibody> s{Multibody(read_model_text(block_model(Block{}), "block.toml"))};
  Vector u = as_vector(s.model().initial_state());
  for (int i = 0; i < u.size(); ++i) u[i] += 0.05 * std::sin(1.3 * i + 0.7);
  const analyse::JacobianCheck jc = analyse::check_jacobian(s, u, Vector::Zero(0), {.tolerance = 1e-7});
  EXPECT_TRUE(jc.fu.ok) << "F_u " << jc.fu.describe();
}

// --- tread-width tire -----------------------------------------------------------------------------

/// The caster with the tire model `model` (and its extra keys).
std::string caster_with(const std::string& tire_lines) {
  std::string text = caster_text();
  const auto at = text.find("[tires.wheel]");
  EXPECT_NE(at, std::string::npos);
  text.insert(text.find('\n', at) + 1, tire_lines);
  return text;
}

TEST(TreadWidthTire, IsTheCasterWithItsYawDampingRaisedByKappaOverV) {
  const double kappa = 40.0;  // N m^2/rad: at 10 m/s, 4 N m s/rad on top of c = 20
  AutoDiffSystem<Multibody> s{Multibody(read_model_text(
      caster_with(fmt::format("model = \"tread_width\"\ntread_width_coefficient = {}\n", kappa)), "caster.toml"))};
  const test::Caster ref;  // data/caster/model.toml in closed form
  for (double v : {2.0, 10.0, 30.0}) {
    Vector p = as_vector(s.model().model().parameter_values());
    p[s.parameter_index("V")] = v;
    Vector u = as_vector(s.model().initial_state());
    ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
    test::expect_each_near_one_of(spectrum(s, u, p), ref.eigenvalues(v, kappa / v), 1e-8, fmt::format("V = {}", v));
  }
}

TEST(TreadWidthTire, ExactJacobianMatchesFiniteDifferencesAndZeroKappaIsThePointContactTire) {
  const std::string text = caster_with("model = \"tread_width\"\ntread_width_coefficient = 40.0\n");
  AutoDiffSystem<Multibody> s{Multibody(read_model_text(text, "caster.toml"))};
  Vector u = as_vector(s.model().initial_state());
  for (int i = 0; i < u.size(); ++i) u[i] += 0.05 * std::sin(1.7 * i + 0.3);
  const Vector p = as_vector(s.model().model().parameter_values());
  const analyse::JacobianCheck jc = analyse::check_jacobian(s, u, p, {.tolerance = 1e-7});
  EXPECT_TRUE(jc.fu.ok) << "F_u " << jc.fu.describe();
  EXPECT_TRUE(jc.fp.ok) << "F_p " << jc.fp.describe();

  // With kappa = 0 the residual is the relaxation tire's, to the last bit.
  AutoDiffSystem<Multibody> zero{Multibody(
      read_model_text(caster_with("model = \"tread_width\"\ntread_width_coefficient = 0.0\n"), "caster.toml"))};
  AutoDiffSystem<Multibody> plain{Multibody(read_model_text(caster_text(), "caster.toml"))};
  Vector f0(u.size()), f1(u.size());
  zero.residual(u, p, f0);
  plain.residual(u, p, f1);
  EXPECT_EQ((f0 - f1).cwiseAbs().maxCoeff(), 0.0);
  // And with kappa the only change is the moment on the fork, -kappa psi' / |V_x| about the
  // vertical, which opposes the yaw rate.
  Vector f2(u.size());
  s.residual(u, p, f2);
  const int w = s.model().layout().v(0) + 3;  // the fork's w_x, w_y, w_z rows
  for (int i = 0; i < u.size(); ++i) {
    if (i < w || i > w + 2) {
      EXPECT_EQ(f2[i], f1[i]) << s.model().state_names()[i];
    }
  }
  ASSERT_GT(std::abs(u[w + 2]), 0.01);
  EXPECT_LT((f2[w + 2] - f1[w + 2]) * u[w + 2], 0.0);
}

TEST(ElementKinds, ATireIsAtZeroSlipWhereTheRoundingOfItsSlipShapesTheLawsCubicTerm) {
  // |alpha| is rounded at 1e-6 rad: its third derivative is 1 % of the law's cubic term at
  // 4.6e-5 rad of steady slip (Multibody::tires_at_zero_slip). The nose gear at 8 kN runs
  // at 7.6e-5 rad, where l1 is the tire's: it had been flagged (below 1e-4 rad).
  const Multibody mb(read_model_text(caster_text(), "caster.toml"));
  std::vector<double> u = mb.initial_state();
  const std::vector<double> p = mb.model().parameter_values();
  const double c = 2.0e4;  // data/caster/model.toml's cornering stiffness [N/rad]
  const auto y = static_cast<std::size_t>(mb.layout().tire(0));
  for (const double slip : {0.0, 1e-6, 4.0e-5}) {
    u[y] = slip * c;
    EXPECT_EQ(mb.tires_at_zero_slip(u, p), std::vector<std::string>{"wheel"}) << slip;
  }
  for (const double slip : {5.0e-5, 7.6e-5, -7.6e-5, 1e-3}) {
    u[y] = slip * c;
    EXPECT_TRUE(mb.tires_at_zero_slip(u, p).empty()) << slip;
  }
}

TEST(ElementKinds, AnUnknownKindIsRefusedWithEveryRegisteredName) {
  std::string text = caster_text();
  text.replace(text.find("type = \"revolute\""), 17, "type = \"hinge\"");
  try {
    (void)read_model_text(text, "caster.toml");
    FAIL() << "an unknown joint type was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("caster.toml"), std::string::npos) << m;
    for (const char* kind : {"revolute", "point_on_curve", "planar"}) EXPECT_NE(m.find(kind), std::string::npos) << m;
  }
  std::string tire = caster_with("model = \"brush\"\n");
  try {
    (void)read_model_text(tire, "caster.toml");
    FAIL() << "an unknown tire model was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    for (const char* kind : {"relaxation", "string", "tread_width"}) EXPECT_NE(m.find(kind), std::string::npos) << m;
  }
  // A tread-width tire without its coefficient names the missing key.
  try {
    (void)read_model_text(caster_with("model = \"tread_width\"\n"), "caster.toml");
    FAIL() << "a tread-width tire without its coefficient was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tread_width_coefficient"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace shimmy::assemble
