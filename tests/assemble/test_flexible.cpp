// Flexible bodies in the floating frame of reference, on a mode set made by the real
// stages (shimmy-mesh, shimmy-reduce) from a 100 x 20 x 20 mm steel bar: clamped to ground
// at its root interface, the multibody model's linear modes are the part's fixed-interface
// FE frequencies; flying free, it conserves energy and linear momentum while it spins and
// vibrates; and model.h5 carries the modal data so that analyse needs no modes file.
#include "analyse/bifurcation.h"
#include "analyse/simulation.h"
#include "assemble/budget.h"
#include "assemble/forces/spring_damper.h"
#include "assemble/model_file.h"
#include "assemble/model_h5.h"
#include "assemble/multibody.h"
#include "reduce/modes_file.h"
#include "stages/multibody_ad.h"
#include "tests/support/stage_runner.h"

#include "tests/support/multibody.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace shimmy::assemble {
namespace {

using analyse::AutoDiffSystem;
using analyse::Vector;

using test::as_vector;

/// One bar, meshed and reduced for each test (ctest runs the tests of this file as
/// separate processes in parallel, so each gets its own directory).
class FlexibleBar : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::fresh_directory(std::string("flexible-bar-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    test::write(dir / "box.stl", test::k_box_stl);
    std::string part = test::good_part();
    part = part.substr(0, part.find("[interfaces.tip]"));  // the root interface only: 6 DOFs
    test::write(dir / "bar.toml", part);
    ASSERT_EQ(test::run_stage(SHIMMY_MESH_EXE, dir, "bar.toml -o bar.fe.h5 -q").code, 0);
    const auto r = test::run_stage(SHIMMY_REDUCE_EXE, dir, "bar.fe.h5 -o bar.modes.h5 --modes 4 --no-view -q");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  std::filesystem::path dir;
};

const char* const kClamped = test::k_clamped_bar_model;

TEST_F(FlexibleBar, ClampedAtTheRootGivesTheFixedInterfaceFrequencies) {
  const reduce::ModesFile mf = reduce::read_modes_file(dir / "bar.modes.h5");
  std::vector<double> fixed_hz;
  for (const auto& row : mf.table)
    if (row.set == "fixed_interface") fixed_hz.push_back(row.frequency_hz);
  ASSERT_EQ(fixed_hz.size(), 4u);
  ASSERT_EQ(mf.omega2.size(), 4);  // 6 boundary + 4 fixed-interface - 6 rigid
  // The root master sits at (0, 10, 10) mm.
  EXPECT_LT((mf.master_positions.col(0) - Vector3(0.0, 0.01, 0.01)).norm(), 1e-12);
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(kClamped, "clamped.toml", file_modes_loader(dir))));
  EXPECT_EQ(s.finite_eigenvalue_count(), 8);
  const Budget b = dof_budget(s.model(), s.model().initial_state(), {});
  EXPECT_EQ(b.modal_coordinates, 4);
  EXPECT_EQ(b.independent, 4);
  EXPECT_TRUE(b.redundant.empty());
  Vector u = as_vector(s.model().initial_state());
  const Vector p(0);
  ASSERT_TRUE(analyse::solve_equilibrium(s, u, p, {.max_iterations = 30}, false).converged);
  analyse::SparseMatrix j;
  s.jacobian(u, p, j, nullptr);
  analyse::EigenOptions eo;
  eo.method = analyse::EigenMethod::dense;
  const analyse::Spectrum sp = analyse::pencil_spectrum(j, s.mass(u, p), false, s.finite_eigenvalue_count(), eo);
  std::vector<double> hz;
  for (const auto& l : sp.values) {
    EXPECT_NEAR(l.real(), 0.0, 1e-4 * std::abs(l));  // round-off of the index-3 pencil
    if (l.imag() > 0) hz.push_back(l.imag() / (2 * M_PI));
  }
  std::sort(hz.begin(), hz.end());
  ASSERT_EQ(hz.size(), 4u);
  // The index-3 pencil amplifies round-off in the clamped frame's inertia: J symmetrised (a
  // change of one ulp, 3e-16) moves the lower three from +7.4e-9, -2.1e-9 and +2.9e-9 of the
  // FE frequencies to -1.04e-8, +0.9e-9 and -0.4e-9, on the dense and the sparse path alike
  // (they agree to 12 digits). The stiffest mode (8.6 kHz) loses about 1e-7: 0.7e-7 with
  // Spectra's fixed-interface vectors, 1.3e-7 with the block solver's, then -2.3e-8 and now
  // +4.9e-8.
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(hz[k], fixed_hz[k], (k < 3 ? 3e-8 : 2e-7) * fixed_hz[k]) << "mode " << k + 1;
}

TEST_F(FlexibleBar, FreeFlexibleBodyConservesEnergyAndMomentum) {
  const std::string text = "name = \"free bar\"\n[bodies.bar]\nmodes = \"bar.modes.h5\"\nposition = [0.1, 0.0, 0.0]\n";
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "free.toml", file_modes_loader(dir))));
  const Layout& l = s.model().layout();
  ASSERT_EQ(l.modes[0], 4);
  Vector u = as_vector(s.model().initial_state());
  // Spinning about an oblique axis, drifting, and vibrating in all four modes.
  // Mostly rotational energy, so that the coupling terms (not BDF's damping of the 1.6 to
  // 8.6 kHz vibration) decide whether energy is conserved.
  const double w[3] = {30.0, -20.0, 50.0}, v[3] = {0.2, 0.0, -0.1};
  for (int k = 0; k < 3; ++k) {
    u[l.v(0) + k] = v[k];
    u[l.v(0) + 3 + k] = w[k];
  }
  const reduce::ModesFile mf = reduce::read_modes_file(dir / "bar.modes.h5");
  for (int k = 0; k < 4; ++k) u[l.eta(0) + k] = 1e-7 * (k + 1);  // modal amplitudes (kg^0.5 m)
  const Vector p(0);
  auto invariants = [&](const Vector& x) {
    const analyse::Matrix b(s.mass(x, p));
    const int v0 = l.v(0), nv = l.velocities(0);
    const Vector vel = x.segment(v0, nv);
    double energy = 0.5 * vel.dot(b.block(v0, v0, nv, nv) * vel);
    for (int k = 0; k < 4; ++k) energy += 0.5 * mf.omega2[k] * x[l.eta(0) + k] * x[l.eta(0) + k];
    const Vector momentum = (b.block(v0, v0, 3, nv) * vel);  // sum of m_i r_i'
    return std::make_pair(energy, Eigen::Vector3d(momentum));
  };
  const auto [e0, p0] = invariants(u);
  analyse::SimulationOptions o;
  o.t_end = 0.02;  // tens of periods of the lowest mode
  o.output_interval = 0.0005;
  o.rtol = 1e-9;
  o.atol = 1e-12;
  const analyse::Trajectory run = analyse::simulate(s, u, analyse::derivative_guess(s, u, p), p, o);
  double max_eta_change = 0;
  for (const Vector& x : run.u) {
    const auto [e, mom] = invariants(x);
    EXPECT_NEAR(e, e0, 2e-6 * e0);  // BDF damps the kHz vibration slightly
    EXPECT_LT((mom - p0).norm(), 1e-7 * p0.norm());
    max_eta_change = std::max(max_eta_change, std::abs(x[l.eta(0)] - u[l.eta(0)]));
  }
  EXPECT_GT(max_eta_change, 1e-7);  // it really vibrates (and the spin loads the modes)
}

TEST_F(FlexibleBar, MassJacobianOfASpinningVibratingBarMatchesFiniteDifferences) {
  // d(B(u) z)/du, the mass term of the integrator's Newton matrix, against central
  // differences of B(u) z, for a bar turned, displaced and deformed.
  const std::string text = "name = \"free bar\"\n[bodies.bar]\nmodes = \"bar.modes.h5\"\nposition = [0.1, 0.0, 0.0]\n";
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "free.toml", file_modes_loader(dir))));
  const Layout& l = s.model().layout();
  Vector u = as_vector(s.model().initial_state());
  const double e[4] = {0.9, 0.3, -0.2, 0.25};
  const double en = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]);
  for (int k = 0; k < 4; ++k) u[l.q(0) + 3 + k] = e[k] / en;
  for (int k = 0; k < l.modes[0]; ++k) u[l.eta(0) + k] = 1e-4 * (k + 1);
  const Vector p(0);
  Vector z = Vector::Zero(u.size());
  for (int i = 0; i < z.size(); ++i) z[i] = std::sin(1.0 + i);
  const Vector bz = s.mass(u, p) * z;
  EXPECT_LT((s.mass_times(u, p, z) - bz).cwiseAbs().maxCoeff(), 1e-14 * bz.cwiseAbs().maxCoeff());  // no matrix
  analyse::SparseMatrix bu;
  s.mass_jacobian(u, p, z, bu);
  ASSERT_EQ(bu.rows(), u.size());
  const analyse::Matrix exact(bu);
  double worst = 0, scale = exact.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.0);
  for (int j = 0; j < u.size(); ++j) {
    const double h = 1e-6 * (1.0 + std::abs(u[j]));
    Vector up = u, um = u;
    up[j] += h;
    um[j] -= h;
    const Vector fd = (s.mass(up, p) * z - s.mass(um, p) * z) / (2 * h);
    worst = std::max(worst, (fd - exact.col(j)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6 * scale);
}

TEST_F(FlexibleBar, NewtonRowsOfASpinningVibratingBarBySweepMatchForwardModeAndDifferences) {
  // The rows y^T d(F_u x)/du and y^T d(B x)/du of the minimally augmented Newton matrices,
  // by one reverse sweep, on a free flexible bar turned, spinning and deformed (every FFRF
  // inertia term alive): equal to the nested forward-mode second derivatives contracted
  // (to round-off), and to central differences of y^T F_u(u) x and y^T B(u) x.
  const std::string text = "name = \"free bar\"\n[bodies.bar]\nmodes = \"bar.modes.h5\"\nposition = [0.1, 0.0, 0.0]\n";
  AutoDiffSystem<Multibody> s(Multibody(read_model_text(text, "free.toml", file_modes_loader(dir))));
  const Layout& l = s.model().layout();
  const int n = s.dimension();
  Vector u = as_vector(s.model().initial_state());
  for (int i = 0; i < n; ++i) u[i] += 0.05 * std::sin(1.3 * i + 0.2);
  const double e[4] = {0.9, 0.3, -0.2, 0.25};
  const double en = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]);
  for (int k = 0; k < 4; ++k) u[l.q(0) + 3 + k] = e[k] / en;
  for (int k = 0; k < l.modes[0]; ++k) u[l.eta(0) + k] = 1e-4 * (k + 1);
  const Vector p(0);
  Vector x1(n), x2(n), y1(n), y2(n);
  for (int i = 0; i < n; ++i) {
    x1[i] = std::sin(1.0 + i), x2[i] = std::cos(0.5 * i), y1[i] = std::cos(2.0 + 0.7 * i), y2[i] = std::sin(0.3 * i);
  }
  analyse::System::SecondDerivativeRows reverse, forward;
  s.second_derivative_rows(u, p, x1, x2, y1, y2, reverse);
  s.analyse::System::second_derivative_rows(u, p, x1, x2, y1, y2, forward);
  ASSERT_TRUE(reverse.mass_varies);
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 2; ++k) {
      const double fs = forward.fu[i][k].cwiseAbs().maxCoeff(), bs = forward.bu[i][k].cwiseAbs().maxCoeff();
      ASSERT_GT(fs, 0.0);
      ASSERT_GT(bs, 0.0);
      EXPECT_LT((reverse.fu[i][k] - forward.fu[i][k]).cwiseAbs().maxCoeff(), 1e-12 * fs) << i << k;
      EXPECT_LT((reverse.bu[i][k] - forward.bu[i][k]).cwiseAbs().maxCoeff(), 1e-12 * bs) << i << k;
    }
  // The differences: F_u's modal-stiffness entries (1e10 here) change with the spin
  // (centrifugal terms) and carry round-off of 1e-6, which a small step turns into the
  // whole difference. F_u is linear in the velocities (the FFRF terms are quadratic in
  // them): a step of 0.1 is exact there; the coordinates take 1e-4.
  double worst_f = 0.0, worst_b = 0.0;
  for (int j = 0; j < n; ++j) {
    const bool velocity = j >= l.v(0) && j < l.v(0) + l.velocities(0);
    const double h = (velocity ? 0.1 : 1e-4) * (1.0 + std::abs(u[j]));
    Vector up = u, um = u;
    up[j] += h;
    um[j] -= h;
    analyse::SparseMatrix jp, jm;
    s.jacobian(up, p, jp, nullptr);
    s.jacobian(um, p, jm, nullptr);
    // Differences of the matrices before the products: the modal stiffness (1e10 here,
    // constant) cancels exactly instead of drowning the difference in round-off.
    const analyse::SparseMatrix dj = jp - jm, db = s.mass(up, p) - s.mass(um, p);
    const double fd_f = y1.dot(dj * x1) / (2 * h);
    const double fd_b = y2.dot(db * x1) / (2 * h);
    worst_f = std::max(worst_f, std::abs(fd_f - reverse.fu[0][0][j]));
    worst_b = std::max(worst_b, std::abs(fd_b - reverse.bu[1][0][j]));
  }
  EXPECT_LT(worst_f, 1e-4 * reverse.fu[0][0].cwiseAbs().maxCoeff());
  EXPECT_LT(worst_b, 1e-4 * reverse.bu[1][0].cwiseAbs().maxCoeff());
}

TEST_F(FlexibleBar, StabilisedVelocityRowsOfAVibratingClampedBarAreTheClampsRates) {
  // The clamp sits on the root interface: its equations move with the modes (Psi eta).
  AutoDiffSystem<Multibody> s(
      Multibody(read_model_text(kClamped, "clamped.toml", file_modes_loader(dir)), /*stabilized=*/true));
  const Layout& l = s.model().layout();
  ASSERT_GT(l.modes[0], 0);
  test::expect_velocity_rows_are_constraint_rates(s, l, test::moving(l, as_vector(s.model().initial_state())),
                                                  as_vector(s.model().model().parameter_values()));
}

TEST_F(FlexibleBar, StabilisedVelocityRowsOfABearingSlidingOnTheVibratingBarAreItsRates) {
  // A point-on-curve bearing on the flexible bar's curve from its root interface to its tip
  // interface (both moving with the modes), as a piston's bearings slide in the nose gear's
  // flexible cylinder. The bar with both interfaces: its own mode set.
  test::write(dir / "bar2.toml", test::good_part());
  ASSERT_EQ(test::run_stage(SHIMMY_MESH_EXE, dir, "bar2.toml -o bar2.fe.h5 -q").code, 0);
  ASSERT_EQ(test::run_stage(SHIMMY_REDUCE_EXE, dir, "bar2.fe.h5 -o bar2.modes.h5 --modes 4 --no-view -q").code, 0);
  std::string text = std::string(kClamped) + R"(
[bodies.slider]
mass = 0.5
inertia = [1e-3, 1e-3, 1e-3]
position = [0.05, 0.01, 0.01]
[markers.far]
body = "bar"
interface = "tip"
[markers.bearing]
body = "slider"
[joints.slide]
type = "point_on_curve"
i = "root"
i2 = "far"
j = "bearing"
)";
  text.replace(text.find("bar.modes.h5"), 12, "bar2.modes.h5");
  AutoDiffSystem<Multibody> s(
      Multibody(read_model_text(text, "slider.toml", file_modes_loader(dir)), /*stabilized=*/true));
  const Layout& l = s.model().layout();
  ASSERT_EQ(l.curve_coordinates, 1);
  test::expect_velocity_rows_are_constraint_rates(s, l, test::moving(l, as_vector(s.model().initial_state())),
                                                  as_vector(s.model().model().parameter_values()));
}

TEST_F(FlexibleBar, SpringDampersOnTheVibratingBarSeeTheRatesOfTheirDeflections) {
  // A rotational and a translational spring-damper from ground to the bar's root interface
  // (turning and moving with the modes). The translational one's rate is the time derivative
  // of its length along the motion; the rotational one's is the markers' relative angular
  // velocity about z_i, each marker's angular velocity taken from its axes' rates
  // (w = 1/2 sum_k e_k x e_k'), modal rates included. Central differences along the motion.
  // As pure dampers, their loads' power on the bar's rigid and modal velocities is -c x'^2.
  std::string text = std::string(kClamped) + R"(
[markers.anchor]
body = "ground"
position = [0.0, 0.3, 0.2]
x = [0.0, 1.0, 0.0]
z = [0.6, 0.0, 0.8]
[forces.twist]
type = "rotational"
i = "anchor"
j = "root"
damping = 1.0
[forces.pull]
type = "translational"
i = "anchor"
j = "root"
damping = 1.0
)";
  const std::string clamp = "[joints.clamp]\ntype = \"fixed\"\ni = \"wall\"\nj = \"root\"\n";
  ASSERT_NE(text.find(clamp), std::string::npos);
  text.erase(text.find(clamp), clamp.size());  // free: the root turns with the modes and the frame
  const Model m = read_model_text(text, "dampers.toml", file_modes_loader(dir));
  const Multibody mb(m);
  const Layout& l = mb.layout();
  ASSERT_GT(l.modes[0], 0);
  // Undeformed (eta = 0) but vibrating: the linearised axes a0 + (Phi eta) x a0 then turn
  // at exactly Phi eta' (deformed, their rotation rate is that to first order in Phi eta).
  Vector u = test::moving(l, as_vector(mb.initial_state()));
  u.segment(l.eta(0), l.modes[0]).setZero();
  const Vector p = as_vector(m.parameter_values());
  // The positions' rates: r' = v, e' = L^T w / 2 (e unit), eta' = eta_dot.
  AutoDiffSystem<Multibody> s{Multibody(m)};
  Vector f;
  s.residual(u, p, f);
  Vector rate = Vector::Zero(u.size());
  for (int i = l.q(0); i < l.eta(0) + l.modes[0]; ++i) rate[i] = f[i];
  const double h = 1e-6;
  auto at = [&](const Vector& x, auto&& what) {
    const std::span<const double> us(x.data(), static_cast<std::size_t>(x.size())), ps(p.data(), p.size());
    const Configuration<double> cfg(m, l, us, ps);
    return what(cfg);
  };
  auto global_axes = [&](const Vector& x, int marker) {
    return at(x, [&](const Configuration<double>& cfg) {
      const Point<double> pt = cfg.point(marker);
      return std::array<V3<double>, 3>{cfg.axis(pt, 0), cfg.axis(pt, 1), cfg.axis(pt, 2)};
    });
  };
  auto angular_velocity = [&](int marker) {
    const auto e = global_axes(u, marker), ep = global_axes(u + h * rate, marker),
               em = global_axes(u - h * rate, marker);
    V3<double> w{0.0, 0.0, 0.0};
    for (int k = 0; k < 3; ++k) w = mb::add(w, mb::scale(0.5 / (2.0 * h), mb::cross(e[k], mb::sub(ep[k], em[k]))));
    return w;
  };
  for (const ForceElement& fe : m.forces) {
    SCOPED_TRACE(fe.name);
    const bool rotational = fe.name == "twist";
    auto stretch = [&](const Vector& x) {
      return at(x, [&](const Configuration<double>& cfg) {
        Point<double> pi, pj;
        V3<double> ri, vi, rj, vj;
        cfg.where(fe.marker_i, pi, ri, vi);
        cfg.where(fe.marker_j, pj, rj, vj);
        return rotational ? forces::SpringDamper<true>::stretch<double>(cfg, fe, pi, pj, ri, vi, rj, vj)
                          : forces::SpringDamper<false>::stretch<double>(cfg, fe, pi, pj, ri, vi, rj, vj);
      });
    };
    const forces::Stretch<double> now = stretch(u);
    const double expected =
        rotational ? mb::dot(mb::sub(angular_velocity(fe.marker_j), angular_velocity(fe.marker_i)), now.dir)
                   : (stretch(u + h * rate).x - stretch(u - h * rate).x) / (2.0 * h);
    EXPECT_GT(std::abs(expected), 1e-2);
    EXPECT_NEAR(now.rate, expected, 1e-6 * std::abs(expected));
    // A pure damper dissipates: the power of its loads on the bodies' velocities (rigid and
    // modal) is -c x'^2, through the same rates.
    const double power = at(u, [&](const Configuration<double>& cfg) {
      Loads<double> loads = cfg.zero_loads();
      if (rotational)
        forces::SpringDamper<true>::apply<double>(cfg, fe, loads);
      else
        forces::SpringDamper<false>::apply<double>(cfg, fe, loads);
      const Frame<double>& fb = cfg.frame(0);
      double sum = mb::dot(loads[1].f, fb.v) + mb::dot(loads[1].n, fb.w);
      for (int i = 0; i < l.modes[0]; ++i) sum += loads[1].q[i] * fb.eta_dot[i];
      return sum;
    });
    EXPECT_NEAR(power, -now.rate * now.rate, 1e-9 * now.rate * now.rate);
  }
}

TEST_F(FlexibleBar, ModelFileCarriesTheModalData) {
  test::write(dir / "clamped.toml", kClamped);
  const auto r = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "clamped.toml -o clamped.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("+ modal coordinates               4"), std::string::npos) << r.out;
  // Without the modes file, analyse still runs from model.h5 alone.
  std::filesystem::rename(dir / "bar.modes.h5", dir / "bar.modes.h5.away");
  const auto e = test::run_stage(SHIMMY_ANALYSE_EXE, dir, "equilibrium --system clamped.h5 -o . -q");
  std::filesystem::rename(dir / "bar.modes.h5.away", dir / "bar.modes.h5");
  ASSERT_EQ(e.code, 0) << e.err;
  const Model m = read_model_h5(dir / "clamped.h5");
  ASSERT_TRUE(m.bodies[0].flexible);
  EXPECT_EQ(m.bodies[0].flexible->modes(), 4);
  // A mode number that does not exist, and an interface that does not.
  std::string bad = kClamped;
  bad.replace(bad.find("modes = \"bar.modes.h5\""), 22, "modes = \"bar.modes.h5\"\nkeep = [1, 7]");
  test::write(dir / "bad.toml", bad);
  auto b1 = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "bad.toml -o bad.h5");
  EXPECT_EQ(b1.code, 1);
  EXPECT_NE(b1.err.find("bodies.bar.keep"), std::string::npos) << b1.err;
  bad = kClamped;
  bad.replace(bad.find("interface = \"root\""), 18, "interface = \"tip\"");
  test::write(dir / "bad.toml", bad);
  auto b2 = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "bad.toml -o bad.h5");
  EXPECT_EQ(b2.code, 1);
  EXPECT_NE(b2.err.find("no interface 'tip'"), std::string::npos) << b2.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.h5"));
  // keep = []: a rigid body with the part's mass properties, assembled with a warning (it
  // had been silent).
  bad = kClamped;
  bad.replace(bad.find("modes = \"bar.modes.h5\""), 22, "modes = \"bar.modes.h5\"\nkeep = []");
  test::write(dir / "rigid.toml", bad);
  const auto none = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "rigid.toml -o rigid.h5");
  EXPECT_EQ(none.code, 0) << none.err;
  EXPECT_NE(none.err.find("keep = []: body 'bar' keeps no elastic mode"), std::string::npos) << none.err;
  // Keys of a rigid body on the flexible one, and a position for a marker on it: each said
  // for what it is (they had been "unknown key", listing the keys the reader had read).
  for (const auto& [from, to, needle] :
       {std::tuple{"modes = \"bar.modes.h5\"", "modes = \"bar.modes.h5\"\nmass = 1.0",
                   "a flexible body's mass and inertia come from its mode set"},
        std::tuple{
            "interface = \"root\"", "position = [0.0, 0.0, 0.0]",
            "a marker on flexible body 'bar' sits at one of its interfaces: expected 'interface' (one of: root)"}}) {
    bad = kClamped;
    bad.replace(bad.find(from), std::string(from).size(), to);
    test::write(dir / "bad.toml", bad);
    const auto b = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "bad.toml -o bad.h5");
    EXPECT_EQ(b.code, 1);
    EXPECT_NE(b.err.find(needle), std::string::npos) << b.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.h5"));
  }
}

TEST_F(FlexibleBar, TheModeSetsDampingIsTheBodysUnlessTheModelFileGivesOne) {
  // shimmy-reduce --damping wrote its ratio into the mode set, and the assembly dropped it
  // for the model file's default 0: the clamped bar's modes came out undamped. The mode
  // set's ratio now serves as if the model file gave it; a ratio the model file gives
  // stands, with a warning that names both.
  const auto r =
      test::run_stage(SHIMMY_REDUCE_EXE, dir, "bar.fe.h5 -o bar.modes.h5 --modes 4 --damping 0.05 --no-view -q");
  ASSERT_EQ(r.code, 0) << r.err;
  auto with = [&](const std::string& name, const std::string& keys) {
    std::string text = kClamped;
    text.replace(text.find("modes = \"bar.modes.h5\""), 22, "modes = \"bar.modes.h5\"" + keys);
    test::write(dir / (name + ".toml"), text);
    const auto a = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, name + ".toml -o " + name + ".h5");
    EXPECT_EQ(a.code, 0) << a.err;
    std::filesystem::create_directories(dir / name);
    const auto e = test::run_stage(SHIMMY_ANALYSE_EXE, dir, "equilibrium --system " + name + ".h5 -o " + name + " -q");
    EXPECT_EQ(e.code, 0) << e.err;
    std::ifstream in(dir / name / "equilibrium_modes.csv");
    std::stringstream modes;
    modes << in.rdbuf();
    return std::pair(modes.str(), a.err);
  };
  const auto [own, own_log] = with("own", "");
  const auto [same, same_log] = with("same", "\nmodal_damping = 0.05");
  const auto [none, none_log] = with("none", "\nmodal_damping = 0.0");
  EXPECT_EQ(own, same);
  EXPECT_NE(own, none);
  EXPECT_EQ(read_model_h5(dir / "own.h5").bodies[0].flexible->damping_ratio, 0.05);
  EXPECT_EQ(read_model_h5(dir / "none.h5").bodies[0].flexible->damping_ratio, 0.0);
  EXPECT_EQ(same_log.find("replaces"), std::string::npos) << same_log;
  EXPECT_NE(none_log.find("bodies.bar.modal_damping': modal_damping = 0 replaces the damping ratio 0.05"),
            std::string::npos)
      << none_log;
}

TEST_F(FlexibleBar, AModeListedTwiceAndAModeSetWithoutElasticModes) {
  // keep = [1, 1] made M_ee singular and came out as eigenvalues of +-1e10 with exit 0.
  std::string twice = kClamped;
  twice.replace(twice.find("modes = \"bar.modes.h5\""), 22, "modes = \"bar.modes.h5\"\nkeep = [2, 1, 2]");
  test::write(dir / "twice.toml", twice);
  const auto t = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "twice.toml -o twice.h5");
  EXPECT_EQ(t.code, 1);
  EXPECT_NE(t.err.find("bodies.bar.keep': mode 2 is listed twice"), std::string::npos) << t.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "twice.h5"));
  // One interface and no fixed-interface modes: six constraint modes, all rigid, none
  // elastic. shimmy-assemble crashed on its empty M_ee; the body is a rigid one with the
  // part's mass, and clamped it has no modes at all.
  const auto r = test::run_stage(SHIMMY_REDUCE_EXE, dir, "bar.fe.h5 -o bar.modes.h5 --no-view -q");
  ASSERT_EQ(r.code, 0) << r.err;
  test::write(dir / "rigid.toml", kClamped);
  const auto a = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "rigid.toml -o rigid.h5");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_NE(a.out.find("+ modal coordinates               0"), std::string::npos) << a.out;
  const Model m = read_model_h5(dir / "rigid.h5");
  ASSERT_TRUE(m.bodies[0].flexible);
  EXPECT_EQ(m.bodies[0].flexible->modes(), 0);
  EXPECT_NEAR(m.bodies[0].flexible->mass, 7860.0 * 0.1 * 0.02 * 0.02, 1e-12);  // rho times the bar's volume
}

TEST_F(FlexibleBar, CorruptModeSetsAreRefusedNamingTheDataset) {
  // A negative omega^2 went through assemble and analyse and came out as an unstable mode:
  // a wrong verdict from corrupt data. Each damage below must stop shimmy-assemble with
  // the dataset named, exit code 1 and no model.h5.
  const std::string python = SHIMMY_SYSTEM_PYTHON;
  if (test::run(python + " -c 'import h5py' 2>/dev/null") != 0) GTEST_SKIP() << "Debian python3-h5py not installed";
  test::write(dir / "clamped.toml", kClamped);
  const std::pair<const char*, const char*> damages[] = {
      {"f['modes/omega2'][0] = -f['modes/omega2'][0]", "/modes/omega2[0]"},
      {"m = f['invariants/M_ee'][()]; m[0, 1] += 1.0; f['invariants/M_ee'][...] = m", "/invariants/M_ee"},
      {"m = f['invariants/S_psi'][()]; m[0, 0] = float('nan'); f['invariants/S_psi'][...] = m", "/invariants/S_psi"},
      {"f.attrs['n_modes'] = 99", "n_modes = 99"},
      // The model evaluates J(eta) from J2's symmetric part: a J2 or J1 without the
      // symmetries of a symmetric mass matrix's invariants is refused, not symmetrised.
      {"j = f['invariants/J2'][()]; j[0, 1, 0, 2] += 1e-3 * abs(j).max(); f['invariants/J2'][...] = j",
       "/invariants/J2 of modes 1 and 2 is not the transpose of that of modes 2 and 1"},
      {"j = f['invariants/J1'][()]; j[2, 1, 0] += 1e-3 * abs(j).max(); f['invariants/J1'][...] = j",
       "/invariants/J1 of mode 3 is not symmetric"},
      // A NaN master position reached an SVD that named neither the file nor the dataset.
      {"p = f['masters/positions'][()]; p[0, 0] = float('nan'); f['masters/positions'][...] = p", "/masters/positions"},
      {"d = f['modes/modal_damping'][()]; d[1] = 2.0; f['modes/modal_damping'][...] = d",
       "/modes/modal_damping of mode 2 is 2"},
      // A centre of mass far off the part: a negative inertia about it (unstable modes).
      {"c = f['invariants/first_moment'][()]; c[0] = 0.5; f['invariants/first_moment'][...] = c",
       "/invariants/first_moment and /invariants/inertia put the centre of mass at"},
  };
  for (const auto& [code, needle] : damages) {
    SCOPED_TRACE(code);
    std::filesystem::copy_file(dir / "bar.modes.h5", dir / "good.modes.h5",
                               std::filesystem::copy_options::overwrite_existing);
    test::write(dir / "damage.py",
                fmt::format("import h5py\nf = h5py.File('bar.modes.h5', 'r+')\n{}\nf.close()\n", code));
    ASSERT_EQ(test::run(fmt::format("cd '{}' && {} damage.py", dir.string(), python)), 0);
    const auto r = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "clamped.toml -o damaged.h5");
    std::filesystem::rename(dir / "good.modes.h5", dir / "bar.modes.h5");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("bar.modes.h5"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "damaged.h5"));
  }
}

TEST_F(FlexibleBar, CorruptModalDataInAModelFileIsRefusedNamingTheDataset) {
  // model.h5 carries each flexible body's mode set (/flexible/<body>); shimmy-analyse
  // trusted it as written. Each damage below must stop it with the file and the dataset
  // named, exit code 1 and no output file.
  const std::string python = SHIMMY_SYSTEM_PYTHON;
  if (test::run(python + " -c 'import h5py' 2>/dev/null") != 0) GTEST_SKIP() << "Debian python3-h5py not installed";
  test::write(dir / "clamped.toml", kClamped);
  const auto a = test::run_stage(SHIMMY_ASSEMBLE_EXE, dir, "clamped.toml -o model.h5 -q");
  ASSERT_EQ(a.code, 0) << a.err;
  std::filesystem::create_directories(dir / "good");
  const auto good = test::run_stage(SHIMMY_ANALYSE_EXE, dir, "equilibrium --system model.h5 -o good -q");
  ASSERT_EQ(good.code, 0) << good.err;
  const std::pair<const char*, const char*> damages[] = {
      // J2 is stored (3 m^2, 3), J2_kl in rows 3 (k m + l) ...: J2_01 changed, J2_10 not.
      {"j = f['flexible/bar/j2'][()]; j[3, 2] += 1e-3 * abs(j).max(); f['flexible/bar/j2'][...] = j",
       "/flexible/bar/j2 of modes 1 and 2 is not the transpose"},
      {"m = f['flexible/bar/m_ee'][()]; m[0, 1] = float('nan'); f['flexible/bar/m_ee'][...] = m",
       "/flexible/bar/m_ee holds NaN"},
      {"o = f['flexible/bar/omega2'][()]; o[1] = -o[1]; f['flexible/bar/omega2'][...] = o", "/flexible/bar/omega2[1]"},
      {"p = f['flexible/bar/psi_masters'][()]; p[0, 0] = float('inf'); f['flexible/bar/psi_masters'][...] = p",
       "/flexible/bar/psi_masters holds NaN or Inf"},
      {"f['flexible/bar'].attrs['mass'] = -1.0", "/flexible/bar/mass = -1"},
  };
  for (const auto& [code, needle] : damages) {
    SCOPED_TRACE(code);
    std::filesystem::copy_file(dir / "model.h5", dir / "damaged.h5", std::filesystem::copy_options::overwrite_existing);
    test::write(dir / "damage.py",
                fmt::format("import h5py\nf = h5py.File('damaged.h5', 'r+')\n{}\nf.close()\n", code));
    ASSERT_EQ(test::run(fmt::format("cd '{}' && {} damage.py", dir.string(), python)), 0);
    std::filesystem::remove_all(dir / "out");
    std::filesystem::create_directories(dir / "out");
    const auto r = test::run_stage(SHIMMY_ANALYSE_EXE, dir, "equilibrium --system damaged.h5 -o out -q");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("damaged.h5"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "equilibrium.h5"));
  }
}

}  // namespace
}  // namespace shimmy::assemble
