// The continuation engine on a gear-like flexible multibody model (tests/data/simple_gear:
// a rigid cylinder on a caster-tilted steering revolute with a linear yaw damper, the
// shipped flexible piston with n_k = 0 and undamped modes fixed at its upper bearing, a
// rigid wheel, a point-contact tire at Fz = 20 kN). Its states span 1e-4 rad to 1e4 N,
// its twelve elastic modes have no damping of their own, and its pencil is index 3.
// The dense and sparse paths must find the same shimmy Hopf points, each located, inside
// the requested range, with nothing spurious; the Hopf curve in (V, Fz) must cover its
// whole load range.
#include "analyse/bifurcation.h"
#include "analyse/deflation.h"
#include "assemble/model_file.h"
#include "assemble/multibody.h"
#include "stages/multibody_ad.h"
#include "tests/support/multibody.h"
#include "tests/support/stage_runner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace shimmy::assemble {
namespace {

using analyse::AutoDiffSystem;
using analyse::Vector;

class SimpleGear : public ::testing::Test {
 protected:
  /// The gear with n_k fixed-interface modes in the piston's mode set (0: the study's
  /// reduced model, 12 elastic modes; 10: 22 elastic modes and 48 finite eigenvalues, so
  /// that the sparse path computes only part of the spectrum).
  void load(int n_k) {
    dir = test::fresh_directory(std::string("simple-gear-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const std::string data = std::string(SHIMMY_TEST_DATA) + "/simple_gear";
    ASSERT_EQ(test::run_stage(SHIMMY_MESH_EXE, dir, "'" + data + "/piston.toml' -o piston.fe.h5 -q").code, 0);
    const auto r = test::run_stage(SHIMMY_REDUCE_EXE, dir,
                                   fmt::format("piston.fe.h5 -o piston.modes.h5 --modes {} --no-view -q", n_k));
    ASSERT_EQ(r.code, 0) << r.err;
    std::ifstream in(data + "/model.toml");
    std::stringstream text;
    text << in.rdbuf();
    system = std::make_unique<AutoDiffSystem<Multibody>>(
        Multibody(read_model_text(text.str(), "model.toml", file_modes_loader(dir))));
    p = Vector(system->parameter_count());
    for (int k = 0; k < p.size(); ++k) p[k] = system->model().model().parameters[static_cast<std::size_t>(k)].value;
    p[system->parameter_index("V")] = 1.0;
    const auto u0 = system->model().initial_state();
    u = Eigen::Map<const Vector>(u0.data(), static_cast<Eigen::Index>(u0.size()));
    ASSERT_TRUE(analyse::solve_equilibrium(*system, u, p, {.max_iterations = 40}, false).converged);
  }

  analyse::Branch branch(analyse::EigenMethod method) const {
    analyse::BranchOptions o;
    o.eigen.method = method;
    o.continuation.parameter_min = 1.0;
    o.continuation.parameter_max = 80.0;
    o.continuation.initial_step = 0.79;  // the stage's defaults: 1 % and 10 % of the range
    o.continuation.max_step = 7.9;
    return analyse::continue_equilibria(*system, u, p, system->parameter_index("V"), o);
  }

  std::filesystem::path dir;
  std::unique_ptr<AutoDiffSystem<Multibody>> system;
  Vector u, p;
};

TEST_F(SimpleGear, DenseAndSparsePathsLocateTheSameShimmyHopfPointsAndNothingElse) {
  ASSERT_NO_FATAL_FAILURE(load(10));
  ASSERT_GT(system->dimension(), 100);
  ASSERT_EQ(system->finite_eigenvalue_count(), 48);
  const int v = system->parameter_index("V");
  {
    // The sparse path really computes a part of the spectrum here.
    analyse::SparseMatrix j;
    system->jacobian(u, p, j, nullptr);
    analyse::EigenOptions eo;
    eo.method = analyse::EigenMethod::sparse;
    const analyse::Spectrum s =
        analyse::pencil_spectrum(j, system->mass(u, p), false, system->finite_eigenvalue_count(), eo);
    EXPECT_FALSE(s.complete);
    EXPECT_LT(s.values.size(), 48);
  }
  const analyse::Branch dense = branch(analyse::EigenMethod::dense);
  const analyse::Branch sparse = branch(analyse::EigenMethod::sparse);
  for (const analyse::Branch* b : {&dense, &sparse}) {
    EXPECT_EQ(b->stop_reason, analyse::StopReason::parameter_bound);
    EXPECT_NEAR(b->p.back()[v], 80.0, 1e-9);
    // Stable at the start: the undamped elastic modes are not counted as unstable.
    EXPECT_EQ(b->unstable.front(), 0);
    ASSERT_EQ(b->special.size(), 2u);
    for (const auto& sp : b->special) {
      EXPECT_EQ(sp.type, analyse::PointType::hopf);
      EXPECT_TRUE(sp.located) << sp.note;
      EXPECT_GE(sp.p[v], 1.0);
      EXPECT_LE(sp.p[v], 80.0);
      EXPECT_GE(sp.p[v], sp.bracket_lo - 1e-9);
      EXPECT_LE(sp.p[v], sp.bracket_hi + 1e-9);
      EXPECT_LT(sp.l1, 0.0);  // supercritical shimmy onset and end
      // The equilibrium residual at the located point, relative to the terms of each row.
      Vector f;
      system->residual(sp.u, sp.p, f);
      analyse::SparseMatrix j;
      system->jacobian(sp.u, sp.p, j, nullptr);
      EXPECT_LT(analyse::scaled_norm(f, analyse::row_scales(j, sp.u)), 1e-10);
    }
  }
  ASSERT_EQ(dense.special.size(), sparse.special.size());
  for (std::size_t k = 0; k < dense.special.size(); ++k) {
    // Both Newtons converge quadratically to the same point (the dense solves refined once:
    // without it the dense one stalled 1e-8 away).
    EXPECT_NEAR(dense.special[k].p[v], sparse.special[k].p[v], 1e-11 * dense.special[k].p[v]);
    EXPECT_NEAR(dense.special[k].omega, sparse.special[k].omega, 1e-11 * dense.special[k].omega);
  }
  // Unstable between the two: the shimmy pair, nothing else.
  for (std::size_t i = 0; i < dense.p.size(); ++i) {
    const double at = dense.p[i][v];
    if (at > dense.special[0].p[v] + 1e-6 && at < dense.special[1].p[v] - 1e-6) {
      EXPECT_EQ(dense.unstable[i], 2);
    }
  }
}

TEST_F(SimpleGear, StabilisedVelocityRowsAreTheRatesOfTheJointEquations) {
  // The time integration's form of the gear: its joints on the flexible piston's interfaces
  // (fixed at the upper bearing, the axle's hinge) move with the modes.
  ASSERT_NO_FATAL_FAILURE(load(0));
  AutoDiffSystem<Multibody> g(Multibody(system->model().model(), /*stabilized=*/true));
  const Layout& l = g.model().layout();
  test::expect_velocity_rows_are_constraint_rates(g, l, test::moving(l, test::as_vector(g.model().initial_state())), p);
}

TEST_F(SimpleGear, HopfCurveInSpeedAndLoadCoversTheWholeLoadRange) {
  ASSERT_NO_FATAL_FAILURE(load(0));
  const int v = system->parameter_index("V"), fz = system->parameter_index("Fz");
  const analyse::Branch b = branch(analyse::EigenMethod::automatic);
  ASSERT_EQ(b.special.size(), 2u);
  for (const auto& sp : b.special) {
    ASSERT_TRUE(sp.located);
    double reached[2] = {NAN, NAN};
    for (int direction : {+1, -1}) {
      analyse::CurveOptions co;
      co.continuation.parameter_min = 1.0;
      co.continuation.parameter_max = 80.0;
      co.continuation.direction = direction;
      co.second_min = 4000.0;   // Fz / 20 kN from 0.2
      co.second_max = 24000.0;  // to 1.2
      const analyse::Branch curve = analyse::continue_hopf_curve(*system, sp, v, fz, co);
      EXPECT_EQ(curve.stop_reason, analyse::StopReason::parameter_bound);
      EXPECT_LT(curve.u.size(), 300u);  // steps adapt to the curve: tens of points
      reached[direction > 0 ? 0 : 1] = curve.p.back()[fz];
      // Every fifth point: a pair of the linearisation sits on the axis at the curve's omega.
      for (std::size_t i = 0; i < curve.p.size(); i += 5) {
        analyse::SparseMatrix j;
        system->jacobian(curve.u[i], curve.p[i], j, nullptr);
        const analyse::Spectrum s = analyse::pencil_spectrum(j, system->mass(curve.u[i], curve.p[i]), false,
                                                             system->finite_eigenvalue_count(), {});
        double best = INFINITY;
        for (const auto& l : s.values) best = std::min(best, std::abs(l - analyse::Complex(0.0, curve.omega[i])));
        EXPECT_LT(best, 1e-6 * curve.omega[i]) << "Fz = " << curve.p[i][fz];
      }
    }
    // One direction ends at each load bound, exactly.
    const double lo = std::min(reached[0], reached[1]), hi = std::max(reached[0], reached[1]);
    EXPECT_NEAR(lo, 4000.0, 1e-6);
    EXPECT_NEAR(hi, 24000.0, 1e-6);
  }
}

TEST_F(SimpleGear, SpectrumDoesNotDependOnTheUnitsOfStatesAndEquations) {
  // The same gear written in other units: each state and each equation scaled by a power
  // of two between 2^-10 and 2^10 (exactly: J' = Dr J Dc, B' = Dr B Dc), as if forces
  // were in kN, lengths in mm, rotations in mrad. The finite eigenvalues are the same
  // numbers; the deflated spectrum must give them to round-off of their own size. Measured:
  // 7e-10 at worst (a real eigenvalue of -28 1/s; the complex ones within 3e-11), where the
  // reduction without its balancing of A gave 3.5e-8 (and, on the nose gear, up to 1e-5 on
  // eigenvalues that QZ on its equilibrated pencil gives to 1e-10).
  ASSERT_NO_FATAL_FAILURE(load(0));
  for (const double speed : {1.0, 40.0}) {
    p[system->parameter_index("V")] = speed;
    Vector at = u;
    ASSERT_TRUE(analyse::solve_equilibrium(*system, at, p, {.max_iterations = 40}, false).converged);
    analyse::SparseMatrix j;
    system->jacobian(at, p, j, nullptr);
    const analyse::SparseMatrix b = system->mass(at, p);
    const int n = system->dimension();
    Vector dr(n), dc(n);
    for (int k = 0; k < n; ++k) {
      dc[k] = std::ldexp(1.0, (7 * k) % 21 - 10);
      dr[k] = std::ldexp(1.0, (5 * k) % 13 - 6);
    }
    const analyse::SparseMatrix js = dr.asDiagonal() * j * dc.asDiagonal();
    const analyse::SparseMatrix bs = dr.asDiagonal() * b * dc.asDiagonal();
    analyse::EigenOptions eo;
    eo.method = analyse::EigenMethod::dense;
    const int finite = system->finite_eigenvalue_count();
    // Both deflated (not the shift-invert fallback), with every eigenvalue.
    for (const auto& [jj, bb] : {std::pair<const analyse::SparseMatrix*, const analyse::SparseMatrix*>{&j, &b},
                                 std::pair<const analyse::SparseMatrix*, const analyse::SparseMatrix*>{&js, &bs}}) {
      const auto d = analyse::deflate_hessenberg(analyse::Matrix(*jj), analyse::Matrix(*bb), false);
      ASSERT_TRUE(d.has_value());
      ASSERT_EQ(d->values.size(), finite);
    }
    const analyse::Spectrum s0 = analyse::pencil_spectrum(j, b, false, finite, eo);
    const analyse::Spectrum s1 = analyse::pencil_spectrum(js, bs, false, finite, eo);
    ASSERT_EQ(s0.values.size(), finite);
    ASSERT_EQ(s1.values.size(), finite);
    // One to one: both sorted the same way (by imaginary part, then real part), each
    // eigenvalue against its partner; a NaN fails the test.
    auto sorted = [](analyse::CVector v) {
      std::sort(v.begin(), v.end(), [](const analyse::Complex& x, const analyse::Complex& y) {
        return x.imag() != y.imag() ? x.imag() > y.imag() : x.real() > y.real();
      });
      return v;
    };
    const analyse::CVector a0 = sorted(s0.values), a1 = sorted(s1.values);
    double worst = 0.0;
    for (int k = 0; k < finite; ++k) {
      const double d = std::abs(a1[k] - a0[k]) / std::abs(a0[k]);
      worst = std::isnan(d) || d > worst ? d : worst;
    }
    EXPECT_LT(worst, 5e-9) << "at V = " << speed;
    EXPECT_EQ(s0.unstable, s1.unstable);
  }
}

}  // namespace
}  // namespace shimmy::assemble
