// Time simulation of assembled models with IDA: a free rigid body conserves momentum and
// energy; the castering wheel's runs decay outside the Routh-Hurwitz speed range and grow
// to a limit cycle inside it, at the Hopf frequency.
#include "analyse/bifurcation.h"
#include "analyse/simulation.h"
#include "assemble/model_file.h"
#include "assemble/multibody.h"
#include "stages/multibody_ad.h"

#include "tests/support/multibody.h"

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include <fstream>
#include <sstream>

namespace shimmy::assemble {
namespace {

using analyse::AutoDiffSystem;
using analyse::Vector;

using test::as_vector;

TEST(Simulation, FreeRigidBodyConservesMomentumAndEnergy) {
  const std::string text = R"(
name = "tumbling block"
[bodies.block]
mass = 3.0
inertia = [1.0, 2.0, 3.0]
position = [0.1, -0.2, 0.3]
)";
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "block.toml")));
  const Layout& l = s.model().layout();
  Vector u = as_vector(s.model().initial_state());
  // Tumbling near the intermediate axis (the unstable one) and drifting.
  const double w[3] = {0.05, 1.5, 0.1}, v[3] = {0.3, 0.1, -0.2};
  for (int k = 0; k < 3; ++k) {
    u[l.v(0) + k] = v[k];
    u[l.v(0) + 3 + k] = w[k];
  }
  const Vector p(0);
  analyse::SimulationOptions o;
  o.t_end = 20.0;
  o.output_interval = 0.05;
  o.rtol = 1e-9;
  o.atol = 1e-11;
  const analyse::Trajectory run = analyse::simulate(s, u, analyse::derivative_guess(s, u, p), p, o);
  auto invariants = [&](const Vector& x) {
    const Eigen::Quaterniond e(x[l.q(0) + 3], x[l.q(0) + 4], x[l.q(0) + 5], x[l.q(0) + 6]);
    const Eigen::Vector3d om(x[l.v(0) + 3], x[l.v(0) + 4], x[l.v(0) + 5]), vel(x[l.v(0)], x[l.v(0) + 1], x[l.v(0) + 2]);
    const Eigen::Vector3d jw = Eigen::Vector3d(1.0, 2.0, 3.0).cwiseProduct(om);
    const double energy = 0.5 * om.dot(jw) + 0.5 * 3.0 * vel.squaredNorm();
    const Eigen::Vector3d h = e.normalized().toRotationMatrix() * jw;  // global angular momentum
    return std::make_tuple(energy, h, 3.0 * vel, e.norm());
  };
  const auto [e0, h0, m0, n0] = invariants(run.u.front());
  double max_w_change = 0;
  for (const Vector& x : run.u) {
    const auto [e, h, m, nrm] = invariants(x);
    EXPECT_NEAR(e, e0, 1e-6 * e0);
    EXPECT_LT((h - h0).norm(), 1e-6 * h0.norm());
    EXPECT_LT((m - m0).norm(), 1e-12);
    EXPECT_NEAR(nrm, 1.0, 1e-9);
    max_w_change = std::max(max_w_change, std::abs(x[l.v(0) + 4] - w[1]));
  }
  // The tumble really happens (near the intermediate axis the body flips).
  EXPECT_GT(max_w_change, 1.0);
  // The centre of mass moves in a straight line at constant speed.
  const Vector& last = run.u.back();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(last[l.q(0) + k], u[l.q(0) + k] + v[k] * 20.0, 1e-7);
}

TEST(Simulation, SymmetricTopPrecessesAtTheSteadyRate) {
  // A top of mass m with its centre of mass at d above a spherical pivot, inertia A, A, C
  // about the centre of mass, tilted by theta. Steady precession at rate W with spin
  // component w3 requires m g d = W (C w3 - A' W cos theta), A' = A + m d^2 (Goldstein).
  const double m = 1.5, d = 0.1, a = 0.004, c = 0.006, g = 9.81, theta = 0.5, w3 = 60.0;
  const double ap = a + m * d * d, ct = std::cos(theta), st = std::sin(theta);
  const double omega = (c * w3 - std::sqrt(c * c * w3 * w3 - 4 * ap * ct * m * g * d)) / (2 * ap * ct);
  const std::string text = fmt::format(R"(
name = "top"
gravity = [0, 0, -9.81]
[bodies.top]
mass = {0}
inertia = [{2}, {2}, {3}]
position = [0, {4}, {5}]
x = [1, 0, 0]
z = [0, {6}, {7}]
[markers.pivot]
body = "ground"
[markers.tip]
body = "top"
position = [0, 0, {1}]
[joints.ball]
type = "spherical"
i = "pivot"
j = "tip"
)",
                                       m, -d, a, c, -d * st, d * ct, -st, ct);
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "top.toml"), /*stabilized=*/true));
  const Layout& l = s.model().layout();
  Vector u = as_vector(s.model().initial_state());
  // Body-axes angular velocity (0, W sin theta, w3); the centre of mass moves with w x r.
  const Eigen::Vector3d wb(0.0, omega * st, w3);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d rc(0.0, -d * st, d * ct);
  const Eigen::Vector3d vc = (r * wb).cross(rc);
  for (int k = 0; k < 3; ++k) {
    u[l.v(0) + k] = vc[k];
    u[l.v(0) + 3 + k] = wb[k];
  }
  // Reaction for the steady motion: m (a_c - g) with a_c the centripetal acceleration.
  const Eigen::Vector3d ac = Eigen::Vector3d(0, 0, omega).cross(Eigen::Vector3d(0, 0, omega).cross(rc));
  const Eigen::Vector3d reaction = m * (ac - Eigen::Vector3d(0, 0, -g));
  for (int k = 0; k < 3; ++k) u[l.lambda(k)] = -reaction[k];
  const Vector p(0);
  analyse::SimulationOptions o;
  o.t_end = 2.0 * M_PI / omega;  // one precession period
  o.output_interval = o.t_end / 200;
  o.rtol = 1e-9;
  o.atol = 1e-11;
  const analyse::Trajectory run = analyse::simulate(s, u, analyse::derivative_guess(s, u, p), p, o);
  double phi_prev = 0, phi_total = 0, max_nutation = 0;
  for (std::size_t i = 0; i < run.u.size(); ++i) {
    const Vector& x = run.u[i];
    const Eigen::Quaterniond e(x[3], x[4], x[5], x[6]);
    const Eigen::Vector3d axis = e.normalized().toRotationMatrix().col(2);
    const double phi = std::atan2(axis.y(), axis.x());
    if (i > 0) phi_total += std::remainder(phi - phi_prev, 2 * M_PI);
    phi_prev = phi;
    max_nutation = std::max(max_nutation, std::abs(std::acos(axis.z()) - theta));
  }
  // One full turn of the axis in one precession period, at constant tilt.
  EXPECT_NEAR(phi_total, 2 * M_PI, 1e-4);
  EXPECT_LT(max_nutation, 1e-5);
}

TEST(Simulation, PistonSlidesOnItsPointOnCurveBearings) {
  // The piston of test_multibody.cpp, released with an axial velocity: it oscillates along
  // the curve at sqrt(k/m) with constant amplitude, and its bearings stay on the axis.
  std::ifstream in(std::string(SHIMMY_TEST_DATA) + "/piston.toml");
  std::stringstream file;
  file << in.rdbuf();
  const std::string text = file.str();  // its torsion spring stays idle: nothing twists here
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "piston.toml"), /*stabilized=*/true));
  const Layout& l = s.model().layout();
  Vector u = as_vector(s.model().initial_state());
  u[l.v(0) + 2] = 0.5;       // axial velocity
  u[l.curve_rate(0)] = 0.5;  // the curve coordinates move with it (segment length 1)
  u[l.curve_rate(1)] = 0.5;
  const Vector p(0);
  analyse::SimulationOptions o;
  o.t_end = 2.0;
  o.output_interval = 0.001;
  const analyse::Trajectory run = analyse::simulate(s, u, analyse::derivative_guess(s, u, p), p, o);
  const analyse::Classification c = analyse::classify(run, l.q(0) + 2, 0.0);
  const double w = std::sqrt(1000.0 / 2.0);
  EXPECT_NEAR(c.frequency_hz, w / (2 * M_PI), 2e-3 * w / (2 * M_PI));
  EXPECT_NEAR(c.amplitude, 0.5 / w, 1e-3 * 0.5 / w);
  EXPECT_EQ(c.behaviour, analyse::Behaviour::marginal);
  for (const Vector& x : run.u) {
    EXPECT_NEAR(x[l.q(0)], 0.0, 1e-9);                      // no lateral motion
    EXPECT_NEAR(x[l.curve(1)] - x[l.curve(0)], 0.2, 1e-9);  // the bearings keep their spacing on the curve
  }
}

using test::caster_text;

/// The castering wheel's equilibrium at `speed` and its yaw-tire pair: the eigenvalue and
/// its eigenvector with a unit yaw (Euler parameter e3 ~ psi/2) component.
struct CasterMode {
  Vector u, p;
  analyse::Complex lambda;
  analyse::CVector q;
  int yaw = 0;
};
CasterMode caster_mode(double speed) {
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(caster_text(), "caster.toml")));
  CasterMode m;
  m.p = as_vector(s.model().model().parameter_values());
  m.p[s.parameter_index("V")] = speed;
  m.u = as_vector(s.model().initial_state());
  EXPECT_TRUE(analyse::solve_equilibrium(s, m.u, m.p, {.max_iterations = 30}, false).converged);
  analyse::SparseMatrix j;
  s.jacobian(m.u, m.p, j, nullptr);
  analyse::EigenOptions eo;
  eo.method = analyse::EigenMethod::dense;
  eo.vectors = true;
  const analyse::Spectrum sp = analyse::pencil_spectrum(j, s.mass(m.u, m.p), false, s.finite_eigenvalue_count(), eo);
  int k = 0;
  while (sp.values[k].imag() <= 0) ++k;  // the yaw-tire pair
  m.lambda = sp.values[k];
  m.yaw = s.model().layout().q(0) + 6;
  m.q = sp.vectors.col(k) / sp.vectors(m.yaw, k);
  return m;
}

analyse::Classification caster_run(double speed, double* hopf_frequency = nullptr) {
  const CasterMode m = caster_mode(speed);
  const Vector& u = m.u;
  const Vector& p = m.p;
  const int yaw = m.yaw;
  if (hopf_frequency) *hopf_frequency = m.lambda.imag() / (2 * M_PI);
  // Start on the pair's eigenvector: consistent with the constraints to first order.
  const double eps = 1e-5;
  // Simulate the stabilised (index-2) form: the same states plus the velocity multipliers.
  AutoDiffSystem<Multibody> g(Multibody(read_model_text(caster_text(), "caster.toml"), true));
  Vector u0 = Vector::Zero(g.dimension()), up0 = Vector::Zero(g.dimension());
  u0.head(u.size()) = u + eps * m.q.real();
  up0.head(u.size()) = eps * (m.lambda * m.q).real();
  analyse::SimulationOptions o;
  o.t_end = 12.0;
  o.output_interval = 0.004;
  const analyse::Trajectory run = analyse::simulate(g, u0, up0, p, o);
  return analyse::classify(run, yaw, u[yaw]);
}

TEST(Simulation, CasteringWheelDecaysOutsideAndShimmiesInsideTheHopfSpeeds) {
  // Hopf speeds 3.82 and 26.18 m/s (Routh-Hurwitz, test_multibody.cpp).
  EXPECT_EQ(caster_run(2.0).behaviour, analyse::Behaviour::decaying);
  EXPECT_EQ(caster_run(35.0).behaviour, analyse::Behaviour::decaying);
  double f = 0;
  const analyse::Classification inside = caster_run(10.0, &f);
  // Supercritical Hopf points (l1 < 0): the run grows and settles on a limit cycle, whose
  // frequency is below the linear one because the saturating tire is softer at amplitude.
  EXPECT_EQ(inside.behaviour, analyse::Behaviour::limit_cycle)
      << analyse::describe(inside.behaviour) << " growth " << inside.growth;
  EXPECT_GT(inside.growth, 30.0);
  EXPECT_GT(inside.amplitude, 0.01);  // Euler parameter e3 ~ psi/2: a few degrees of yaw
  EXPECT_LT(inside.frequency_hz, f);
  EXPECT_GT(inside.frequency_hz, 0.6 * f);
}

// A start along a mode meets the constraints to first order only: from a yaw amplitude of
// 3e-3 on, IDA failed at t = 0. Projected, the algebraic equations hold to round-off, the
// start moved by O(a^2) (a second-order remainder, not a first-order change of the mode),
// and the run from a finite perturbation integrates, decaying at a stable speed.
TEST(Simulation, APerturbedStartIsPutOnTheConstraints) {
  const CasterMode m = caster_mode(35.0);
  const Vector& u = m.u;
  const Vector& p = m.p;
  const analyse::CVector& q = m.q;
  const int yaw = m.yaw;
  AutoDiffSystem<Multibody> g(Multibody(read_model_text(caster_text(), "caster.toml"), true));
  const analyse::SparseMatrix b = g.mass(Vector::Zero(g.dimension()), p);
  std::vector<bool> differential_row(static_cast<std::size_t>(g.dimension()), false);
  for (int c = 0; c < b.cols(); ++c)
    for (analyse::SparseMatrix::InnerIterator it(b, c); it; ++it) differential_row[it.row()] = true;
  // A small perturbation meets the constraints well enough for IDA and is left as it is: a
  // least change would go into stiff modal coordinates of a flexible model as well.
  {
    Vector u0 = Vector::Zero(g.dimension());
    u0.head(u.size()) = u + 1e-6 * q.real();
    const Vector before = u0;
    Vector reference = Vector::Zero(g.dimension());
    reference.head(u.size()) = u;
    EXPECT_EQ(analyse::project_onto_constraints(g, u0, p, &reference), 0);
    EXPECT_EQ(u0, before);
  }
  double moved_small = 0;
  for (const double a : {3e-3, 3e-2}) {
    SCOPED_TRACE(a);
    Vector u0 = Vector::Zero(g.dimension());
    u0.head(u.size()) = u + a * q.real();
    const Vector before = u0;
    auto worst = [&](const Vector& x) {
      Vector f;
      g.residual(x, p, f);
      double w = 0;
      for (int i = 0; i < g.dimension(); ++i)
        if (!differential_row[i]) w = std::max(w, std::abs(f[i]));
      return w;
    };
    EXPECT_GT(worst(u0), 1e-9);  // the first-order start misses the constraints
    EXPECT_GT(analyse::project_onto_constraints(g, u0, p), 0);
    EXPECT_LT(worst(u0), 1e-13);
    const double moved = (u0 - before).cwiseAbs().maxCoeff();
    EXPECT_LT(moved, 10 * a * a);
    if (a == 3e-3)
      moved_small = moved;
    else
      EXPECT_GT(moved, 30.0 * moved_small) << "quadratic in the amplitude: 100 times for 10 times a";
    analyse::SimulationOptions o;
    o.t_end = 2.0;
    o.output_interval = 0.004;
    const analyse::Trajectory run = analyse::simulate(g, u0, analyse::derivative_guess(g, u0, p), p, o);
    EXPECT_EQ(analyse::classify(run, yaw, u[yaw]).behaviour, analyse::Behaviour::decaying);
  }
}

}  // namespace
}  // namespace shimmy::assemble
