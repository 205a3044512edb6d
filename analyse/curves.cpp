// Two-parameter curves of Hopf points and folds, with Bogdanov-Takens detection on Hopf
// curves, exact points at requested second-parameter values, and their reach estimate.
#include "analyse/bifurcation.h"

#include "analyse/augmented.h"
#include "analyse/detection.h"
#include "io/error.h"

#include <algorithm>
#include <memory>

namespace shimmy::analyse {

using namespace detail;

namespace {

/// Bogdanov-Takens near a Hopf-curve point whose frequency is going to zero: follow the
/// fold curve through (u, p) a short way in both directions and locate w^T B v = 0.
std::optional<SpecialPoint> bogdanov_takens_near(const System& system, HopfProblem& hopf, const CurvePoint& near,
                                                 int first, int second, double h, const CurveOptions& options) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, options.eigen);
  const Vector p = hopf.parameters(near.x);
  const auto [v, w] = hopf.null_vectors(near.x);
  const Vector c = v.real().norm() > v.imag().norm() ? Vector(v.real().normalized()) : Vector(v.imag().normalized());
  const Vector b = w.real().norm() > w.imag().norm() ? Vector(w.real().normalized()) : Vector(w.imag().normalized());
  FoldProblem fold(system, p, {first, second}, b, c, sparse);
  Vector x(n + 2);
  x << near.x.head(n), p[first], p[second];
  auto psi = [&](const CurvePoint& q) {
    auto [vg, wh] = fold.null_vectors(q.x);
    const Vector vv = vg.head(n).normalized(), ww = wh.head(n).normalized();
    return ww.dot(system.mass(q.x.head(n), fold.parameters(q.x)) * vv);
  };
  ContinuationOptions co = options.continuation;
  co.initial_step = co.max_step = std::max(h, 1e-6);
  co.parameter_min = -INFINITY;
  co.parameter_max = INFINITY;
  for (int direction : {+1, -1}) {
    co.direction = direction;
    Continuation cont(fold, co, n);
    CurvePoint a;
    try {
      a = cont.start(x);
    } catch (const NumericalError&) {
      return std::nullopt;
    }
    double fa = psi(a);
    for (int k = 0; k < 8; ++k) {
      auto bnext = cont.step(a);
      if (!bnext) break;
      const double fb = psi(*bnext);
      if (fa * fb <= 0) {
        const auto at = locate_zero(cont, a, fa, fb, bnext->step, psi, options.locate.tolerance).at;
        if (!at) return std::nullopt;
        SpecialPoint sp;
        sp.type = PointType::bogdanov_takens;
        sp.u = at->x.head(n);
        sp.p = fold.parameters(at->x);
        sp.omega = 0.0;
        sp.located = true;
        sp.note = "located on the fold curve through the end of the Hopf curve (w^T B v = 0)";
        return sp;
      }
      a = std::move(*bnext);
      fa = fb;
    }
  }
  return std::nullopt;
}

/// The continuation options of a curve through x: each parameter weighs by its requested
/// range, so that a step moves a fraction of the ranges whatever their units (V in m/s
/// beside Fz in N), and the states together by their root-mean-square relative change
/// (otherwise a gear's 50 constraint forces, all scaling with the load, would make the
/// arclength sqrt(50) times the parameters' and the steps that much shorter in (V, Fz)).
ContinuationOptions curve_continuation(const Vector& x, int n, const CurveOptions& options, bool hopf) {
  auto range_of = [](double lo, double hi, double at) {
    return std::isfinite(lo) && std::isfinite(hi) && hi > lo ? hi - lo : std::max(std::abs(at), 1.0);
  };
  std::vector<double> fixed = {range_of(options.continuation.parameter_min, options.continuation.parameter_max, x[n]),
                               range_of(options.second_min, options.second_max, x[n + 1])};
  if (hopf) fixed.push_back(std::max(std::abs(x[x.size() - 1]), 1.0));
  ContinuationOptions steps = with_scale(options.continuation, x, fixed);
  if (options.continuation.scale.size() != x.size()) steps.scale.head(n) *= std::sqrt(double(n));
  return steps;
}

/// The two-parameter Hopf problem through a located Hopf point, with its borders from the
/// point's null vectors, and its unknowns (u, p_first, p_second, w).
std::pair<std::unique_ptr<HopfProblem>, Vector> hopf_curve_problem(const System& system, const SpecialPoint& hopf,
                                                                   int first, int second, bool sparse) {
  if (hopf.type != PointType::hopf || !hopf.located)
    throw input_error("Hopf curve: the starting point is not a located Hopf point");
  const int n = system.dimension();
  // The null vectors: as the location left them, else from the one-parameter system there.
  CVector v = hopf.mode, w = hopf.adjoint_mode;
  if (v.size() != n || w.size() != n) {
    HopfProblem start(system, hopf.p, {first}, hopf.mode, hopf.mode, sparse);
    Vector x1(n + 2);
    x1 << hopf.u, hopf.p[first], hopf.omega;
    std::tie(v, w) = start.null_vectors(x1);
  }
  auto hp = std::make_unique<HopfProblem>(system, hopf.p, std::vector<int>{first, second}, w.normalized(),
                                          v.normalized(), sparse);
  Vector x(n + 3);
  x << hopf.u, hopf.p[first], hopf.p[second], hopf.omega;
  return {std::move(hp), std::move(x)};
}

/// The two-parameter fold problem through a located fold, and its unknowns (u, p_first, p_second).
std::pair<std::unique_ptr<FoldProblem>, Vector> fold_curve_problem(const System& system, const SpecialPoint& fold,
                                                                   int first, int second, bool sparse) {
  if (fold.type != PointType::fold || !fold.located)
    throw input_error("fold curve: the starting point is not a located fold");
  const int n = system.dimension();
  const Vector v = fold.mode.real().normalized();
  auto fp = std::make_unique<FoldProblem>(system, fold.p, std::vector<int>{first, second}, v, v, sparse);
  Vector x(n + 2);
  x << fold.u, fold.p[first], fold.p[second];
  fp->accept(x);
  return {std::move(fp), std::move(x)};
}

/// The nearest hyperplane the next step would cross, predicted along the tangent of
/// `from`: a requested value of the second parameter (component n + 1) or a bound of
/// either parameter (components n and n + 1). "The next step" reaches up to 1.5 times the
/// stepper's current step (the most it grows after a fast step) and never past its
/// largest: a step that would end just short of a hyperplane is stretched onto it instead
/// of leaving a remnant step of a few percent for the point after.
struct Target {
  int component;
  double value;
  bool bound;
  double arclength;  // to the hyperplane, along the tangent
};
constexpr double k_target_reach = 1.5;
std::optional<Target> target_ahead(const Continuation& cont, const CurvePoint& from, int n,
                                   const CurveOptions& options) {
  std::optional<Target> best;
  double nearest = INFINITY;
  const double h = cont.current_step();
  const double reach = std::max(1.0, std::min(k_target_reach, cont.options().max_step / h));
  auto consider = [&](int c, double value, bool bound) {
    if (!std::isfinite(value)) return;
    const double ahead = h * from.tangent[c];
    const double fraction = (value - from.x[c]) / ahead;
    if (fraction > 0.0 && fraction < reach && fraction < nearest) {
      nearest = fraction;
      best = Target{c, value, bound, fraction * h};
    }
  };
  consider(n, options.continuation.parameter_min, true);
  consider(n, options.continuation.parameter_max, true);
  consider(n + 1, options.second_min, true);
  consider(n + 1, options.second_max, true);
  for (double v : options.second_values) consider(n + 1, v, false);
  return best;
}

/// The tests along a curve: w, l1 and the sign of det F_u on Hopf curves (zero-Hopf and
/// Bautin points), w^T B v on fold curves (Bogdanov-Takens).
struct Tests {
  double omega = 0.0, l1 = NAN;
  int det_sign = 0;
  double bt = 0.0;  // fold curves: w^T B v
};
template <typename ProblemT>
Tests curve_tests(const System& system, ProblemT& problem, const Vector& x, bool sparse, double known_l1 = NAN) {
  Tests t;
  const int n = system.dimension();
  const Vector u = x.head(n), p = problem.parameters(x);
  if constexpr (std::is_same_v<ProblemT, HopfProblem>) {
    t.omega = problem.omega(x);
    // F_u as the Hopf system evaluated it; one factorisation gives both the sign of
    // det F_u (zero-Hopf) and l1.
    LuSolver<double> lu;
    const bool regular = lu.factor(problem.linearisation(x).first, sparse);
    t.det_sign = lu.sign_log_determinant().first;
    if (std::isfinite(known_l1)) {
      t.l1 = known_l1;
    } else {
      try {
        if (!regular) throw Singular("Lyapunov coefficient: F_u is singular at the Hopf point", "F_u");
        t.l1 = hopf_lyapunov(system, problem, x, lu, sparse);
      } catch (const NumericalError&) {
        t.l1 = NAN;
      }
    }
  } else {
    auto [vg, wh] = problem.null_vectors(x);
    const Vector v = vg.head(n).normalized(), w = wh.head(n).normalized();
    t.bt = w.dot(system.mass(u, p) * v);
  }
  return t;
}

/// A curve from its start (curve_start) on `problem`, built from the start's borders.
template <typename ProblemT>
Branch run_curve(const System& system, ProblemT& problem, const CurveStart& start, const CurveOptions& options,
                 const char* kind) {
  constexpr bool hopf = std::is_same_v<ProblemT, HopfProblem>;
  const auto t0 = Clock::now();
  const int n = system.dimension();
  const bool sparse = use_sparse(system, options.eigen);
  const int first = start.first, second = start.second;
  Branch br;
  br.kind = kind;
  br.parameter_names = system.parameter_names();
  br.free_parameters = {first, second};
  Continuation cont(problem, curve_continuation(start.x, n, options, hopf), n);
  auto tests_at = [&](const CurvePoint& c) { return curve_tests(system, problem, c.x, sparse); };
  auto record = [&](const CurvePoint& c, const Tests& t) {
    br.u.push_back(c.x.head(n));
    br.p.push_back(problem.parameters(c.x));
    if (hopf) {
      br.omega.push_back(std::abs(t.omega));
      br.l1.push_back(t.l1);
    }
    br.step.push_back(c.step);
    br.newton_iterations.push_back(c.newton_iterations);
    br.unstable.push_back(-1);
  };
  auto special = [&](PointType type, const CurvePoint& c, const std::string& note) {
    const Vector pc = problem.parameters(c.x);
    if (pc[first] < options.continuation.parameter_min || pc[first] > options.continuation.parameter_max ||
        pc[second] < options.second_min || pc[second] > options.second_max)
      return;  // found in the step that left the range
    SpecialPoint sp;
    sp.type = type;
    sp.index = static_cast<int>(br.u.size()) - 1;
    sp.u = c.x.head(n);
    sp.p = problem.parameters(c.x);
    sp.located = true;
    sp.note = note;
    if constexpr (hopf) {
      sp.omega = std::abs(problem.omega(c.x));
      sp.l1 = tests_at(c).l1;
    }
    br.special.push_back(std::move(sp));
  };
  // A search's result between the points `from` and `to`: the located point, or where the
  // search could not locate it, the point detected with its bracket in the first parameter
  // (a value near it is not its place).
  auto special_found = [&](PointType type, const detail::Found& found, const CurvePoint& from, const CurvePoint& to,
                           const std::string& note) {
    if (found.at) {
      special(type, *found.at, note);
      return;
    }
    const CurvePoint& lo = found.before ? *found.before : from;
    const CurvePoint& hi = found.after ? *found.after : to;
    const std::size_t before = br.special.size();
    special(type, lo, note);
    if (br.special.size() == before) return;  // outside the range
    SpecialPoint& sp = br.special.back();
    sp.located = false;
    const double a = problem.parameters(lo.x)[first], b = problem.parameters(hi.x)[first];
    sp.bracket_lo = std::min(a, b);
    sp.bracket_hi = std::max(a, b);
    sp.note = note + "; detected, not located (the search did not converge near it)";
  };
  CurvePoint first_point;
  first_point.x = start.x;
  first_point.tangent = start.tangent;
  first_point.newton_iterations = start.newton_iterations;
  CurvePoint current = cont.start_at(std::move(first_point));
  // The problem as a start of its own would leave it: linearised at the point, with the
  // Jacobian the first corrector takes (and the factors its residuals refine with).
  {
    SparseMatrix jac;
    problem.jacobian(current.x, jac);
  }
  Tests tc;
  tc.omega = start.omega;
  tc.l1 = start.l1;
  tc.det_sign = start.det_sign;
  tc.bt = start.bt;
  record(current, tc);
  bool stop = false;
  while (!stop) {
    if (static_cast<int>(br.u.size()) >= options.continuation.max_points) {
      br.stop_reason = StopReason::maximum_points;
      break;
    }
    // A step that would pass a requested value of the second parameter or a bound lands
    // on it instead: one corrector on that hyperplane, where a step and then a located
    // point take two. Not where the curve bends more than a step may turn (by the cubic
    // predictor's tangent, then by the landed point's): there the steps follow it.
    std::optional<CurvePoint> next;
    bool leaving = false;
    const double max_turn = cont.options().max_turn;
    if (auto target = target_ahead(cont, current, n, options);
        target && cont.predicted_turn(current, target->arclength) <= max_turn) {
      auto at = cont.point_where(current, target->component, target->value);
      // (point_where's step is the landed point's distance from `current`.)
      if (at && at->step <= 1.5 * k_target_reach * cont.current_step() && cont.turn(current, *at) <= max_turn) {
        problem.accept(at->x);
        cont.adapt_step(current, *at, at->step);
        next = std::move(at);
        leaving = target->bound;
      }
    }
    if (!next) next = cont.step(current);
    if (!next) {
      br.stop_reason = StopReason::step_below_minimum;
      break;
    }
    // Land exactly on the bound the step crossed.
    if (!leaving) {
      const Vector pn = problem.parameters(next->x);
      struct Bound {
        int component;
        double value;
      };
      std::optional<Bound> crossed;
      if (pn[first] > options.continuation.parameter_max)
        crossed = Bound{n, options.continuation.parameter_max};
      else if (pn[first] < options.continuation.parameter_min)
        crossed = Bound{n, options.continuation.parameter_min};
      else if (pn[second] > options.second_max)
        crossed = Bound{n + 1, options.second_max};
      else if (pn[second] < options.second_min)
        crossed = Bound{n + 1, options.second_min};
      if (crossed) {
        leaving = true;
        auto at = land_on_bound(cont, current, *next, crossed->component, crossed->value);
        if (at) {
          next = std::move(at);
        } else if (std::abs(current.x[crossed->component] - crossed->value) <=
                   1e-12 * (1.0 + std::abs(crossed->value))) {
          // On the bound already: the curve ends there (the point beyond had been recorded).
          br.stop_reason = StopReason::parameter_bound;
          break;
        }
      }
    }
    Tests tn = tests_at(*next);
    const double h = next->step;
    const double tol = options.locate.tolerance;
    if (options.detect) {
      if constexpr (hopf) {
        // Approaching Bogdanov-Takens the frequency goes to zero. There the Hopf system has
        // a branch point (it meets the w = 0 solutions of the fold curve), so the curve
        // may cross to w < 0 or land on w = 0: either way, locate BT on the fold curve
        // through the last Hopf point, where w^T B v changes sign smoothly.
        if (tc.omega * tn.omega < 0 || std::abs(tn.omega) < 1e-6 * std::abs(tc.omega)) {
          stop = true;
          br.stop_reason = StopReason::bogdanov_takens;
          if (auto bt = bogdanov_takens_near(system, problem, current, first, second, h, options)) {
            bt->index = static_cast<int>(br.u.size()) - 1;
            br.special.push_back(std::move(*bt));
          } else {
            br.stop_reason = StopReason::bogdanov_takens_unlocated;
          }
          break;
        }
        if (!stop && std::isfinite(tc.l1) && std::isfinite(tn.l1) && tc.l1 * tn.l1 < 0) {
          const auto found = locate_zero(
              cont, current, tc.l1, tn.l1, h, [&](const CurvePoint& c) { return tests_at(c).l1; }, tol);
          special_found(PointType::bautin, found, current, *next, "the first Lyapunov coefficient vanishes");
        }
        if (!stop && tc.det_sign != tn.det_sign && tc.det_sign != 0 && tn.det_sign != 0) {
          // A real eigenvalue crosses zero while the pair stays on the axis; bisect on the sign.
          const auto found = bisect_sign(
              cont, current, h, tc.det_sign,
              [&](const CurvePoint& q) {
                return jacobian_det_sign(system, q.x.head(n), problem.parameters(q.x), sparse);
              },
              tol);
          special_found(PointType::zero_hopf, found, current, *next,
                        "a real eigenvalue crosses zero on the Hopf curve");
        }
      } else {
        if (tc.bt * tn.bt < 0) {
          const auto found = locate_zero(
              cont, current, tc.bt, tn.bt, h, [&](const CurvePoint& c) { return tests_at(c).bt; }, tol);
          special_found(PointType::bogdanov_takens, found, current, *next, "w^T B v vanishes on the fold curve");
        }
      }
    }
    if (stop) break;
    const Vector pn = problem.parameters(next->x);
    // Requested values of the second parameter passed in this step, nearest first.
    if (!options.second_values.empty()) {
      const double a = problem.parameters(current.x)[second], b = pn[second];
      std::vector<double> passed;
      for (double v : options.second_values)
        if ((v - a) * (v - b) < 0) passed.push_back(v);
      std::sort(passed.begin(), passed.end(), [a](double l, double r) { return std::abs(l - a) < std::abs(r - a); });
      for (double v : passed) {
        auto at = cont.point_where(current, n + 1, v, /*tangent=*/false);
        if (at && cont.distance(at->x, current.x) <= 1.5 * h) {
          record(*at, tests_at(*at));
        } else {
          ++br.unlocated_requests;
        }
      }
    }
    record(*next, tn);
    if (options.progress) options.progress(static_cast<int>(br.u.size()) - 1, pn[first], pn[second]);
    if (options.after_point) options.after_point();
    if (leaving) {
      br.stop_reason = StopReason::parameter_bound;
      break;
    }
    current = std::move(*next);
    tc = tn;
  }
  br.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return br;
}

}  // namespace

void CurveOptions::validate() const {
  continuation.validate();
  locate.validate();
  detail::require_option(!std::isnan(second_min) && !std::isnan(second_max) && second_min <= second_max, "curve",
                         "second_min", second_min, "a number at most second_max");
  for (double v : second_values) detail::require_option(std::isfinite(v), "curve", "second_values", v, "finite values");
}

CurveStart curve_start(const System& system, const SpecialPoint& point, int first, int second,
                       const CurveOptions& options) {
  options.validate();
  const int n = system.dimension();
  const bool sparse = use_sparse(system, options.eigen);
  CurveStart s;
  s.type = point.type;
  s.first = first;
  s.second = second;
  auto begin = [&](auto& problem, Vector x, bool hopf, double known_l1) {
    CurveOptions plus = options;
    plus.continuation.direction = +1;
    Continuation cont(problem, curve_continuation(x, n, plus, hopf), n);
    const Vector located = x;
    const CurvePoint c = cont.start(std::move(x));
    s.x = c.x;
    s.tangent = c.tangent;
    s.newton_iterations = c.newton_iterations;
    s.parameters = problem.parameters(c.x);
    const auto [b, cc] = problem.borders();
    s.b = b.template cast<Complex>();
    s.c = cc.template cast<Complex>();
    // The located point's l1 where the start left it in place (the same point).
    const Tests t =
        curve_tests(system, problem, c.x, sparse, c.x == located ? known_l1 : std::numeric_limits<double>::quiet_NaN());
    s.omega = t.omega;
    s.l1 = t.l1;
    s.det_sign = t.det_sign;
    s.bt = t.bt;
  };
  if (point.type == PointType::hopf) {
    auto [problem, x] = hopf_curve_problem(system, point, first, second, sparse);
    begin(*problem, std::move(x), true, point.l1);
    s.linearised = std::move(problem);
  } else if (point.type == PointType::fold) {
    auto [problem, x] = fold_curve_problem(system, point, first, second, sparse);
    begin(*problem, std::move(x), false, std::numeric_limits<double>::quiet_NaN());
  } else {
    throw input_error("curve start: the point is neither a Hopf point nor a fold");
  }
  return s;
}

Branch continue_curve(const System& system, const CurveStart& start, const CurveOptions& options) {
  options.validate();
  const bool sparse = use_sparse(system, options.eigen);
  const std::vector<int> free{start.first, start.second};
  if (start.type == PointType::hopf) {
    // From the start's problem when it is this curve's, as the start left it.
    const HopfProblem* at = start.linearised.get();
    const bool kept = at && &at->system() == &system && at->sparse() == sparse && at->free() == free &&
                      at->borders().first == start.b && at->borders().second == start.c;
    const std::unique_ptr<HopfProblem> problem =
        kept ? at->linearised_at(start.x)
             : std::make_unique<HopfProblem>(system, start.parameters, free, start.b, start.c, sparse);
    return run_curve(system, *problem, start, options, "hopf_curve");
  }
  FoldProblem problem(system, start.parameters, free, start.b.real(), start.c.real(), sparse);
  return run_curve(system, problem, start, options, "fold_curve");
}

Branch continue_hopf_curve(const System& system, const SpecialPoint& hopf, int first, int second,
                           const CurveOptions& options) {
  if (hopf.type != PointType::hopf || !hopf.located)
    throw input_error("Hopf curve: the starting point is not a located Hopf point");
  return continue_curve(system, curve_start(system, hopf, first, second, options), options);
}

Branch continue_fold_curve(const System& system, const SpecialPoint& fold, int first, int second,
                           const CurveOptions& options) {
  if (fold.type != PointType::fold || !fold.located)
    throw input_error("fold curve: the starting point is not a located fold");
  return continue_curve(system, curve_start(system, fold, first, second, options), options);
}

std::pair<double, double> curve_reach(const CurveStart& start, const CurveOptions& options) {
  // The unknowns end with the two parameters (and a Hopf curve's w); the start's tangent
  // is unit in the curve's scaled unknowns, as the curves step it.
  const int n = static_cast<int>(start.x.size()) - (start.type == PointType::hopf ? 3 : 2);
  const double lo[2] = {options.continuation.parameter_min, options.second_min};
  const double hi[2] = {options.continuation.parameter_max, options.second_max};
  std::pair<double, double> r{INFINITY, INFINITY};
  for (int sigma : {+1, -1}) {
    double& out = sigma > 0 ? r.first : r.second;
    for (int k = 0; k < 2; ++k) {
      const double rate = sigma * start.tangent[n + k];
      if (rate > 0 && std::isfinite(hi[k])) out = std::min(out, (hi[k] - start.x[n + k]) / rate);
      if (rate < 0 && std::isfinite(lo[k])) out = std::min(out, (lo[k] - start.x[n + k]) / rate);
    }
  }
  return r;
}

}  // namespace shimmy::analyse
