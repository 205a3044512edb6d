// Newton's method and the pseudo-arclength stepper (continuation.h) on problems whose
// solutions are known in closed form: Newton's stopping rule on x^2 = 2, and the stepper's
// cubic predictor and landing on hyperplanes on the unit circle.
#include "analyse/continuation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace shimmy::analyse {
namespace {

/// x^2 - 2 = 0 (a point problem); with `cheap`, its residual is declared cheap and Newton
/// on it is simplified. Counts its residuals and Jacobians. With `noise`, its evaluations
/// carry round-off of +-noise, alternating (as an inexact residual's refinement leaves):
/// the updates cannot fall below about noise / J.
class SquareRoot final : public Problem {
 public:
  explicit SquareRoot(bool cheap_residual = false, double noise_size = 0.0)
      : cheap(cheap_residual), noise(noise_size) {}
  [[nodiscard]] int equations() const override { return 1; }
  [[nodiscard]] int unknowns() const override { return 1; }
  void residual(const Vector& x, Vector& r) override {
    ++residuals;
    sign = -sign;
    r = Vector::Constant(1, x[0] * x[0] - 2.0 + sign * noise);
  }
  void jacobian(const Vector& x, SparseMatrix& jac) override {
    ++jacobians;
    jac.resize(1, 1);
    jac.insert(0, 0) = 2.0 * x[0];
    jac.makeCompressed();
  }
  [[nodiscard]] bool sparse() const override { return false; }
  [[nodiscard]] bool residual_is_cheap() const override { return cheap; }
  bool cheap;
  double noise, sign = 1.0;
  int residuals = 0, jacobians = 0;
};

/// x^2 - 2 = 0, y^2 - 3 = 0 with a cheap residual: Newton on it is simplified.
class TwoRoots final : public Problem {
 public:
  [[nodiscard]] int equations() const override { return 2; }
  [[nodiscard]] int unknowns() const override { return 2; }
  void residual(const Vector& x, Vector& r) override {
    r.resize(2);
    r << x[0] * x[0] - 2.0, x[1] * x[1] - 3.0;
  }
  void jacobian(const Vector& x, SparseMatrix& jac) override {
    ++jacobians;
    jac.resize(2, 2);
    jac.insert(0, 0) = 2.0 * x[0];
    jac.insert(1, 1) = 2.0 * x[1];
    jac.makeCompressed();
  }
  [[nodiscard]] bool sparse() const override { return false; }
  [[nodiscard]] bool residual_is_cheap() const override { return true; }
  int jacobians = 0;
};

/// x^2 + y^2 - 1 = 0 (a curve problem): the unit circle, arclength = angle.
class UnitCircle final : public Problem {
 public:
  [[nodiscard]] int equations() const override { return 1; }
  [[nodiscard]] int unknowns() const override { return 2; }
  void residual(const Vector& x, Vector& r) override { r = Vector::Constant(1, x.squaredNorm() - 1.0); }
  void jacobian(const Vector& x, SparseMatrix& jac) override {
    jacobians_at.push_back(x);
    jac.resize(1, 2);
    jac.insert(0, 0) = 2.0 * x[0];
    jac.insert(0, 1) = 2.0 * x[1];
    jac.makeCompressed();
  }
  /// With `honour`, the Jacobian extrapolated along the last step: J is linear in x, so it
  /// is the Jacobian at the linearly extrapolated point. Without, Problem's default.
  void jacobian_ahead(const Vector& x, const Vector& previous, double ahead, SparseMatrix& jac) override {
    asked.push_back({x, previous, ahead});
    jacobian(honour ? Vector(x + ahead * (x - previous)) : x, jac);
  }
  [[nodiscard]] bool sparse() const override { return false; }
  [[nodiscard]] bool residual_is_cheap() const override { return cheap; }
  bool cheap = false;
  bool honour = false;
  std::vector<Vector> jacobians_at;  // where the Jacobian was asked for
  struct Asked {
    Vector x, previous;
    double ahead;
  };
  std::vector<Asked> asked;  // where the Jacobian ahead was asked for
};

/// Steps along the unit circle from (1, 0): of 0.2 with max_turn 0.5 unless told otherwise.
struct CircleSteps {
  static ContinuationOptions options(double initial_step = 0.2, double max_step = 0.2, double max_turn = 0.5) {
    ContinuationOptions o;
    o.initial_step = initial_step;
    o.max_step = max_step;
    o.max_turn = max_turn;
    return o;
  }
  explicit CircleSteps(const ContinuationOptions& o = options()) : cont(circle, o, 1) {}
  CurvePoint start() {
    Vector x0(2);
    x0 << 1.0, 0.0;
    return cont.start(x0);
  }
  UnitCircle circle;
  Continuation cont;
};

TEST(Newton, StopsWhenTheSimplifiedCorrectionIsBelowTheTolerance) {
  // From 1.6 the scaled updates |dx| / (|x| + 1) are 7.2e-2, 4.4e-3, 1.7e-5 and then
  // 2.4e-10. After the third, the simplified correction -J(x_2)^-1 r(x_3) estimates the
  // fourth at 2.4e-10, under the tolerance 1e-8: the fourth iteration, which would only
  // confirm it, is not taken, although the third update itself is far above the tolerance.
  SquareRoot problem;
  Vector x = Vector::Constant(1, 1.6);
  const NewtonResult r = newton(problem, x, {.tolerance = 1e-8});
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(problem.residuals, 4);  // the start and one per iteration
  EXPECT_LT(std::abs(x[0] - std::sqrt(2.0)) / (std::sqrt(2.0) + 1.0), 1e-8);
  ASSERT_EQ(r.update_norms.size(), 3u);
  EXPECT_GT(r.update_norms.back(), 1e-6);
  // With a tolerance the predicted update does not meet, Newton goes on.
  SquareRoot strict;
  Vector y = Vector::Constant(1, 1.6);
  const NewtonResult s = newton(strict, y, {.tolerance = 1e-13});
  ASSERT_TRUE(s.converged);
  EXPECT_EQ(s.iterations, 4);
  EXPECT_LT(std::abs(y[0] - std::sqrt(2.0)), 1e-15);
}

TEST(Newton, TheSimplifiedMethodKeepsOneJacobianWhileItContractsAndIsAsAccurate) {
  // From 1.6 the chord iteration with J(1.6) = 3.2 contracts by |1 - 2 sqrt 2 / 3.2| = 0.12
  // per step: one Jacobian, and it goes on to a hundredth of the tolerance (its error is of
  // the order of its last update, not of the update's square).
  SquareRoot near(true);
  Vector x = Vector::Constant(1, 1.6);
  const NewtonResult r = newton(near, x, {.tolerance = 1e-8});
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.jacobians, 1);
  EXPECT_EQ(near.jacobians, 1);
  EXPECT_GT(r.iterations, 3);
  EXPECT_LT(std::abs(x[0] - std::sqrt(2.0)) / (std::sqrt(2.0) + 1.0), 1e-10);
  for (std::size_t k = 1; k < r.update_norms.size(); ++k)
    EXPECT_LT(r.update_norms[k], 0.5 * r.update_norms[k - 1]) << "iteration " << k;
  // From 40 the first Jacobian is far from the root's: the chord steps contract too slowly
  // and the factors are refreshed; it still converges, with fewer Jacobians than iterations.
  SquareRoot far(true);
  Vector y = Vector::Constant(1, 40.0);
  const NewtonResult s = newton(far, y, {.tolerance = 1e-8});
  ASSERT_TRUE(s.converged);
  EXPECT_GT(s.jacobians, 1);
  EXPECT_LT(s.jacobians, s.iterations);
  EXPECT_LT(std::abs(y[0] - std::sqrt(2.0)) / (std::sqrt(2.0) + 1.0), 1e-10);
  // The Jacobians are what max_iterations bounds.
  SquareRoot capped(true);
  Vector z = Vector::Constant(1, 40.0);
  const NewtonResult t = newton(capped, z, {.max_iterations = 2, .tolerance = 1e-8});
  EXPECT_FALSE(t.converged);
  EXPECT_LE(capped.jacobians, 2);
}

TEST(Newton, TheSimplifiedMethodStopsAtTheResidualsRoundOffAboveTheTolerance) {
  // Residual round-off of 1e-14 (a scaled residual of 1.5e-15, its terms being about 6.8)
  // holds the updates at about 1.4e-15, above the tolerance 1e-15 asked for: once they stall
  // there, within twice the tolerance, with the residual at its round-off, fresh Jacobians
  // would only confirm it (the Hopf locations of the nose gear had taken two more for that).
  // One Jacobian, and the root to the round-off's size.
  SquareRoot problem(true, 1e-14);
  Vector x = Vector::Constant(1, 1.5);
  const NewtonResult r = newton(problem, x, {.tolerance = 1e-15});
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.jacobians, 1);
  EXPECT_EQ(problem.jacobians, 1);
  EXPECT_LT(std::abs(x[0] - std::sqrt(2.0)), 1e-13);
  // Round-off two hundred times larger: no longer the residual's own round-off (a scaled
  // residual of 3.4e-13), so the simplified method does not stop there; Newton then stops
  // where a fresh Jacobian's step no longer contracts, at the noise's size.
  SquareRoot coarse(true, 2.3e-12);
  Vector y = Vector::Constant(1, 1.5);
  const NewtonResult s = newton(coarse, y, {.tolerance = 1e-15});
  EXPECT_GT(coarse.jacobians, 1);
  ASSERT_TRUE(s.converged);
  EXPECT_LT(std::abs(y[0] - std::sqrt(2.0)), 1e-11);
}

TEST(Newton, BroydensUpdatesOfTheKeptFactorsContractSuperlinearly) {
  // From (1, 1) the chord step with J(1, 1) = 2 I contracts y by |1 - sqrt 3| = 0.73 per
  // iteration, too slowly to keep (the factors would be refreshed). Broyden's updates
  // learn the Jacobian from the steps: one Jacobian, and the updates fall faster and faster.
  TwoRoots problem;
  Vector x = Vector::Constant(2, 1.0);
  const NewtonResult r = newton(problem, x, {.tolerance = 1e-10});
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.jacobians, 1);
  EXPECT_EQ(problem.jacobians, 1);
  EXPECT_LT(std::abs(x[0] - std::sqrt(2.0)), 1e-12);
  EXPECT_LT(std::abs(x[1] - std::sqrt(3.0)), 1e-12);
  const std::vector<double>& e = r.update_norms;
  ASSERT_GE(e.size(), 4u);
  const std::size_t last = e.size() - 1;
  EXPECT_LT(e[last] / e[last - 1], 0.1);
  EXPECT_LT(e[last] / e[last - 1], e[last - 2] / e[last - 3]);
}

TEST(Continuation, SimplifiedCorrectorsUseTheJacobianOfThePointSteppedFrom) {
  // On the circle with a cheap residual, each step's corrector factors the Jacobian at the
  // point it steps from, and the new tangent is taken at the corrected point itself: the
  // turn between two points is then the angle between them to round-off (the full
  // Newton's tangent, from its last iterate but one, is 4e-9 off: see below).
  CircleSteps steps;
  steps.circle.cheap = true;
  Continuation& cont = steps.cont;
  CurvePoint a = steps.start();
  steps.circle.jacobians_at.clear();
  auto b = cont.step(a);
  ASSERT_TRUE(b);
  EXPECT_TRUE(b->simplified);
  EXPECT_EQ(b->jacobians, 1);
  EXPECT_NEAR(b->x.norm(), 1.0, 1e-12);
  ASSERT_EQ(steps.circle.jacobians_at.size(), 2u);  // the corrector's, then the tangent's
  EXPECT_EQ(steps.circle.jacobians_at[0], a.x);
  EXPECT_EQ(steps.circle.jacobians_at[1], b->x);
  const double angle = std::atan2(b->x[1], b->x[0]) - std::atan2(a.x[1], a.x[0]);
  EXPECT_NEAR(cont.turn(a, *b), std::abs(angle), 1e-12);
}

TEST(Continuation, ASimplifiedCorrectorTakesItsKeptJacobianAheadAlongTheLastStep) {
  // The first step has no step behind it: the plain Jacobian. The second asks for the
  // Jacobian at b extrapolated from a by the step it is about to take (its effect on the
  // nose gear's curves, a sixth fewer Broyden iterations, is measured in
  // docs/performance.md), and lands on the curve either way.
  auto run = [](bool honour, UnitCircle& circle) {
    circle.cheap = true;
    circle.honour = honour;
    ContinuationOptions o;
    o.initial_step = o.max_step = 0.6;  // long steps: the kept Jacobian far from the point
    o.max_turn = 1.0;
    Continuation cont(circle, o, 1);
    Vector x0(2);
    x0 << 1.0, 0.0;
    const CurvePoint a = cont.start(x0);
    const auto b = cont.step(a);
    EXPECT_TRUE(b && circle.asked.empty());
    const auto c = cont.step(*b);
    EXPECT_TRUE(c);
    EXPECT_NEAR(c->x.norm(), 1.0, 1e-12);
    if (circle.asked.size() == 1) {
      EXPECT_EQ(circle.asked[0].x, b->x);
      EXPECT_EQ(circle.asked[0].previous, a.x);
      EXPECT_NEAR(circle.asked[0].ahead, 0.6 / (b->x - a.x).norm(), 1e-12);  // s over the step behind
    } else {
      ADD_FAILURE() << circle.asked.size() << " extrapolated Jacobians asked for";
    }
  };
  UnitCircle ahead, plain;
  run(true, ahead);
  run(false, plain);
}

TEST(Continuation, TurnAnglesOnTheCircleAreTheArclength) {
  // On the unit circle the tangent turns by exactly the arclength: turn() between two
  // corrected points is the angle between them, and predicted_turn() from the cubic's
  // tangent is the arclength ahead to its error (0 at the start, where there is no cubic).
  CircleSteps steps;
  Continuation& cont = steps.cont;
  CurvePoint a = steps.start();
  EXPECT_EQ(cont.predicted_turn(a, 0.3), 0.0);
  auto b = cont.step(a);
  ASSERT_TRUE(b);
  const double angle = std::atan2(b->x[1], b->x[0]) - std::atan2(a.x[1], a.x[0]);
  // (The tangents come from the corrector's factors at its last iterate but one: 4e-9 off.)
  EXPECT_NEAR(cont.turn(a, *b), std::abs(angle), 1e-7);
  for (double s : {0.05, 0.1, 0.2}) EXPECT_NEAR(cont.predicted_turn(*b, s), s, 0.05 * s) << s;
}

TEST(Continuation, StepsOnTheCircleGrowToTheArclengthThatTurnsSevenTenthsOfMaxTurn) {
  // On the unit circle a step turns by its arclength: from a short first step the steps
  // grow (by half at most) towards 0.7 of max_turn and stay there, none turning more than
  // max_turn; from a first step too long (its corrector fails, then the halved step turns
  // too much), shortened and grown back to the same.
  for (const double first : {0.05, 1.0}) {
    SCOPED_TRACE(first);
    const ContinuationOptions o = CircleSteps::options(first, 2.0, 0.5);
    CircleSteps steps(o);
    Continuation& cont = steps.cont;
    CurvePoint a = steps.start();
    double previous = 0.0;
    for (int k = 0; k < 12; ++k) {
      auto b = cont.step(a);
      ASSERT_TRUE(b);
      EXPECT_LE(cont.turn(a, *b), o.max_turn + 1e-12) << k;
      if (k > 0 && first < 0.1) {
        EXPECT_LE(b->step, 1.5 * previous + 1e-12) << k;
      }
      previous = b->step;
      a = std::move(*b);
    }
    EXPECT_NEAR(previous, 0.7 * o.max_turn, 0.02 * o.max_turn);
  }
}

TEST(Continuation, AStepThatTurnsTooMuchIsShortenedInProportionBeforeAndAfterItsCorrection) {
  // On the unit circle (turn = arclength), max_turn 0.1.
  // After its correction: a first step of 0.4 (no cubic yet) turns 0.41, and the step that
  // follows aims at 0.07 of turn: 0.4 * 0.07 / 0.41 = 0.068, where halving takes 0.4, 0.2,
  // 0.1 and 0.05 (three rejected corrections).
  // Before it: from a point with a cubic, a step of 1.5 times the settled one is predicted
  // to turn 0.105 and is shortened to 0.07 before any correction, where a correction would
  // reject it and halve it to 0.0525.
  const ContinuationOptions o = CircleSteps::options(0.4, 1.0, 0.1);
  CircleSteps steps(o);
  Continuation& cont = steps.cont;
  const UnitCircle& circle = steps.circle;
  CurvePoint a = steps.start();
  auto b = cont.step(a);
  ASSERT_TRUE(b);
  EXPECT_GT(b->step, 0.065);
  EXPECT_LE(cont.turn(a, *b), o.max_turn);
  for (int k = 0; k < 8; ++k) {
    auto c = cont.step(*b);
    ASSERT_TRUE(c);
    b = std::move(c);
  }
  const double settled = cont.current_step();
  EXPECT_NEAR(settled, 0.07, 0.002);
  CurvePoint fast = *b;
  fast.newton_iterations = 0;  // as a point reached at once: the step grows by half
  cont.adapt_step(*b, fast, settled);
  ASSERT_NEAR(cont.current_step(), 1.5 * settled, 1e-12);
  const std::size_t jacobians = circle.jacobians_at.size();
  auto c = cont.step(*b);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->step, settled, 0.05 * settled);  // shortened, not halved after a correction
  EXPECT_LE(cont.turn(*b, *c), o.max_turn);
  EXPECT_LE(circle.jacobians_at.size() - jacobians, 3u);  // one correction
}

TEST(Continuation, CubicPredictorFollowsTheCircleToFourthOrder) {
  CircleSteps steps;
  Continuation& cont = steps.cont;
  CurvePoint a = steps.start();
  EXPECT_EQ(a.c2.size(), 0);  // no previous point: first order
  for (int k = 0; k < 10; ++k) {
    auto b = cont.step(a);
    ASSERT_TRUE(b);
    EXPECT_NEAR(b->x.norm(), 1.0, 1e-10);
    // The Hermite cubic's second derivative at its end, 2 c2, against d^2x/ds^2 = -x on
    // the unit circle (3.3e-3 off for h = 0.2).
    ASSERT_EQ(b->c2.size(), 2);
    EXPECT_LT((2.0 * b->c2 + b->x).norm(), 0.25 * b->step * b->step);
    a = std::move(*b);
  }
  // The predictor's distance from the circle one step on: h^2/2 along the tangent alone,
  // 2.6e-4 along the cubic (h = 0.2: 2e-2 against h^4/4 = 4e-4).
  const double h = 0.2;
  const double first = std::abs((a.x + h * a.tangent).norm() - 1.0);
  const double cubic = std::abs(cont.predict(a, h).norm() - 1.0);
  EXPECT_NEAR(first, h * h / 2, 1e-3);
  EXPECT_LT(cubic, h * h * h * h / 4);
  EXPECT_LT(cubic, first / 50);
}

TEST(Continuation, PointWhereLandsOnTheHyperplaneWithTheCurvesTangent) {
  UnitCircle circle;
  ContinuationOptions o;
  o.initial_step = o.max_step = 0.1;
  Continuation cont(circle, o, 1);
  Vector x0(2);
  x0 << 1.0, 0.0;
  const CurvePoint a = cont.start(x0);
  const auto at = cont.point_where(a, 1, 0.3);  // y = 0.3: x = sqrt(0.91)
  ASSERT_TRUE(at);
  EXPECT_EQ(at->x[1], 0.3);
  EXPECT_NEAR(at->x[0], std::sqrt(0.91), 1e-12);
  // The tangent from the corrector's factors: (-y, x), unit, oriented along a's.
  ASSERT_EQ(at->tangent.size(), 2);
  EXPECT_NEAR(at->tangent[0], -0.3, 1e-5);
  EXPECT_NEAR(at->tangent[1], std::sqrt(0.91), 1e-5);
  EXPECT_NEAR(at->step, std::hypot(1.0 - std::sqrt(0.91), 0.3), 1e-12);
}

}  // namespace
}  // namespace shimmy::analyse
