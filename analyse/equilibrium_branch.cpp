// One-parameter branches of equilibria: the continuation driver that detects folds, Hopf
// points and branch points between steps and hands them to location.cpp, and the branch
// switch at a branch point.
#include "analyse/bifurcation.h"

#include "analyse/augmented.h"
#include "analyse/detection.h"
#include "io/dense.h"
#include "io/error.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>

namespace shimmy::analyse {

using namespace detail;

namespace {

/// Work handed to another thread (BranchOptions::defer): run once, by whichever thread
/// takes it first (a worker, or the branch's when it needs the result).
struct Task {
  std::function<void()> work;
  std::atomic<bool> taken{false};
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  std::exception_ptr error;
  void run_unless_taken() {
    if (taken.exchange(true)) return;
    try {
      work();
    } catch (...) {
      error = std::current_exception();
    }
    {
      const std::scoped_lock lock(mutex);
      done = true;
    }
    finished.notify_all();
  }
  [[nodiscard]] bool finished_already() {
    const std::scoped_lock lock(mutex);
    return done;
  }
  /// Runs it here unless a thread has taken it, then waits until it is done.
  void wait() {
    run_unless_taken();
    std::unique_lock lock(mutex);
    finished.wait(lock, [this] { return done; });
  }
};

/// A special point's location on another thread, and its place in Branch::special.
struct Deferred : Task {
  std::size_t slot = 0;
  SpecialPoint result;
};

/// A point's spectrum and branch-point test on another thread: while it is computed, the
/// branch steps on to the next point (each is about half a point's time on the nose gear).
/// It holds copies of what it reads, so that it outlives the driver that submitted it.
struct PendingSpectrum : Task {
  Spectrum spectrum;
  int det_sign = 0;
};

/// Point-wise data an equilibrium branch tracks to detect events between steps.
struct Sample {
  CurvePoint point;
  Spectrum spectrum;
  int det_sign = 0;                          // augmented Jacobian
  std::shared_ptr<PendingSpectrum> pending;  // the two above, while another thread computes them
};

class EquilibriumDriver {
 public:
  /// Steps are in the continued parameter's units (its scale is 1), the states' scales
  /// their starting magnitudes.
  EquilibriumDriver(const System& system, const Vector& u0, const Vector& p, int parameter,
                    const BranchOptions& options)
      : system_(system),
        options_(options),
        parameter_(parameter),
        n_(system.dimension()),
        sparse_(use_sparse(system, options.eigen)),
        problem_(system, p, {parameter}, sparse_),
        cont_(problem_, with_scale(options.continuation, start_point(u0, p[parameter]), {1.0}), n_),
        p_(p) {}
  EquilibriumDriver(const EquilibriumDriver&) = delete;
  EquilibriumDriver& operator=(const EquilibriumDriver&) = delete;
  /// Tasks no thread has taken do not run after the branch failed; the running ones finish
  /// before the driver they read goes.
  ~EquilibriumDriver() {
    for (auto& task : deferred_) {
      if (task->taken.exchange(true)) {
        std::unique_lock lock(task->mutex);
        task->finished.wait(lock, [&] { return task->done; });
      }
    }
  }

  static Vector start_point(const Vector& u0, double parameter) {
    Vector x(u0.size() + 1);
    x << u0, parameter;
    return x;
  }

  Branch run(const Vector& u0) {
    const auto t0 = Clock::now();
    branch_.kind = "equilibrium";
    branch_.parameter_names = system_.parameter_names();
    branch_.free_parameters = {parameter_};
    for (const auto& m : options_.monitors) branch_.monitor_names.push_back(m.name);
    Vector x(n_ + 1);
    x.head(n_) = u0;
    x[n_] = p_[parameter_];
    // Each point's spectrum is computed on another thread, when there is one, while the
    // branch steps on; the events between two points are classified as soon as both spectra
    // are in, in the order of the points, and the branch runs at most k_ahead points ahead
    // of its classified part (the branch's own thread computes what no other has taken, and
    // helps while it waits). The start point is handed on too, and classified first.
    constexpr std::size_t k_ahead = 8;
    std::deque<Sample> ahead;  // stepped to, in order, not yet classified and recorded
    ahead.push_back(
        sample(cont_.start(x, options_.start_direction.size() == n_ + 1 ? &options_.start_direction : nullptr), true));
    std::optional<Sample> previous;  // the last one classified
    auto classify_first = [&] {
      Sample& s = ahead.front();
      help_until_ready(s, ahead);
      resolve(s);
      if (previous) detect(*previous, s, 0);
      record(s);
      if (previous && options_.progress) options_.progress(static_cast<int>(branch_.u.size()) - 1, s.point.x[n_]);
      previous = std::move(s);
      ahead.pop_front();
    };
    for (;;) {
      if (branch_.u.size() + ahead.size() >= static_cast<std::size_t>(options_.continuation.max_points)) {
        branch_.stop_reason = StopReason::maximum_points;
        break;
      }
      const CurvePoint& from = ahead.empty() ? previous->point : ahead.back().point;
      auto next = cont_.step(from);
      if (!next) {
        branch_.stop_reason = StopReason::step_below_minimum;
        break;
      }
      const auto& co = options_.continuation;
      bool leaving = cont_.out_of_bounds(next->x);
      if (leaving) {
        // Land exactly on the bound. Where the last point is on it already, the branch ends
        // there (the point beyond had been recorded: a branch to 40 m/s ended at 80).
        const double bound = next->x[n_] > co.parameter_max ? co.parameter_max : co.parameter_min;
        auto clipped = land_on_bound(cont_, from, *next, n_, bound);
        if (clipped) {
          next = std::move(clipped);
        } else if (std::abs(from.x[n_] - bound) <= 1e-12 * (1.0 + std::abs(bound))) {
          branch_.stop_reason = StopReason::parameter_bound;
          break;
        }
        // Else the landing's corrector failed: the step's point is kept, beyond the bound, so
        // that what happened in the step is still detected.
      }
      // A step that lands on the bound itself ends the branch there.
      leaving = leaving || next->x[n_] == co.parameter_max || next->x[n_] == co.parameter_min;
      ahead.push_back(sample(std::move(*next), /*async=*/true));
      while (!ahead.empty() && (ready(ahead.front()) || ahead.size() > k_ahead)) classify_first();
      if (leaving) {
        branch_.stop_reason = StopReason::parameter_bound;
        break;
      }
      const Vector& last = ahead.empty() ? previous->point.x : ahead.back().point.x;
      if (options_.stop && options_.stop(last.head(n_), parameters(last))) {
        branch_.stop_reason = StopReason::user_event;
        break;
      }
    }
    while (!ahead.empty()) classify_first();
    // The locations handed to other threads, in their places.
    // Those no thread has taken run here first: waiting for one a worker runs while another
    // waits in the queue would leave this thread idle.
    for (auto& task : deferred_) task->run_unless_taken();
    for (auto& task : deferred_) {
      task->wait();
      if (task->error) std::rethrow_exception(task->error);
      branch_.special[task->slot] = std::move(task->result);
    }
    branch_.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return std::move(branch_);
  }

 private:
  Vector parameters(const Vector& x) const { return with_free(p_, {parameter_}, x.data() + n_); }

  /// The eigen options of the branch's spectra: its method, with or without vectors.
  [[nodiscard]] EigenOptions spectrum_options(bool vectors) const {
    EigenOptions eo = options_.eigen;
    eo.vectors = vectors;
    if (sparse_ && eo.method == EigenMethod::automatic) eo.method = EigenMethod::sparse;
    if (!sparse_) eo.method = EigenMethod::dense;
    return eo;
  }

  Spectrum spectrum_of(const SparseMatrix& fu, const Vector& x, bool vectors) {
    const Vector u = x.head(n_), p = parameters(x);
    ++branch_.eigen_solves;
    return pencil_spectrum(fu, system_.mass(u, p), system_.identity_mass(), system_.finite_eigenvalue_count(),
                           spectrum_options(vectors));
  }

  /// The eigenvector for the eigenvalue `lambda` of the spectrum at x: by inverse iteration
  /// (pencil_eigenvector), else from the spectrum with vectors (the nearest eigenvalue's).
  CVector mode_at(const Vector& x, Complex lambda) {
    // F_u from [F_u F_p], which the problem keeps for the points the branch stepped through.
    SparseMatrix jac;
    problem_.jacobian(x, jac);
    const SparseMatrix fu = jac.leftCols(n_);
    const Vector u = x.head(n_), p = parameters(x);
    CVector z = pencil_eigenvector(fu, system_.mass(u, p), lambda, sparse_);
    if (z.size() > 0) return z;
    const Spectrum with_vectors = spectrum_of(fu, x, true);
    std::optional<int> k;
    for (int i = 0; i < with_vectors.values.size(); ++i)
      if (!k || std::abs(with_vectors.values[i] - lambda) < std::abs(with_vectors.values[*k] - lambda)) k = i;
    return k && with_vectors.vectors.cols() > *k ? CVector(with_vectors.vectors.col(*k)) : CVector();
  }

  /// The point with its spectrum and branch-point test; with `async` and a thread to hand
  /// them to (BranchOptions::defer), those two are computed there (see `resolve`).
  Sample sample(CurvePoint point, bool async = false) {
    Sample s;
    // One Jacobian [F_u F_p] serves both the spectrum (its first n columns) and the
    // branch-point test, whose determinant's sign the tangent's factors usually gave
    // already (CurvePoint::det_sign: then no factorisation here).
    SparseMatrix jac;
    problem_.jacobian(point.x, jac);
    const Vector u = point.x.head(n_), p = parameters(point.x);
    const EigenOptions eo = spectrum_options(options_.store_critical_modes);
    ++branch_.eigen_solves;
    const bool bp_test = options_.detect_branch_points;
    auto pending = std::make_shared<PendingSpectrum>();
    pending->work = [t = pending.get(), fu = SparseMatrix(jac.leftCols(n_)), b = system_.mass(u, p),
                     identity = system_.identity_mass(), finite = system_.finite_eigenvalue_count(), eo,
                     bp = bp_test && point.det_sign == 0 ? std::move(jac) : SparseMatrix(),
                     known = bp_test ? point.det_sign : 0, tangent = point.tangent, sparse = problem_.sparse()] {
      t->spectrum = pencil_spectrum(fu, b, identity, finite, eo);
      t->det_sign = bp.size() > 0 ? augmented_det_sign(bp, tangent, sparse) : known;
    };
    s.point = std::move(point);
    s.pending = std::move(pending);
    if (async && options_.defer)
      options_.defer([task = s.pending] { task->run_unless_taken(); });
    else
      resolve(s);
    return s;
  }

  /// Whether the sample's spectrum is in (computed, or never handed on).
  static bool ready(const Sample& s) { return !s.pending || s.pending->finished_already(); }

  /// While another thread computes the spectrum of `s`, this one computes those of the later
  /// samples that no thread has taken yet, the last first (the workers take them in the
  /// order they were handed on): the branch's thread does not wait idle while the spectra
  /// it has handed on queue behind a location.
  static void help_until_ready(Sample& s, std::deque<Sample>& ahead) {
    if (ready(s)) return;
    s.pending->run_unless_taken();
    for (auto it = ahead.rbegin(); it != ahead.rend() && !ready(s); ++it)
      if (it->pending) it->pending->run_unless_taken();
  }

  /// Waits for the sample's spectrum (computing it here if no thread has taken it).
  static void resolve(Sample& s) {
    if (!s.pending) return;
    s.pending->wait();
    if (s.pending->error) std::rethrow_exception(s.pending->error);
    s.spectrum = std::move(s.pending->spectrum);
    s.det_sign = s.pending->det_sign;
    s.pending.reset();
  }

  void record(const Sample& s) {
    const Vector u = s.point.x.head(n_), p = parameters(s.point.x);
    branch_.u.push_back(u);
    branch_.p.push_back(p);
    if (options_.store_eigenvalues) branch_.eigenvalues.push_back(s.spectrum.values);
    if (options_.store_critical_modes) {
      CVector mode = CVector::Zero(n_);
      if (s.spectrum.vectors.cols() > 0) mode = s.spectrum.vectors.col(0).normalized();
      branch_.critical_modes.push_back(mode);
    }
    branch_.unstable.push_back(s.spectrum.unstable);
    branch_.step.push_back(s.point.step);
    branch_.newton_iterations.push_back(s.point.newton_iterations);
    std::vector<double> m;
    for (const auto& mon : options_.monitors) m.push_back(mon.function(u, p));
    branch_.monitors.push_back(std::move(m));
  }

  /// Classifies what happened between a and b; bisects until each piece holds one event.
  void detect(const Sample& a, const Sample& b, int depth) {
    // The counts leave out the neutral band (EigenOptions::neutral_tolerance).
    const int delta = b.spectrum.unstable - a.spectrum.unstable;
    const int delta_complex = b.spectrum.unstable_complex - a.spectrum.unstable_complex;
    const bool fold = options_.detect_fold && a.point.tangent[n_] * b.point.tangent[n_] < 0;
    const bool bp = options_.detect_branch_points && a.det_sign != b.det_sign && a.det_sign != 0 && b.det_sign != 0;
    if (delta == 0 && !fold && !bp) {
      // Equal counts at both ends hide two crossings that cancel inside the step: a step of
      // 30 m/s over the castering wheel's whole unstable interval found neither Hopf point.
      // Where a lightly damped mode moved by a quarter of its size or more, the step is
      // looked at in between (the default steps move the gears' modes by about a tenth).
      if (depth < std::min(options_.bisection_depth, 6) && coarse_step(a, b)) {
        const double h = cont_.distance(b.point.x, a.point.x);
        if (auto mid = cont_.point_at(a.point, 0.5 * h)) {
          Sample m = sample(std::move(*mid));
          detect(a, m, depth + 1);
          detect(m, b, depth + 1);
        }
      }
      return;
    }
    const bool single_real = std::abs(delta) == 1 && (fold != bp) && delta_complex == 0;
    const bool single_hopf = std::abs(delta) == 2 && std::abs(delta_complex) == 2 && !fold && !bp;
    const bool real_without_count = (fold != bp) && delta == 0;  // e.g. an incomplete sparse spectrum
    if (single_real || real_without_count) {
      if (fold) record_fold(a, b);
      if (bp) record_branch_point(a, b);
      return;
    }
    const auto pair = single_hopf && options_.detect_hopf ? crossing(a, b) : std::nullopt;
    const bool separated = pair && same_pair_crossed(a, *pair);
    if (single_hopf && (!options_.detect_hopf || separated || depth >= options_.bisection_depth)) {
      if (!options_.detect_hopf) return;
      if (!pair && (!a.spectrum.complete || !b.spectrum.complete)) {
        // Bisected to the end and still no pair crossing the axis in the computed part of
        // the spectrum: the count changed at its edge (an eigenvalue entered or left the
        // disk around the shift), which is not a bifurcation.
        ++branch_.discarded_events;
        return;
      }
      record_hopf(a, b, pair);
      return;
    }
    if (depth < options_.bisection_depth) {
      const double h = cont_.distance(b.point.x, a.point.x);
      auto mid = cont_.point_at(a.point, 0.5 * h);
      if (mid) {
        Sample m = sample(std::move(*mid));
        detect(a, m, depth + 1);
        detect(m, b, depth + 1);
        return;
      }
    }
    SpecialPoint sp;
    sp.type = PointType::cusp_or_unclassified;
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    sp.u = b.point.x.head(n_);
    sp.p = parameters(b.point.x);
    sp.bracket_lo = std::min(a.point.x[n_], b.point.x[n_]);
    sp.bracket_hi = std::max(a.point.x[n_], b.point.x[n_]);
    sp.note = fmt::format("{} unstable eigenvalue(s) appeared ({} complex) that bisection could not separate", delta,
                          delta_complex);
    add_special(std::move(sp));
  }

  /// Records a special point and hands it to the caller's `located` (curves can start from
  /// it while the branch goes on).
  void add_special(SpecialPoint sp) {
    branch_.special.push_back(std::move(sp));
    if (options_.located) options_.located(branch_.special.back());
  }

  /// Whether a lightly damped mode (damping ratio below 0.1) of either end has no eigenvalue
  /// within a quarter of its size at the other: the step is then too long to say from the
  /// ends' counts alone that the mode did not cross the axis and come back.
  bool coarse_step(const Sample& a, const Sample& b) const {
    constexpr double all = std::numeric_limits<double>::infinity();
    const double radius = (1.0 + 1e-9) * std::min(a.spectrum.complete ? all : a.spectrum.radius,
                                                  b.spectrum.complete ? all : b.spectrum.radius);
    const Complex centre = options_.eigen.shift;
    // In a partial (shift-invert) spectrum only the modes well inside both ends' disks: one
    // near a disk's edge may have left it, not moved (the sparse branch of the nose gear took
    // 35 times as long, bisecting for them).
    const double inside = a.spectrum.complete && b.spectrum.complete ? radius : 0.5 * radius;
    auto moved = [&](const Spectrum& from, const Spectrum& to) {
      // Eigenvalues at round-off beside the spectrum's largest move by their own size anyway.
      const double floor = from.values.size() > 0 ? 1e-9 * from.values.cwiseAbs().maxCoeff() : 0.0;
      for (const Complex& l : from.values) {
        if (l.imag() < 0 || std::abs(l - centre) > inside || !(std::abs(l.real()) < 0.1 * std::abs(l)) ||
            std::abs(l) <= floor)
          continue;
        double nearest = all;
        for (const Complex& m : to.values)
          if (m.imag() >= 0 && std::abs(m - centre) <= radius) nearest = std::min(nearest, std::abs(m - l));
        if (nearest > 0.25 * std::abs(l)) return true;
      }
      return false;
    };
    return moved(a.spectrum, b.spectrum) || moved(b.spectrum, a.spectrum);
  }

  /// The eigenvalue (Im > 0) that crossed between a and b: on different sides of the axis
  /// at the two ends (the neutral band counting as a side of its own, so that a neutral
  /// pair at both ends never qualifies), within both ends' computed disks, and the best
  /// matched such pair (the smallest move relative to its size, at most 1/4).
  std::optional<std::pair<Complex, Complex>> crossing(const Sample& a, const Sample& b) const {
    constexpr double all = std::numeric_limits<double>::infinity();
    // The disk's edge holds the farthest computed eigenvalue: it counts as inside.
    const double radius = (1.0 + 1e-9) * std::min(a.spectrum.complete ? all : a.spectrum.radius,
                                                  b.spectrum.complete ? all : b.spectrum.radius);
    const Complex centre = options_.eigen.shift;
    const double nt = options_.eigen.neutral_tolerance;
    auto side = [&](const Spectrum& s, Complex l) { return is_neutral(s, l, nt) ? 0 : l.real() > 0 ? 1 : -1; };
    std::optional<std::pair<Complex, Complex>> best;
    double best_move = 0.25;
    for (const Complex& la : a.spectrum.values) {
      if (la.imag() <= 0 || std::abs(la - centre) > radius) continue;
      for (const Complex& lb : b.spectrum.values) {
        if (lb.imag() <= 0 || std::abs(lb - centre) > radius) continue;
        if (side(a.spectrum, la) == side(b.spectrum, lb)) continue;
        const double move = std::abs(la - lb) / std::max(std::abs(la), std::abs(lb));
        if (move <= best_move) {
          best_move = move;
          best = std::make_pair(la, lb);
        }
      }
    }
    return best;
  }

  /// The crossing pair moved less than half its distance to the other pairs at a: then
  /// Newton from either end converges to this crossing and not to a neighbouring one.
  static bool same_pair_crossed(const Sample& a, const std::pair<Complex, Complex>& pair) {
    const auto [la, lb] = pair;
    double gap = INFINITY;
    for (const Complex& l : a.spectrum.values)
      if (l != la && l.imag() > 0) gap = std::min(gap, std::abs(l - la));
    return std::abs(la - lb) < 0.5 * gap;
  }

  void record_hopf(const Sample& a, const Sample& b, const std::optional<std::pair<Complex, Complex>>& c) {
    // Start from the end where the crossing pair is nearer the axis (without a matched
    // pair, the complex eigenvalue nearest the axis), with that eigenvalue's vector there.
    const Sample* s = &a;
    std::optional<Complex> critical;  // the eigenvalue at s, from its spectrum
    Vector start;                     // (u, parameter) Newton starts from
    Complex lambda;
    if (c) {
      const bool use_b = std::abs(c->second.real()) < std::abs(c->first.real());
      s = use_b ? &b : &a;
      critical = use_b ? c->second : c->first;
      // Where the pair's real part, linear between the ends, crosses zero: an error of the
      // order of the step squared instead of the step, one Newton iteration or two fewer.
      const double ra = c->first.real(), rb = c->second.real();
      const double tau = ra != rb ? std::clamp(ra / (ra - rb), 0.0, 1.0) : (use_b ? 1.0 : 0.0);
      start = a.point.x + tau * (b.point.x - a.point.x);
      lambda = Complex(0.0, c->first.imag() + tau * (c->second.imag() - c->first.imag()));
    } else {
      const auto ka = critical_complex(a.spectrum), kb = critical_complex(b.spectrum);
      const bool use_b =
          kb && (!ka || std::abs(b.spectrum.values[*kb].real()) < std::abs(a.spectrum.values[*ka].real()));
      s = use_b ? &b : &a;
      if (const auto k = use_b ? kb : ka) critical = s->spectrum.values[*k];
      start = s->point.x;
      if (critical) lambda = *critical;
    }
    const CVector mode = critical ? mode_at(s->point.x, *critical) : CVector();
    const double omega = critical ? critical->imag() : std::numeric_limits<double>::quiet_NaN();
    // The location reads only the system and the options (and copies of the samples'
    // data), so that it can run on another thread while the branch goes on.
    const double lo = std::min(a.point.x[n_], b.point.x[n_]), hi = std::max(a.point.x[n_], b.point.x[n_]);
    const int index = static_cast<int>(branch_.u.size()) - 1;
    auto locate = [this, start, lambda, mode, omega, lo, hi, index, fallback = s->point.x]() {
      SpecialPoint sp;
      if (mode.size() > 0) {
        try {
          sp = locate_hopf(system_, start.head(n_), parameters(start), parameter_, lambda, mode, options_.locate,
                           options_.eigen, options_.lyapunov);
        } catch (const NumericalError& e) {
          sp.note = e.what();
        }
      }
      if (sp.located) {
        // A point is located only inside the step that detected it (and inside the range):
        // Newton may converge to another Hopf point of the same branch, far away.
        confirm_in_step(sp, lo, hi, "Hopf");
      }
      sp.bracket_lo = lo;
      sp.bracket_hi = hi;
      if (!sp.located) {
        sp.type = PointType::hopf;
        sp.u = fallback.head(n_);
        sp.p = parameters(fallback);
        sp.omega = omega;
        sp.l1 = NAN;
        if (sp.note.empty()) sp.note = "detected; Newton on the Hopf system did not converge";
      }
      sp.index = index;
      return sp;
    };
    if (!options_.defer) {
      add_special(locate());
      return;
    }
    branch_.special.emplace_back();  // its place in the order, filled when the task has run
    auto task = std::make_shared<Deferred>();
    task->slot = branch_.special.size() - 1;
    task->work = [this, t = task.get(), locate] {
      t->result = locate();
      if (options_.located) options_.located(t->result);
    };
    deferred_.push_back(task);
    options_.defer([task] { task->run_unless_taken(); });
  }

  /// A point is located only inside the step that detected it and inside the requested
  /// range: Newton may converge to another point of the same kind, far away. The margin
  /// (2 % of the step) covers the neutral band, in which the count does not change.
  void confirm_in_step(SpecialPoint& sp, double lo, double hi, const char* what) const {
    const double tol = 0.02 * (hi - lo) + 1e-9 * (std::abs(lo) + std::abs(hi)) + 1e-300;
    const double at = sp.p[parameter_];
    const auto& co = options_.continuation;
    if (!(at >= lo - tol && at <= hi + tol) || at < co.parameter_min || at > co.parameter_max) {
      sp.located = false;
      sp.note = fmt::format(
          "Newton on the {} system converged to {} = {:.10g}, outside the detecting step "
          "[{:.10g}, {:.10g}]",
          what, system_.parameter_names()[parameter_], at, lo, hi);
    }
  }

  void record_fold(const Sample& a, const Sample& b) {
    const Sample& s = std::abs(a.point.tangent[n_]) < std::abs(b.point.tangent[n_]) ? a : b;
    SpecialPoint sp;
    try {
      sp = locate_fold(system_, s.point.x.head(n_), parameters(s.point.x), parameter_, s.point.tangent.head(n_),
                       options_.locate, options_.eigen);
    } catch (const NumericalError& e) {
      sp.note = e.what();
    }
    // The fold's parameter lies beyond both ends of its step (it is the extremum): judge
    // the located point by its distance from them instead.
    const double lo = std::min(a.point.x[n_], b.point.x[n_]), hi = std::max(a.point.x[n_], b.point.x[n_]);
    if (sp.located) {
      Vector x(n_ + 1);
      x << sp.u, sp.p[parameter_];
      const double h = cont_.distance(a.point.x, b.point.x);
      const auto& co = options_.continuation;
      if (cont_.distance(x, a.point.x) > 1.5 * h || cont_.distance(x, b.point.x) > 1.5 * h ||
          sp.p[parameter_] < co.parameter_min || sp.p[parameter_] > co.parameter_max) {
        sp.located = false;
        sp.note = fmt::format(
            "Newton on the fold system converged to {} = {:.10g}, away from the detecting step "
            "[{:.10g}, {:.10g}]",
            system_.parameter_names()[parameter_], sp.p[parameter_], lo, hi);
      }
    }
    sp.bracket_lo = lo;
    sp.bracket_hi = hi;
    if (!sp.located) {
      sp.type = PointType::fold;
      sp.u = s.point.x.head(n_);
      sp.p = parameters(s.point.x);
      if (sp.note.empty()) sp.note = "detected; Newton on the fold system did not converge";
    }
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    add_special(std::move(sp));
  }

  void record_branch_point(const Sample& a, const Sample& b) {
    const double h = cont_.distance(b.point.x, a.point.x);
    auto test = [&](const CurvePoint& q) { return augmented_det_sign(problem_, q.x, q.tangent); };
    // The sign alone brackets; bisect on it to the locate tolerance in arclength. Newton
    // fails near a branch point (the bordered Jacobian is singular there): the point is
    // then detected with the bracket the bisection reached, not placed at its last point
    // (which had been reported as located, 0.0156 m/s from the castering wheel's V = 0).
    const auto found = bisect_sign(cont_, a.point, h, a.det_sign, test, options_.locate.tolerance);
    SpecialPoint sp;
    sp.type = PointType::branch_point;
    sp.index = static_cast<int>(branch_.u.size()) - 1;
    const CurvePoint& lo = found.before ? *found.before : a.point;
    const CurvePoint& hi = found.after ? *found.after : b.point;
    const CurvePoint& q = found.at ? *found.at : lo;
    sp.u = q.x.head(n_);
    sp.p = parameters(q.x);
    sp.mode = q.tangent.cast<Complex>();  // the branch's own tangent, for branch switching
    sp.located = found.at.has_value();
    sp.bracket_lo = std::min(lo.x[n_], hi.x[n_]);
    sp.bracket_hi = std::max(lo.x[n_], hi.x[n_]);
    if (!sp.located)
      sp.note = fmt::format("detected; the corrector failed within {:.3g} of it", sp.bracket_hi - sp.bracket_lo);
    add_special(std::move(sp));
  }

  const System& system_;
  const BranchOptions& options_;
  int parameter_;
  int n_;
  bool sparse_;
  EquilibriumProblem problem_;
  Continuation cont_;
  Vector p_;
  Branch branch_;
  std::vector<std::shared_ptr<Deferred>> deferred_;
};

}  // namespace

NewtonResult solve_equilibrium(const System& system, Vector& u, const Vector& p, const NewtonOptions& options,
                               bool sparse) {
  EquilibriumProblem problem(system, p, {}, sparse);
  return newton(problem, u, options);
}

void BranchOptions::validate() const {
  continuation.validate();
  locate.validate();
  detail::require_option(bisection_depth >= 1 && bisection_depth <= 60, "branch", "bisection_depth", bisection_depth,
                         "from 1 to 60");
  detail::require_option(start_direction.allFinite(), "branch", "start_direction", start_direction.size(),
                         "finite entries");
}

Branch continue_equilibria(const System& system, const Vector& u0, const Vector& p, int parameter,
                           const BranchOptions& options) {
  options.validate();
  if (parameter < 0 || parameter >= system.parameter_count())
    throw input_error("continuation: parameter index {} out of range (the system has {} parameters)", parameter,
                      system.parameter_count());
  if (u0.size() != system.dimension())
    throw input_error("continuation: the starting state has {} entries, the system {}", u0.size(), system.dimension());
  EquilibriumDriver driver(system, u0, p, parameter, options);
  return driver.run(u0);
}

BranchStart switch_branch(const System& system, const SpecialPoint& bp, int parameter, const Vector& tangent_here,
                          double distance) {
  const int n = system.dimension();
  EquilibriumProblem problem(system, bp.p, {parameter}, false);
  Vector x(n + 1);
  x << bp.u, bp.p[parameter];
  SparseMatrix jac;
  problem.jacobian(x, jac);
  // The kernel of the n x (n+1) Jacobian is two-dimensional at a branch point: take the
  // right singular vectors of the two smallest singular values, and the direction in their
  // span orthogonal to the branch we came along.
  const Matrix v = dense::svd(Matrix(jac), false, true).v;
  Vector k1 = v.col(n), k2 = v.col(n - 1);
  Vector t = tangent_here.normalized();
  Vector other = k1 - k1.dot(t) * t;
  if (other.norm() < 0.5) other = k2 - k2.dot(t) * t;
  other.normalize();
  const Vector y = x + distance * other;
  return {y.head(n), with_free(bp.p, {parameter}, y.data() + n), other};
}

}  // namespace shimmy::analyse
