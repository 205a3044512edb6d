// The engine's options validate themselves: each field out of its range is refused as
// input, naming the options and the field, and the entry points (newton, continuation,
// branches, curves, simulation) refuse such options before any work.
#include "analyse/bifurcation.h"
#include "analyse/demos.h"
#include "analyse/simulation.h"
#include "io/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

namespace shimmy::analyse {
namespace {

/// The message of the InputError `f` throws ("" if none).
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expect_refused(const std::function<void()>& f, const std::string& options, const std::string& field) {
  const std::string m = refusal(f);
  EXPECT_NE(m.find(options + " options"), std::string::npos) << "'" << m << "'";
  EXPECT_NE(m.find(field), std::string::npos) << "'" << m << "'";
}

TEST(Options, DefaultsAreValid) {
  EXPECT_EQ(refusal([] { NewtonOptions{}.validate(); }), "");
  EXPECT_EQ(refusal([] { ContinuationOptions{}.validate(); }), "");
  EXPECT_EQ(refusal([] { BranchOptions{}.validate(); }), "");
  EXPECT_EQ(refusal([] { CurveOptions{}.validate(); }), "");
  EXPECT_EQ(refusal([] { SimulationOptions{}.validate(); }), "");
}

TEST(Options, EachFieldOutOfRangeIsNamed) {
  expect_refused([] { NewtonOptions{.max_iterations = 0}.validate(); }, "Newton", "max_iterations");
  expect_refused([] { NewtonOptions{.tolerance = NAN}.validate(); }, "Newton", "tolerance");
  expect_refused([] { NewtonOptions{.residual_tolerance = -1}.validate(); }, "Newton", "residual_tolerance");

  auto cont = [](auto change) {
    return [change] {
      ContinuationOptions o;
      change(o);
      o.validate();
    };
  };
  expect_refused(cont([](ContinuationOptions& o) { o.initial_step = 0; }), "continuation", "initial_step");
  expect_refused(cont([](ContinuationOptions& o) { o.max_step = INFINITY; }), "continuation", "max_step");
  expect_refused(cont([](ContinuationOptions& o) { o.min_step = 1.0; }), "continuation", "min_step");
  expect_refused(cont([](ContinuationOptions& o) { o.max_turn = 4.0; }), "continuation", "max_turn");
  expect_refused(cont([](ContinuationOptions& o) { o.max_points = 0; }), "continuation", "max_points");
  expect_refused(cont([](ContinuationOptions& o) { o.parameter_min = 2, o.parameter_max = 1; }), "continuation",
                 "parameter_min");
  expect_refused(cont([](ContinuationOptions& o) { o.direction = 0; }), "continuation", "direction");
  expect_refused(cont([](ContinuationOptions& o) { o.newton.max_iterations = -3; }), "Newton", "max_iterations");

  expect_refused(
      [] {
        BranchOptions o;
        o.bisection_depth = 0;
        o.validate();
      },
      "branch", "bisection_depth");
  expect_refused(
      [] {
        CurveOptions o;
        o.second_min = NAN;
        o.validate();
      },
      "curve", "second_min");
  expect_refused(
      [] {
        CurveOptions o;
        o.second_values = {1.0, INFINITY};
        o.validate();
      },
      "curve", "second_values");

  auto sim = [](auto change) {
    return [change] {
      SimulationOptions o;
      change(o);
      o.validate();
    };
  };
  expect_refused(sim([](SimulationOptions& o) { o.t_end = -1; }), "simulation", "t_end");
  expect_refused(sim([](SimulationOptions& o) { o.rtol = 0; }), "simulation", "rtol");
  expect_refused(sim([](SimulationOptions& o) { o.max_order = 6; }), "simulation", "max_order");
}

TEST(Options, EntryPointsRefuseBadOptionsBeforeAnyWork) {
  const AutoDiffSystem<demos::AB> system(demos::AB{});
  const Vector u = Vector::Zero(2);
  Vector p(3);
  p << 0.0, 14.0, 3.0;
  Vector x = u;
  expect_refused([&] { (void)solve_equilibrium(system, x, p, {.max_iterations = 0}, false); }, "Newton",
                 "max_iterations");
  BranchOptions bo;
  bo.continuation.max_step = -1;
  expect_refused([&] { (void)continue_equilibria(system, u, p, 0, bo); }, "continuation", "max_step");
  SimulationOptions so;
  so.output_interval = 0;
  expect_refused([&] { (void)simulate(system, u, u, p, so); }, "simulation", "output_interval");
}

}  // namespace
}  // namespace shimmy::analyse
