// The continuation engine against closed-form references: AUTO's `ab` model, Lorenz, a
// Brusselator chain (dense and sparse), and an index-3 constrained pendulum against its
// minimal-coordinate form. Lyapunov coefficient signs are checked against time
// integration at the Hopf point (the amplitude decays for l1 < 0 and grows for l1 > 0).
#include "analyse/augmented.h"
#include "analyse/bifurcation.h"
#include "analyse/demos.h"
#include "analyse/parallel.h"
#include "io/error.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <mutex>
#include <thread>

#include <cmath>

namespace shimmy::analyse {
namespace {

Vector vec(std::initializer_list<double> v) {
  Vector r(v.size());
  int i = 0;
  for (double x : v) r[i++] = x;
  return r;
}

std::vector<const SpecialPoint*> of_type(const Branch& b, PointType t) {
  std::vector<const SpecialPoint*> r;
  for (const auto& s : b.special)
    if (s.type == t) r.push_back(&s);
  return r;
}

/// Amplitude growth at a Hopf point: RK4 of the ODE u' = F(u, p) from u* + a q over many
/// periods; returns (final amplitude)/(initial amplitude) measured over whole periods.
double amplitude_ratio(const System& s, const SpecialPoint& h, double a0, int periods) {
  const int n = s.dimension();
  const double period = 2 * M_PI / h.omega;
  const int per = 400;
  const double dt = period / per;
  // Start at distance a0 on the major axis of the critical mode's ellipse, Re(e^{i theta} v)
  // at its longest: the eigenvector's phase is the eigensolver's choice, and the orbit's
  // amplitude, on which the cubic growth depends, must not be.
  Vector start = h.mode.real();
  for (int k = 0; k < 360; ++k) {
    const Vector d = (std::polar(1.0, 2 * M_PI * k / 360) * h.mode).real();
    if (d.norm() > start.norm()) start = d;
  }
  Vector u = h.u + a0 * start.normalized();
  auto f = [&](const Vector& x) {
    Vector r;
    s.residual(x, h.p, r);
    return r;
  };
  auto amplitude_over_period = [&]() {
    double m = 0;
    for (int k = 0; k < per; ++k) {
      const Vector k1 = f(u), k2 = f(u + 0.5 * dt * k1), k3 = f(u + 0.5 * dt * k2), k4 = f(u + dt * k3);
      u += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      m = std::max(m, (u - h.u).norm());
    }
    return m;
  };
  const double first = amplitude_over_period();
  double last = first;
  for (int k = 1; k < periods; ++k) last = amplitude_over_period();
  (void)n;
  return last / first;
}

// --- the ab model ----------------------------------------------------------------------------
// Equilibria: x2 = B x1 / (1 + beta), D = x1 e^{-x2} / (1 - x1). With a = x1/(1-x1) the
// Jacobian is [[-1-a, x1], [-B a, -1-beta+B x1]], so (beta = 3)
//   Hopf (trace 0, det > 0):  B x1^2 - (4 + B) x1 + 5 = 0,
//   fold (det 0):             B x1^2 - B x1 + 4 = 0 (real for B >= 16, cusp at B = 16),
//   Bogdanov-Takens (both):   x1 = 1/4, B = 64/3.

double ab_d(double x1, double b) { return x1 * std::exp(-b * x1 / 4.0) / (1.0 - x1); }

TEST(AbModel, AStartNewtonCannotReachSaysHowFarItGot) {
  // A start far from the equilibria with one Jacobian allowed: the failure is a
  // NoConvergence that carries its iterations and scaled residual, for the caller to act on.
  // An equilibrium's Newton is simplified: one Jacobian, and at most four iterations.
  AutoDiffSystem<demos::AB> system(demos::AB{});
  EquilibriumProblem problem(system, vec({0.0, 14.0, 3.0}), {0}, false);
  ContinuationOptions o;
  o.newton.max_iterations = 1;
  o.newton.damping = false;
  Continuation c(problem, o, 2);
  try {
    (void)c.start(vec({0.9, 0.5, 0.1}));
    ADD_FAILURE() << "started";
  } catch (const NoConvergence& e) {
    EXPECT_GE(e.iterations, 1) << e.what();
    EXPECT_LE(e.iterations, 4) << e.what();
    EXPECT_GT(e.residual, o.newton.residual_tolerance) << e.what();
    EXPECT_NE(std::string(e.what()).find(fmt::format("after {} iterations", e.iterations)), std::string::npos)
        << e.what();
  }
}

TEST(AbModel, HopfPointsAndFoldsInDMatchClosedForm) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  for (double b : {14.0, 15.0, 16.0, 17.0, 18.0}) {
    SCOPED_TRACE(b);
    BranchOptions o;
    o.continuation.initial_step = 0.01;
    o.continuation.max_step = 0.05;
    o.continuation.max_points = 2000;
    o.stop = [](const Vector& u, const Vector&) { return u[0] > 0.97; };
    const Branch br = continue_equilibria(system, vec({0, 0}), vec({0.0, b, 3.0}), 0, o);
    EXPECT_EQ(br.stop_reason, StopReason::user_event);
    // Hopf references.
    const double disc = std::sqrt((4 + b) * (4 + b) - 20 * b);
    std::vector<double> hopf_d;
    for (double x1 : {((4 + b) - disc) / (2 * b), ((4 + b) + disc) / (2 * b)})
      if (b * x1 * x1 - b * x1 + 4 > 0) hopf_d.push_back(ab_d(x1, b));
    const auto hb = of_type(br, PointType::hopf);
    ASSERT_EQ(hb.size(), hopf_d.size());
    for (std::size_t k = 0; k < hb.size(); ++k) {
      EXPECT_TRUE(hb[k]->located) << hb[k]->note;
      EXPECT_NEAR(hb[k]->p[0], hopf_d[k], 1e-10 * hopf_d[k]);
      // omega^2 = det J at trace zero.
      const double x1 = hb[k]->u[0], a = x1 / (1 - x1);
      const double det = (1 + a) * (4 - b * x1) + b * a * x1;
      EXPECT_NEAR(hb[k]->omega, std::sqrt(det), 1e-9);
      EXPECT_TRUE(std::isfinite(hb[k]->l1));
    }
    const auto lp = of_type(br, PointType::fold);
    if (b > 16.0) {
      const double d2 = std::sqrt(b * b - 16 * b);
      std::vector<double> got;
      for (auto* f : lp) got.push_back(f->p[0]);
      ASSERT_EQ(got.size(), 2u);
      // Along the branch x1 grows: the fold with the smaller x1 comes first.
      EXPECT_NEAR(lp[0]->u[0], (b - d2) / (2 * b), 1e-9);
      EXPECT_NEAR(lp[1]->u[0], (b + d2) / (2 * b), 1e-9);
      EXPECT_NEAR(got[0], ab_d((b - d2) / (2 * b), b), 1e-10);
      EXPECT_NEAR(got[1], ab_d((b + d2) / (2 * b), b), 1e-10);
    } else {
      EXPECT_TRUE(lp.empty());
    }
    // Stability changes exactly at the special points: the branch starts stable.
    EXPECT_EQ(br.unstable.front(), 0);
    EXPECT_TRUE(of_type(br, PointType::cusp_or_unclassified).empty());
  }
}

/// The ab model's equilibria in D at B = 14, beta = 3, from the origin up to x1 = stop_x1.
Branch ab_equilibria_b14(const System& system, double stop_x1) {
  BranchOptions o;
  o.continuation.max_step = 0.05;
  o.continuation.max_points = 2000;
  o.stop = [stop_x1](const Vector& u, const Vector&) { return u[0] > stop_x1; };
  return continue_equilibria(system, vec({0, 0}), vec({0.0, 14.0, 3.0}), 0, o);
}

TEST(AbModel, HopfPointsLocatedOnOtherThreadsAreTheSameInTheSameOrder) {
  // The two Hopf points at B = 14 located on the branch's thread, by worker threads
  // (BranchOptions::defer), by one worker that takes them in order while the branch's
  // thread takes the latest ones it waits behind (a JobPool, as shimmy-analyse runs it),
  // and by the branch's thread at its end (a defer whose tasks no thread starts): the same
  // points to the bit, in the order detected, each handed to `located` once. The spectra of the branch's points (the
  // first among them) are deferred too, and come out the same wherever they were computed.
  AutoDiffSystem<demos::AB> system(demos::AB{});
  auto run = [&](std::function<void(std::function<void()>)> defer, std::vector<double>& located) {
    BranchOptions o;
    o.continuation.max_step = 0.05;
    o.continuation.max_points = 2000;
    o.stop = [](const Vector& u, const Vector&) { return u[0] > 0.97; };
    o.defer = std::move(defer);
    auto mutex = std::make_shared<std::mutex>();
    o.located = [&located, mutex](const SpecialPoint& sp) {
      const std::scoped_lock lock(*mutex);
      located.push_back(sp.p[0]);
    };
    return continue_equilibria(system, vec({0, 0}), vec({0.0, 14.0, 3.0}), 0, o);
  };
  std::vector<double> here, by_workers, at_end;
  const Branch reference = run({}, here);
  std::vector<std::thread> workers;
  const Branch threaded = run([&](std::function<void()> task) { workers.emplace_back(std::move(task)); }, by_workers);
  for (auto& w : workers) w.join();
  std::vector<double> by_pool;
  const Branch pooled = [&] {
    JobPool pool(2);
    Branch b = run([&](std::function<void()> task) { pool.submit(std::move(task), INFINITY); }, by_pool);
    pool.finish();
    return b;
  }();
  std::vector<std::function<void()>> never_started;
  const Branch reclaimed = run([&](std::function<void()> task) { never_started.push_back(std::move(task)); }, at_end);
  const std::size_t tasks = reference.u.size() + 2;  // spectra, then the two locations
  ASSERT_EQ(workers.size(), tasks);
  ASSERT_EQ(never_started.size(), tasks);
  for (auto& task : never_started) task();  // taken already: nothing runs twice
  for (const Branch* b : {&threaded, &pooled, &reclaimed}) {
    ASSERT_EQ(b->u.size(), reference.u.size());
    EXPECT_EQ(b->unstable, reference.unstable);
    ASSERT_EQ(b->eigenvalues.size(), reference.eigenvalues.size());
    for (std::size_t i = 0; i < reference.eigenvalues.size(); ++i)
      EXPECT_EQ(b->eigenvalues[i], reference.eigenvalues[i]) << "point " << i;
    ASSERT_EQ(b->special.size(), reference.special.size());
    for (std::size_t i = 0; i < reference.special.size(); ++i) {
      const SpecialPoint &x = b->special[i], &y = reference.special[i];
      EXPECT_EQ(x.type, y.type) << i;
      EXPECT_TRUE(x.located) << x.note;
      EXPECT_EQ(x.index, y.index) << i;
      EXPECT_EQ(x.p, y.p) << i;
      EXPECT_EQ(x.u, y.u) << i;
      EXPECT_EQ(x.omega, y.omega) << i;
      EXPECT_EQ(x.l1, y.l1) << i;
    }
  }
  ASSERT_EQ(here.size(), 2u);
  std::sort(by_workers.begin(), by_workers.end());
  EXPECT_EQ(by_workers, here);
  std::sort(by_pool.begin(), by_pool.end());
  EXPECT_EQ(by_pool, here);
  EXPECT_EQ(at_end, here);
}

TEST(AbModel, LyapunovSignAgreesWithTimeIntegration) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  const Branch br = ab_equilibria_b14(system, 0.97);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), 2u);
  for (const SpecialPoint* h : hb) {
    SCOPED_TRACE(h->p[0]);
    ASSERT_TRUE(std::isfinite(h->l1));
    ASSERT_GT(std::abs(h->l1), 1e-3);
    const double ratio = amplitude_ratio(system, *h, 2e-2, 300);
    if (h->l1 < 0)
      EXPECT_LT(ratio, 0.98);
    else
      EXPECT_GT(ratio, 1.02);
  }
}

TEST(AbModel, HopfCurveEndsAtTheBogdanovTakensPoint) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  const Branch br = ab_equilibria_b14(system, 0.6);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), 1u);
  CurveOptions co;
  co.continuation.initial_step = 0.05;  // more than 10 points to check against the closed form
  co.continuation.max_step = 0.1;
  co.continuation.max_points = 1000;
  co.second_max = 40.0;
  // D decreases towards the Bogdanov-Takens point as B grows.
  co.continuation.direction = -1;
  const Branch curve = continue_hopf_curve(system, *hb[0], 0, 1, co);
  ASSERT_GT(curve.u.size(), 10u);
  for (std::size_t i = 0; i < curve.u.size(); ++i) {
    const double x1 = curve.u[i][0], b = curve.p[i][1];
    EXPECT_NEAR(b * x1 * x1 - (4 + b) * x1 + 5, 0.0, 1e-8) << "point " << i;
    EXPECT_NEAR(curve.p[i][0], ab_d(x1, b), 1e-9);
  }
  const auto bt = of_type(curve, PointType::bogdanov_takens);
  ASSERT_EQ(bt.size(), 1u) << describe(curve.stop_reason);
  EXPECT_NEAR(bt[0]->p[1], 64.0 / 3.0, 1e-7);
  EXPECT_NEAR(bt[0]->p[0], std::exp(-4.0 / 3.0) / 3.0, 1e-9);
  EXPECT_NEAR(bt[0]->u[0], 0.25, 1e-7);
  EXPECT_EQ(curve.stop_reason, StopReason::bogdanov_takens);
}

TEST(AbModel, BothCurvesFromOneStartRunAsFromTheirOwnAndKeepTheLocatedL1) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  const Branch br = ab_equilibria_b14(system, 0.6);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), 1u);
  ASSERT_EQ(hb[0]->adjoint_mode.size(), 2);
  CurveOptions co;
  co.second_min = 10.0;
  co.second_max = 18.0;
  const CurveStart start = curve_start(system, *hb[0], 0, 1, co);
  // The located point is on the curve already: the start keeps it, and its l1.
  EXPECT_EQ(start.newton_iterations, 0);
  EXPECT_EQ(start.l1, hb[0]->l1);
  // The same start without the location's left vector: borders of the same null space,
  // the same point, tangent and l1.
  SpecialPoint bare = *hb[0];
  bare.adjoint_mode.resize(0);
  const CurveStart again = curve_start(system, bare, 0, 1, co);
  EXPECT_EQ(again.x, start.x);
  EXPECT_LT((again.tangent - start.tangent).norm(), 1e-12 * start.tangent.norm());
  EXPECT_NEAR(again.l1, start.l1, 1e-10 * std::abs(start.l1));
  for (int direction : {+1, -1}) {
    co.continuation.direction = direction;
    const Branch shared = continue_curve(system, start, co);
    const Branch own = continue_hopf_curve(system, *hb[0], 0, 1, co);
    ASSERT_GT(shared.u.size(), 3u);
    ASSERT_EQ(shared.u.size(), own.u.size());
    for (std::size_t i = 0; i < shared.u.size(); ++i) {
      EXPECT_EQ(shared.u[i], own.u[i]) << "direction " << direction << ", point " << i;
      EXPECT_EQ(shared.p[i], own.p[i]);
      EXPECT_EQ(shared.l1[i], own.l1[i]);
    }
    // Each direction leaves the start the way it says: D (the first parameter) grows with +1.
    EXPECT_GT(direction * (shared.p[1][0] - shared.p[0][0]), 0.0);
  }
  const auto [ahead, behind] = curve_reach(start, co);
  EXPECT_GT(ahead, 0.0);
  EXPECT_GT(behind, 0.0);
}

TEST(AbModel, HopfCurveGetsExactPointsAtRequestedValuesOfTheSecondParameter) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  const Branch br = ab_equilibria_b14(system, 0.6);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), 1u);
  CurveOptions co;
  co.continuation.max_step = 0.2;
  co.second_max = 40.0;
  co.continuation.direction = -1;
  // Values passed by the curve (B from 14 up to the Bogdanov-Takens point at 64/3), one
  // outside it (never passed), and one the start sits on (not a pass).
  co.second_values = {15.5, 18.25, 21.0, 30.0, 14.0};
  const Branch curve = continue_hopf_curve(system, *hb[0], 0, 1, co);
  EXPECT_EQ(curve.unlocated_requests, 0);
  for (double b : {15.5, 18.25, 21.0}) {
    SCOPED_TRACE(b);
    int at = 0;
    for (std::size_t i = 0; i < curve.u.size(); ++i) {
      if (curve.p[i][1] != b) continue;  // exactly on the hyperplane: Newton keeps it
      ++at;
      const double x1 = curve.u[i][0];
      EXPECT_NEAR(b * x1 * x1 - (4 + b) * x1 + 5, 0.0, 1e-10);
      EXPECT_NEAR(curve.p[i][0], ab_d(x1, b), 1e-11);
      // In order along the curve: between its neighbours in B.
      if (i > 0 && i + 1 < curve.u.size()) {
        EXPECT_LT((curve.p[i - 1][1] - b) * (curve.p[i + 1][1] - b), 0.0);
      }
    }
    EXPECT_EQ(at, 1);
  }
  int at30 = 0;
  for (const auto& p : curve.p) at30 += p[1] == 30.0;
  EXPECT_EQ(at30, 0);
}

TEST(AbModel, FoldCurveSatisfiesTheFoldConditionAndMeetsBogdanovTakens) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  BranchOptions o;
  o.continuation.max_step = 0.05;
  o.stop = [](const Vector& u, const Vector&) { return u[0] > 0.5; };
  const Branch br = continue_equilibria(system, vec({0, 0}), vec({0.0, 18.0, 3.0}), 0, o);
  const auto lp = of_type(br, PointType::fold);
  ASSERT_EQ(lp.size(), 1u);
  EXPECT_NEAR(lp[0]->u[0], 1.0 / 3.0, 1e-9);
  CurveOptions co;
  co.continuation.max_step = 0.2;
  co.continuation.max_points = 400;
  co.second_max = 25.0;
  co.second_min = 16.5;
  co.continuation.direction = -1;
  const Branch curve = continue_fold_curve(system, *lp[0], 0, 1, co);
  ASSERT_GT(curve.u.size(), 5u);
  for (std::size_t i = 0; i < curve.u.size(); ++i) {
    const double x1 = curve.u[i][0], b = curve.p[i][1];
    EXPECT_NEAR(b * x1 * x1 - b * x1 + 4, 0.0, 1e-8) << "point " << i;
  }
  const auto bt = of_type(curve, PointType::bogdanov_takens);
  ASSERT_EQ(bt.size(), 1u) << describe(curve.stop_reason) << " last B " << curve.p.back()[1];
  EXPECT_NEAR(bt[0]->p[1], 64.0 / 3.0, 1e-7);
  EXPECT_NEAR(bt[0]->u[0], 0.25, 1e-7);
}

/// l1 of the ab model from hand-derived derivatives: the nonlinear part is
/// (1, B) D (1-x1) e^{x2}, whose second and third derivatives are written out here, so this
/// reference shares no differentiation code with the engine.
double ab_l1_reference(double b) {
  const double disc = std::sqrt((4 + b) * (4 + b) - 20 * b);
  const double x1 = ((4 + b) - disc) / (2 * b), x2 = b * x1 / 4.0, d = ab_d(x1, b);
  const double e = d * std::exp(x2), a = x1 / (1 - x1);
  Eigen::Matrix2d j;
  j << -1 - a, x1, -b * a, -4 + b * x1;
  const double omega = std::sqrt(j.determinant());
  using C = std::complex<double>;
  using V2 = Eigen::Vector2cd;
  // q: (J - i w) q = 0; p: (J^T + i w) p = 0, p^H q = 1.
  V2 q(j(0, 1), C(0, omega) - j(0, 0));
  q.normalize();
  V2 pl(j(1, 0), C(0, -omega) - j(0, 0));
  pl = pl / std::conj(pl.dot(q));
  const Eigen::Vector2d dir(1.0, b);
  auto bil = [&](const V2& x, const V2& y) -> V2 {
    return dir.cast<C>() * (-e * (x[0] * y[1] + x[1] * y[0]) + (1 - x1) * e * x[1] * y[1]);
  };
  auto tri = [&](const V2& x, const V2& y, const V2& z) -> V2 {
    return dir.cast<C>() *
           (-e * (x[0] * y[1] * z[1] + x[1] * y[0] * z[1] + x[1] * y[1] * z[0]) + (1 - x1) * e * x[1] * y[1] * z[1]);
  };
  const V2 qb = q.conjugate();
  const V2 h11 = -j.cast<C>().inverse() * bil(q, qb);
  const V2 h20 = (C(0, 2 * omega) * Eigen::Matrix2cd::Identity() - j.cast<C>()).inverse() * bil(q, q);
  const C g = pl.dot(tri(q, q, qb)) + 2.0 * pl.dot(bil(q, h11)) + pl.dot(bil(qb, h20));
  return g.real() / (2 * omega);
}

TEST(AbModel, BautinPointOnTheHopfCurveMatchesHandDerivedLyapunovCoefficient) {
  // Reference: the zero of the hand-derived l1 along the closed-form Hopf curve
  // (lower root), by bisection between the curve's turning point and B = 14.
  double lo = 6 + std::sqrt(20.0) + 1e-9, hi = 14.0;
  ASSERT_LT(ab_l1_reference(lo) * ab_l1_reference(hi), 0.0);
  for (int it = 0; it < 200 && hi - lo > 1e-13; ++it) {
    const double mid = 0.5 * (lo + hi);
    (ab_l1_reference(mid) * ab_l1_reference(lo) > 0 ? lo : hi) = mid;
  }
  const double b_gh = 0.5 * (lo + hi);
  AutoDiffSystem<demos::AB> system(demos::AB{});
  const Branch br = ab_equilibria_b14(system, 0.6);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), 1u);
  EXPECT_NEAR(hb[0]->l1, ab_l1_reference(14.0), 1e-8 * std::abs(hb[0]->l1));
  CurveOptions co;
  co.continuation.max_step = 0.2;
  co.continuation.max_points = 1000;
  co.second_min = 5.0;
  co.second_max = 60.0;            // the curve's l1 vanishes once more near B = 157, where D ~ 2e-14
  co.continuation.direction = +1;  // D grows, B falls towards the turning point
  const Branch curve = continue_hopf_curve(system, *hb[0], 0, 1, co);
  const auto gh = of_type(curve, PointType::bautin);
  ASSERT_EQ(gh.size(), 1u) << describe(curve.stop_reason);
  EXPECT_NEAR(gh[0]->p[1], b_gh, 1e-8);
  EXPECT_NEAR(gh[0]->p[0], ab_d(gh[0]->u[0], gh[0]->p[1]), 1e-10);
  EXPECT_TRUE(of_type(curve, PointType::zero_hopf).empty());
}

/// A Hopf pair p1 +- i and a real eigenvalue p2, coupled quadratically: the Hopf curve is
/// p1 = 0 and it has a zero-Hopf point at p2 = 0.
struct ZeroHopfModel {
  int dimension() const { return 3; }
  std::vector<std::string> parameter_names() const { return {"p1", "p2"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    const T r2 = u[0] * u[0] + u[1] * u[1];
    f[0] = p[0] * u[0] - u[1] - u[0] * r2 + u[0] * u[2];
    f[1] = u[0] + p[0] * u[1] - u[1] * r2;
    f[2] = p[1] * u[2] + r2 - u[2] * u[2] * u[2];
  }
};

TEST(HopfCurves, ZeroHopfPointWhereARealEigenvalueCrossesZero) {
  AutoDiffSystem<ZeroHopfModel> system(ZeroHopfModel{});
  BranchOptions o;
  o.continuation.parameter_max = 0.5;
  const Branch br = continue_equilibria(system, vec({0, 0, 0}), vec({-0.5, -1.0}), 0, o);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), 1u);
  EXPECT_NEAR(hb[0]->p[0], 0.0, 1e-12);
  EXPECT_NEAR(hb[0]->omega, 1.0, 1e-12);
  CurveOptions co;
  co.continuation.max_step = 0.3;
  co.second_max = 1.0;
  co.continuation.direction = +1;
  // The curve is vertical in (p1, p2): drive it by the second parameter.
  Branch curve = continue_hopf_curve(system, *hb[0], 0, 1, co);
  if (curve.p.back()[1] < -0.9) {
    co.continuation.direction = -1;
    curve = continue_hopf_curve(system, *hb[0], 0, 1, co);
  }
  for (const Vector& p : curve.p) EXPECT_NEAR(p[0], 0.0, 1e-10);
  const auto zh = of_type(curve, PointType::zero_hopf);
  ASSERT_EQ(zh.size(), 1u) << describe(curve.stop_reason) << ", last p2 = " << curve.p.back()[1];
  EXPECT_NEAR(zh[0]->p[1], 0.0, 1e-9);
}

TEST(Lorenz, HopfCurveInRhoSigmaFollowsTheClosedForm) {
  AutoDiffSystem<demos::Lorenz> system(demos::Lorenz{});
  const double b = 8.0 / 3.0, sigma = 10.0;
  const double rho = sigma * (sigma + b + 3.0) / (sigma - b - 1.0);
  const double x = std::sqrt(b * (rho - 1));
  Vector u = vec({x, x, rho - 1});
  SparseMatrix j;
  const Vector p = vec({rho, sigma, b});
  system.jacobian(u, p, j, nullptr);
  EigenOptions eo;
  eo.vectors = true;
  const Spectrum s = pencil_spectrum(j, system.mass(u, p), true, -1, eo);
  int k = 0;
  while (k < s.values.size() && s.values[k].imag() <= 0) ++k;
  ASSERT_LT(k, s.values.size());
  const SpecialPoint h = locate_hopf(system, u, vec({rho * 1.01, sigma, b}), 0, s.values[k], s.vectors.col(k), {}, eo);
  ASSERT_TRUE(h.located);
  CurveOptions co;
  co.continuation.max_step = 1.0;
  co.continuation.max_points = 200;
  co.second_min = 5.0;
  co.second_max = 20.0;
  const Branch curve = continue_hopf_curve(system, h, 0, 1, co);
  ASSERT_GT(curve.u.size(), 5u);
  for (std::size_t i = 0; i < curve.u.size(); ++i) {
    const double sg = curve.p[i][1];
    EXPECT_NEAR(curve.p[i][0], sg * (sg + b + 3.0) / (sg - b - 1.0), 1e-8 * curve.p[i][0]);
    EXPECT_NEAR(curve.omega[i], std::sqrt(b * (sg + curve.p[i][0])), 1e-8);
  }
  EXPECT_EQ(curve.stop_reason, StopReason::parameter_bound);
}

TEST(Lorenz, HopfCurveLandsOnEveryRequestedValueAndFollowsTheClosedFormBetweenThem) {
  // rho_H(sigma) = sigma (sigma + b + 3) / (sigma - b - 1) falls from 31.4 at sigma = 20 to
  // its minimum 24.7 near sigma = 9.5 and rises steeply to 40 at the bound sigma = 5.
  // With a requested value every 0.5 in sigma, the steps land on each (stretched onto it
  // when a step would end just short of it), and the polyline through the points stays
  // within 1 % of the closed form between them.
  AutoDiffSystem<demos::Lorenz> system(demos::Lorenz{});
  const double b = 8.0 / 3.0;
  auto rho_h = [&](double sg) { return sg * (sg + b + 3.0) / (sg - b - 1.0); };
  const double sigma = 20.0, rho = rho_h(sigma), x = std::sqrt(b * (rho - 1));
  const Vector u = vec({x, x, rho - 1});
  SparseMatrix j;
  system.jacobian(u, vec({rho, sigma, b}), j, nullptr);
  EigenOptions eo;
  eo.vectors = true;
  const Spectrum s = pencil_spectrum(j, system.mass(u, vec({rho, sigma, b})), true, -1, eo);
  int k = 0;
  while (k < s.values.size() && s.values[k].imag() <= 0) ++k;
  ASSERT_LT(k, s.values.size());
  const SpecialPoint h = locate_hopf(system, u, vec({rho * 1.01, sigma, b}), 0, s.values[k], s.vectors.col(k), {}, eo);
  ASSERT_TRUE(h.located);
  CurveOptions co;  // the default steps
  co.continuation.parameter_min = 20.0;
  co.continuation.parameter_max = 45.0;
  co.continuation.direction = -1;  // rho falls: sigma falls
  co.second_min = 5.0;
  co.second_max = 20.0;
  for (double v = 5.5; v < 20.0; v += 0.5) co.second_values.push_back(v);
  const Branch curve = continue_hopf_curve(system, h, 0, 1, co);
  ASSERT_GT(curve.u.size(), 2u);
  EXPECT_NEAR(curve.p.back()[1], 5.0, 1e-12);
  EXPECT_EQ(curve.stop_reason, StopReason::parameter_bound);
  for (double v : co.second_values) {
    int at = 0;
    for (const Vector& p : curve.p) at += std::abs(p[1] - v) < 1e-12 ? 1 : 0;
    EXPECT_EQ(at, 1) << "sigma = " << v;
  }
  double worst = 0.0;
  for (std::size_t i = 0; i + 1 < curve.p.size(); ++i) {
    const double s0 = curve.p[i][1], s1 = curve.p[i + 1][1], r0 = curve.p[i][0], r1 = curve.p[i + 1][0];
    EXPECT_NEAR(r0, rho_h(s0), 1e-8 * r0);
    for (int q = 1; q < 8; ++q) {
      const double t = q / 8.0, sg = s0 + t * (s1 - s0);
      worst = std::max(worst, std::abs(r0 + t * (r1 - r0) - rho_h(sg)) / rho_h(sg));
    }
  }
  EXPECT_LT(worst, 0.01) << curve.u.size() << " points";
}

// --- Lorenz ------------------------------------------------------------------------------------

TEST(Lorenz, PitchforkAtOneThenSubcriticalHopfOnTheBranchedSolution) {
  AutoDiffSystem<demos::Lorenz> system(demos::Lorenz{});
  const double sigma = 10.0, b = 8.0 / 3.0;
  BranchOptions o;
  o.continuation.max_step = 0.5;
  o.continuation.parameter_min = 0.0;
  o.continuation.parameter_max = 3.0;
  const Branch trivial = continue_equilibria(system, vec({0, 0, 0}), vec({0.5, sigma, b}), 0, o);
  const auto bp = of_type(trivial, PointType::branch_point);
  ASSERT_EQ(bp.size(), 1u);
  EXPECT_NEAR(bp[0]->p[0], 1.0, 1e-9);
  EXPECT_TRUE(of_type(trivial, PointType::hopf).empty());
  EXPECT_EQ(trivial.stop_reason, StopReason::parameter_bound);
  EXPECT_NEAR(trivial.p.back()[0], 3.0, 1e-12);

  // Switch to the bifurcating branch (x = y = +-sqrt(b (rho - 1)), z = rho - 1).
  const BranchStart start = switch_branch(system, *bp[0], 0, bp[0]->mode.real(), 0.05);
  BranchOptions o2 = o;
  o2.continuation.parameter_max = 30.0;
  o2.continuation.max_step = 1.0;
  // The pitchfork's new branch bends to rho > 1 on both sides: either sign of the
  // direction reaches the Hopf point.
  o2.start_direction = start.direction;
  const Branch c = continue_equilibria(system, start.u, start.p, 0, o2);
  EXPECT_GT(std::abs(c.u[1][0]), 0.04);
  EXPECT_EQ(c.stop_reason, StopReason::parameter_bound);
  for (std::size_t i = 0; i < c.u.size(); ++i) {
    const double rho = c.p[i][0];
    EXPECT_NEAR(c.u[i][2], rho - 1.0, 1e-8);
    EXPECT_NEAR(c.u[i][0] * c.u[i][0], b * (rho - 1.0), 1e-7);
  }
  const auto hb = of_type(c, PointType::hopf);
  ASSERT_EQ(hb.size(), 1u);
  const double rho_h = sigma * (sigma + b + 3.0) / (sigma - b - 1.0);
  EXPECT_NEAR(hb[0]->p[0], rho_h, 1e-10 * rho_h);
  EXPECT_NEAR(hb[0]->omega, std::sqrt(b * (sigma + rho_h)), 1e-9);
  // Subcritical: the classical result, and the amplitude grows at the Hopf point.
  EXPECT_GT(hb[0]->l1, 0.0);
  EXPECT_GT(amplitude_ratio(system, *hb[0], 0.5, 300), 1.02) << "l1 = " << hb[0]->l1;
}

// --- Brusselator chain ---------------------------------------------------------------------------

std::vector<double> brusselator_hopf_references(int cells, double lo, double hi) {
  auto p = demos::Brusselator::default_parameters(cells);
  std::vector<double> r;
  for (int k = 1; k <= cells; ++k) {
    const double l = 4.0 * std::pow(std::sin(k * M_PI / (2.0 * (cells + 1))), 2);
    const double a = p[1], du = p[2], dv = p[3];
    if (a * a + a * a * (du - dv) * l <= dv * dv * l * l) continue;  // no complex pair at trace 0
    const double bk = demos::Brusselator::hopf_value(k, cells, p);
    if (bk > lo && bk < hi) r.push_back(bk);
  }
  return r;
}

void check_brusselator(int cells, EigenMethod method, double max_step) {
  AutoDiffSystem<demos::Brusselator> system(demos::Brusselator{.cells = cells});
  auto pv = demos::Brusselator::default_parameters(cells, 4.5);
  const Vector p = Eigen::Map<const Vector>(pv.data(), pv.size());
  Vector u(2 * cells);
  for (int i = 0; i < cells; ++i) u.segment(2 * i, 2) << p[1], p[0] / p[1];
  BranchOptions o;
  o.eigen.method = method;
  o.continuation.parameter_max = 12.0;
  o.continuation.max_step = max_step;
  o.continuation.initial_step = max_step;
  o.lyapunov = false;
  const Branch br = continue_equilibria(system, u, p, 0, o);
  EXPECT_EQ(br.stop_reason, StopReason::parameter_bound);
  const auto ref = brusselator_hopf_references(cells, 4.5, 12.0);
  ASSERT_GE(ref.size(), 8u);
  const auto hb = of_type(br, PointType::hopf);
  ASSERT_EQ(hb.size(), ref.size());
  for (std::size_t k = 0; k < ref.size(); ++k) {
    EXPECT_TRUE(hb[k]->located) << hb[k]->note;
    EXPECT_NEAR(hb[k]->p[0], ref[k], 1e-10 * ref[k]) << "Hopf point " << k + 1;
  }
  EXPECT_EQ(br.unstable.back(), 2 * static_cast<int>(ref.size()));
}

TEST(Brusselator, EveryHopfPointDenseSmallSteps) { check_brusselator(20, EigenMethod::dense, 0.5); }
TEST(Brusselator, EveryHopfPointDenseOneHugeStep) {
  // The whole range in one or two steps: bisection on the unstable count separates them.
  check_brusselator(20, EigenMethod::dense, 200.0);
}
TEST(Brusselator, EveryHopfPointSparseArnoldiAtLargeN) { check_brusselator(400, EigenMethod::sparse, 20.0); }

// --- constrained pendulum ------------------------------------------------------------------------

TEST(ConstrainedPendulum, SameEigenvaluesAndHopfPointAsMinimalCoordinates) {
  const double m = 2.0, len = 0.8, g = 9.81, c0 = 0.3, kappa = 0.5;
  for (bool declared : {true, false}) {
    SCOPED_TRACE(declared ? "finite count declared" : "finite count from the threshold");
    AutoDiffSystem<demos::PendulumMinimal> minimal(demos::PendulumMinimal{});
    AutoDiffSystem<demos::PendulumCartesian> cartesian(demos::PendulumCartesian{.declare_finite_count = declared});
    // Eigenvalues at several mu: the two finite eigenvalues of the 5 x 5 pencil.
    for (double mu : {0.0, 0.2, 0.5}) {
      const Vector p = vec({mu, m, len, g, c0, kappa});
      SparseMatrix jm, jc;
      minimal.jacobian(vec({0, 0}), p, jm, nullptr);
      const Vector sc = vec({0, -len, 0, 0, m * g / (2 * len)});
      Vector f;
      cartesian.residual(sc, p, f);
      ASSERT_LT(f.norm(), 1e-12);
      cartesian.jacobian(sc, p, jc, nullptr);
      const Spectrum a = pencil_spectrum(jm, minimal.mass(vec({0, 0}), p), true, -1, {});
      const Spectrum b = pencil_spectrum(jc, cartesian.mass(sc, p), false, cartesian.finite_eigenvalue_count(), {});
      ASSERT_EQ(b.values.size(), 2);
      for (int k = 0; k < 2; ++k) EXPECT_LT(std::abs(a.values[k] - b.values[k]), 1e-9) << a.values[k];
    }
    BranchOptions o;
    o.continuation.parameter_max = 1.0;
    o.continuation.max_step = 0.1;
    const Vector p0 = vec({0.0, m, len, g, c0, kappa});
    const Branch bm = continue_equilibria(minimal, vec({0, 0}), p0, 0, o);
    const Branch bc = continue_equilibria(cartesian, vec({0, -len, 0, 0, m * g / (2 * len)}), p0, 0, o);
    const auto hm = of_type(bm, PointType::hopf), hc = of_type(bc, PointType::hopf);
    ASSERT_EQ(hm.size(), 1u);
    ASSERT_EQ(hc.size(), 1u);
    EXPECT_NEAR(hm[0]->p[0], c0, 1e-10);
    EXPECT_NEAR(hc[0]->p[0], c0, 1e-10);
    EXPECT_NEAR(hm[0]->omega, std::sqrt(g / len), 1e-10);
    EXPECT_NEAR(hc[0]->omega, std::sqrt(g / len), 1e-10);
    // Cubic velocity damping makes it supercritical in both forms.
    EXPECT_LT(hm[0]->l1, 0.0);
    EXPECT_LT(hc[0]->l1, 0.0);
    EXPECT_LT(amplitude_ratio(minimal, *hm[0], 0.1, 100), 0.95);
  }
}

TEST(ConstrainedPendulum, NegativeCubicDampingIsSubcritical) {
  AutoDiffSystem<demos::PendulumCartesian> cartesian(demos::PendulumCartesian{});
  BranchOptions o;
  o.continuation.parameter_max = 1.0;
  const double len = 0.8, m = 2.0;
  const Branch bc = continue_equilibria(cartesian, vec({0, -len, 0, 0, m * 9.81 / (2 * len)}),
                                        vec({0.0, m, len, 9.81, 0.3, -0.5}), 0, o);
  const auto hc = of_type(bc, PointType::hopf);
  ASSERT_EQ(hc.size(), 1u);
  EXPECT_GT(hc[0]->l1, 0.0);
}

// --- neutral saddles and critical modes -------------------------------------------------------

/// Eigenvalues 1 and p - 1 (a saddle whose eigenvalue sum p crosses zero at p = 0: a
/// neutral saddle, which a Hopf test function on pair sums would flag) and a damped pair
/// -0.5 +- 2i. Nothing loses stability: no special point may be reported.
struct NeutralSaddle {
  int dimension() const { return 4; }
  std::vector<std::string> parameter_names() const { return {"p"}; }
  template <typename T>
  void rhs(std::span<const T> u, std::span<const T> p, std::span<T> f) const {
    f[0] = u[0] + u[1] * u[1];
    f[1] = (p[0] - 1.0) * u[1];
    f[2] = -0.5 * u[2] - 2.0 * u[3] + u[0] * u[2];
    f[3] = 2.0 * u[2] - 0.5 * u[3];
  }
};

TEST(Detection, NeutralSaddleIsNotAHopfPointAndCriticalModesAreStored) {
  AutoDiffSystem<NeutralSaddle> system(NeutralSaddle{});
  BranchOptions o;
  o.continuation.parameter_max = 0.9;
  o.continuation.max_step = 0.05;
  o.store_critical_modes = true;
  const Branch br = continue_equilibria(system, Vector::Zero(4), vec({-0.9}), 0, o);
  EXPECT_TRUE(br.special.empty());
  for (int k : br.unstable) EXPECT_EQ(k, 1);
  ASSERT_EQ(br.critical_modes.size(), br.u.size());
  // The rightmost eigenvalue is 1, its eigenvector e_1.
  for (const CVector& m : br.critical_modes) EXPECT_NEAR(std::abs(m[0]), 1.0, 1e-12);
}

// --- convergence of the minimally augmented systems ------------------------------------------------

void expect_quadratic(const std::vector<double>& e) {
  ASSERT_GE(e.size(), 3u);
  int checked = 0;
  for (std::size_t k = 0; k + 1 < e.size(); ++k) {
    if (e[k] > 1e-2 || e[k + 1] < 1e-12) continue;
    EXPECT_LT(e[k + 1], 20.0 * e[k] * e[k]) << "iteration " << k;
    ++checked;
  }
  EXPECT_GE(checked, 1);
}

TEST(AugmentedSystems, NewtonConvergesQuadratically) {
  AutoDiffSystem<demos::AB> system(demos::AB{});
  const double b = 18.0;
  // Hopf: start 3% off in D and 5% off in omega from the closed-form point.
  const double disc = std::sqrt((4 + b) * (4 + b) - 20 * b);
  const double x1 = ((4 + b) - disc) / (2 * b), d = ab_d(x1, b);
  Vector p = vec({d * 1.03, b, 3.0});
  Vector u = vec({x1 * 1.02, b * x1 / 4.0});
  SparseMatrix j;
  system.jacobian(u, p, j, nullptr);
  EigenOptions eo;
  eo.vectors = true;
  const Spectrum s = pencil_spectrum(j, system.mass(u, p), true, -1, eo);
  int k = s.values[0].imag() > 0 ? 0 : 1;
  // Full Newton (a Hopf system's residual is cheap, its Newton simplified by default): the
  // convergence rate checks the Jacobian.
  const SpecialPoint h =
      locate_hopf(system, u, p, 0, s.values[k] * 1.05, s.vectors.col(k),
                  {.max_iterations = 20, .tolerance = 1e-14, .residual_tolerance = 1e-14, .simplified = false}, eo);
  ASSERT_TRUE(h.located) << h.note;
  EXPECT_NEAR(h.p[0], d, 1e-12);
  expect_quadratic(h.newton_updates);
  // Fold: from 2% off.
  const double xf = (b - std::sqrt(b * b - 16 * b)) / (2 * b);
  const SpecialPoint f =
      locate_fold(system, vec({xf * 1.02, b * xf * 1.02 / 4}), vec({ab_d(xf, b) * 1.02, b, 3.0}), 0, vec({1.0, 1.0}),
                  {.max_iterations = 20, .tolerance = 1e-14, .residual_tolerance = 1e-14}, eo);
  ASSERT_TRUE(f.located) << f.note;
  EXPECT_NEAR(f.u[0], xf, 1e-12);
  expect_quadratic(f.newton_updates);
}

/// A system that counts the AD Jacobians F_u asked of the one it wraps.
class CountingSystem final : public System {
 public:
  explicit CountingSystem(const System& s) : s_(s) {}
  [[nodiscard]] int dimension() const override { return s_.dimension(); }
  [[nodiscard]] const std::vector<std::string>& parameter_names() const override { return s_.parameter_names(); }
  [[nodiscard]] bool is_sparse() const override { return s_.is_sparse(); }
  [[nodiscard]] bool identity_mass() const override { return s_.identity_mass(); }
  void residual(const Vector& u, const Vector& p, Vector& f) const override { s_.residual(u, p, f); }
  void jacobian(const Vector& u, const Vector& p, SparseMatrix& fu, Matrix* fp) const override {
    ++jacobians;
    s_.jacobian(u, p, fu, fp);
  }
  [[nodiscard]] SparseMatrix mass(const Vector& u, const Vector& p) const override { return s_.mass(u, p); }
  [[nodiscard]] Vector mass_times(const Vector& u, const Vector& p, const Vector& z) const override {
    return s_.mass_times(u, p, z);
  }
  void jacobian_times(const Vector& u, const Vector& p, const Vector& x, const Vector& y, Vector& f, Vector& fx,
                      Vector& fy) const override {
    s_.jacobian_times(u, p, x, y, f, fx, fy);
  }
  [[nodiscard]] bool cheap_jacobian_times() const override { return s_.cheap_jacobian_times(); }
  void second_derivatives(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2,
                          SecondDerivatives& out) const override {
    s_.second_derivatives(u, p, x1, x2, out);
  }
  void second_derivative_rows(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2, const Vector& y1,
                              const Vector& y2, SecondDerivativeRows& out) const override {
    s_.second_derivative_rows(u, p, x1, x2, y1, y2, out);
  }
  [[nodiscard]] Vector bilinear(const Vector& u, const Vector& p, const Vector& x, const Vector& y) const override {
    return s_.bilinear(u, p, x, y);
  }
  [[nodiscard]] Vector trilinear(const Vector& u, const Vector& p, const Vector& x, const Vector& y,
                                 const Vector& z) const override {
    return s_.trilinear(u, p, x, y, z);
  }
  mutable int jacobians = 0;

 private:
  const System& s_;
};

/// The ab model's Hopf point for B = 18 in closed form, with its critical mode q and
/// frequency from the pencil's spectrum there.
struct AbHopfPoint {
  double b = 18.0, x1 = 0.0, d = 0.0, omega = 0.0;
  Vector u, p;
  CVector q;
};
AbHopfPoint ab_hopf_point(const System& ab) {
  AbHopfPoint h;
  const double b = h.b;
  const double disc = std::sqrt((4 + b) * (4 + b) - 20 * b);
  h.x1 = ((4 + b) - disc) / (2 * b);
  h.d = ab_d(h.x1, b);
  h.u = vec({h.x1, b * h.x1 / 4.0});
  h.p = vec({h.d, b, 3.0});
  SparseMatrix j;
  ab.jacobian(h.u, h.p, j, nullptr);
  EigenOptions eo;
  eo.vectors = true;
  const Spectrum s = pencil_spectrum(j, ab.mass(h.u, h.p), true, -1, eo);
  const int k = s.values[0].imag() > 0 ? 0 : 1;
  h.q = s.vectors.col(k).normalized();
  h.omega = s.values[k].imag();
  return h;
}

TEST(AugmentedSystems, TheHopfResidualByRefinementNeedsNoJacobianAndNewtonOnItIsExact) {
  // At the ab model's Hopf point for B = 18 the problem linearises (F_u, the factors of M).
  // A residual near it is then refined from those factors with F_u v alone, to a hundredth
  // of its change (an inexact Newton step's forcing term), and Newton on these residuals
  // converges to the closed-form point. Far away the refinement does not contract and the
  // residual is the direct one, exact.
  AutoDiffSystem<demos::AB> ab(demos::AB{});
  const CountingSystem system(ab);
  ASSERT_TRUE(system.cheap_jacobian_times());
  const AbHopfPoint h = ab_hopf_point(ab);
  const double x1 = h.x1, d = h.d;
  const Vector &u = h.u, &p = h.p;
  const CVector& q = h.q;
  Vector x(4);
  x << u, d, h.omega;
  HopfProblem refined(system, p, {0}, q, q, false);
  ASSERT_TRUE(refined.residual_is_cheap());
  SparseMatrix jac;
  refined.jacobian(x, jac);
  Vector at_x;
  refined.residual(x, at_x);
  const int linearised = system.jacobians;
  auto direct_residual = [&](const Vector& at) {
    HopfProblem direct(ab, p, {0}, q, q, false);
    Vector r;
    direct.residual(at, r);
    return r;
  };
  Vector near = x;
  near[0] *= 1.001;
  near[2] *= 1.002;
  near[3] *= 0.999;
  Vector r;
  refined.residual(near, r);
  EXPECT_EQ(system.jacobians, linearised);  // no F_u
  const Vector expected = direct_residual(near);
  const double change = (expected - at_x).lpNorm<Eigen::Infinity>();
  EXPECT_GT(change, 1e-6);
  EXPECT_LT((r - expected).lpNorm<Eigen::Infinity>(), 1e-3 * change);
  // Newton from there: to the closed-form point, one Jacobian (at the start).
  Vector y = near;
  const NewtonResult n = newton(refined, y, {.tolerance = 1e-12});
  ASSERT_TRUE(n.converged);
  EXPECT_EQ(n.jacobians, 1);
  EXPECT_EQ(system.jacobians, linearised + 1);
  EXPECT_NEAR(y[2], d, 1e-12 * d);
  EXPECT_NEAR(y[0], x1, 1e-12);
  // Far off (x1 = 0.97, where F_u's entries are some hundred times larger, and five times
  // the frequency): the refinement diverges from the factors at hand, and the residual is
  // the direct one.
  Vector far = x;
  far[0] = 0.97;
  far[3] *= 5.0;
  const int before = system.jacobians;
  refined.residual(far, r);
  EXPECT_EQ(system.jacobians, before + 1);
  const Vector expected_far = direct_residual(far);
  EXPECT_LT((r - expected_far).lpNorm<Eigen::Infinity>(), 1e-13 * (expected_far.lpNorm<Eigen::Infinity>() + 1.0));
}

TEST(AugmentedSystems, AHopfProblemLinearisedFromAnotherIsTheOneThatLinearisedItself) {
  // A Hopf curve's two directions start from one problem (CurveStart): each takes a copy
  // linearised at the start (HopfProblem::linearised_at) that evaluates no F_u of its own,
  // after the start has moved its borders (accept). Its Jacobian, null vectors and
  // refined residuals are those of a new problem with these borders that linearised the
  // point itself, to the bit.
  AutoDiffSystem<demos::AB> ab(demos::AB{});
  const CountingSystem system(ab);
  const AbHopfPoint h = ab_hopf_point(ab);
  const double b = h.b, d = h.d;
  const Vector &u = h.u, &p = h.p;
  const CVector& q = h.q;
  Vector x(5);
  x << u, d, b, h.omega;
  CVector off = q;
  off[0] += Complex(0.1, -0.2);  // borders that the start's accept moves
  HopfProblem start(system, p, {0, 1}, off.normalized(), q, false);
  SparseMatrix jac;
  start.jacobian(x, jac);
  start.accept(x);
  const auto [vs, ws] = start.null_vectors(x);
  const int before = system.jacobians;
  const std::unique_ptr<HopfProblem> copy = start.linearised_at(x);
  EXPECT_EQ(system.jacobians, before);  // F_u as the start evaluated it
  const auto [b1, c1] = start.borders();
  HopfProblem fresh(ab, p, {0, 1}, b1, c1, false);
  SparseMatrix jc, jf;
  copy->jacobian(x, jc);
  fresh.jacobian(x, jf);
  EXPECT_EQ(system.jacobians, before);  // kept from linearised_at
  EXPECT_TRUE(Matrix(jc) == Matrix(jf));
  EXPECT_TRUE(Matrix(jc) != Matrix(jac));  // the start's, with the borders before accept
  const auto [vc, wc] = copy->null_vectors(x);
  const auto [vf, wf] = fresh.null_vectors(x);
  EXPECT_EQ(vc, vf);
  EXPECT_EQ(wc, wf);
  EXPECT_LT((vc - vs).norm(), 1e-12 * vs.norm());  // the null space the start accepted
  Vector near = x;
  near[0] *= 1.001;
  near[2] *= 1.002;
  Vector rc, rf;
  copy->residual(near, rc);
  fresh.residual(near, rf);
  EXPECT_EQ(system.jacobians, before);  // refined from the factors at x
  EXPECT_EQ(rc, rf);
}

}  // namespace
}  // namespace shimmy::analyse
