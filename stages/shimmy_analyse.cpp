// shimmy-analyse: equilibria, linear modes, continuation with Hopf/fold/branch-point
// detection, and two-parameter Hopf and fold curves, on any system the engine accepts.
//
// Sample runs:
//   shimmy-analyse equilibrium --system demo:lorenz --set rho=28 -o out
//   shimmy-analyse continue --system demo:ab --set B=14 --parameter D --to 0.4 -o out --plot
//   shimmy-analyse continue --system demo:brusselator:400 --parameter B --to 12 --max-step 20 -o out
//   shimmy-analyse hopf-curve --system demo:ab --parameter D --to 0.2 --second B --second-range 10:30 -o out
//
// Each writes <out>/<subcommand>.h5 (schema shimmy.branch, see docs/schema.md) and
// <out>/<subcommand>_special_points.csv; --plot adds PNG pictures next to them.
//
// One function per subcommand (run_equilibrium, run_simulate, run_continuation), each in
// numbered steps after the shared ones of set_up: 1. the output folder; 2. the system and
// its parameters; 3. the equilibrium; then the subcommand's work, its files (every set of
// files written together, or none) and its pictures.

#include "analyse/bifurcation.h"
#include "analyse/branch_file.h"
#include "analyse/parallel.h"
#include "analyse/simulation.h"
#include "io/atomic_output.h"
#include "io/blas.h"
#include "io/cli.h"
#include "io/error.h"
#include "io/hdf5.h"
#include "io/memory.h"
#include "io/progress.h"
#include "io/provenance.h"
#include "io/spelling.h"
#include "stages/analyse_systems.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <tuple>

namespace {

using namespace shimmy;
using analyse::Vector;

struct Common {
  std::string system;
  std::vector<std::string> settings;
  std::string output_dir = ".";
  std::string eigen = "auto";
  bool plot = false;
};

struct SimulateOptions {
  double t_end = 10.0;
  double dt = 0.0;  // 0: 20 samples per period of the perturbed mode, at most 0.01 s
  double amplitude = 1e-6;
  double min_frequency = 0.0;
  int max_order = 0;
  std::string signal;
  double rtol = 1e-7;
  long samples = 20000;  // most samples written (every k-th output beyond): memory and files stay bounded
};

struct ContinueOptions {
  std::string parameter;
  double to = NAN;
  double step = 0.0, max_step = 0.0, min_step = 1e-8;
  int max_points = 1000;
  bool no_lyapunov = false;
  bool modes = false;
  std::string second;
  std::string second_range;
  int jobs = 0;                   // curves: threads (0: one per hardware thread)
  std::vector<double> at_second;  // curves: values of the second parameter to locate exactly
};

void add_system_options(io::Command app, Common& c) {
  app.option("--system", c.system,
             fmt::format("System: a model.h5 or one of {}", fmt::join(stages::demo_names(), ", ")))
      .required();
  app.option("--set", c.settings, "Parameter value NAME=VALUE (repeatable)");
  app.option("-o,--output-dir", c.output_dir, "Directory for the outputs (default .)");
  app.option("--eigen", c.eigen, "Eigenvalue method: auto, dense or sparse (default auto)")
      .one_of({"auto", "dense", "sparse"});
  app.flag("--plot", c.plot,
           "Also draw pictures, PNG and SVG: continue the bifurcation diagram and eigenvalue traces, hopf-curve and "
           "fold-curve the curves in their plane, simulate the signal's history (equilibrium has none)");
}

void add_continue_options(io::Command app, ContinueOptions& o, bool curve) {
  app.option("--parameter", o.parameter, "Parameter to continue in").required();
  app.option("--to", o.to, "End value of the parameter").required();
  app.option("--step", o.step, "Initial arclength step (default 1% of the range)").positive();
  app.option("--max-step", o.max_step, "Largest arclength step (default 10% of the range)").positive();
  app.option("--min-step", o.min_step, "Smallest arclength step (default 1e-8)").positive();
  app.option("--max-points", o.max_points, "Largest number of points per branch (default 1000)").in_range(2, 1000000);
  app.flag("--no-lyapunov", o.no_lyapunov, "Skip first Lyapunov coefficients at Hopf points");
  app.flag("--modes", o.modes, "Store the critical eigenvector (rightmost eigenvalue) at every point");
  if (curve) {
    app.option("--second", o.second, "Second parameter of the curves").required();
    app.option("--second-range", o.second_range, "Range LO:HI of the second parameter").required();
    app.option("--at-second", o.at_second,
               "Values V1,V2,... of the second parameter at which every curve gets a point located exactly "
               "(to compare with one-parameter runs at those values)")
        .delimiter(',');
    app.option("-j,--jobs", o.jobs,
               "Curves continued at once, one thread each (default: one per hardware thread; results do "
               "not depend on it)")
        .in_range(1, 1024);
  }
}

/// A numerical option must be finite and inside [lo, hi]; the message names the option
/// and the allowed range.
void require_in(const char* option, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi)
    throw io::usage_error("{} {}: expected a finite number in [{:g}, {:g}]", option, value, lo, hi);
}

/// The continuation options that do not depend on the system, checked before any work.
void validate(const ContinueOptions& o) {
  if (!std::isfinite(o.to)) throw io::usage_error("--to {}: expected a finite number", o.to);
  if (o.step != 0.0) require_in("--step", o.step, 1e-300, 1e300);
  if (o.max_step != 0.0) require_in("--max-step", o.max_step, 1e-300, 1e300);
  require_in("--min-step", o.min_step, 1e-300, 1e300);
  if (o.max_step > 0.0 && o.min_step > o.max_step)
    throw io::usage_error("--min-step {} is above --max-step {}: expected min <= max", o.min_step, o.max_step);
  if (o.step > 0.0 && o.min_step > o.step)
    throw io::usage_error("--min-step {} is above --step {}: expected min <= step", o.min_step, o.step);
  if (o.step > 0.0 && o.max_step > 0.0 && o.step > o.max_step)
    throw io::usage_error("--step {} is above --max-step {}: expected step <= max", o.step, o.max_step);
}

/// The range of the continued parameter from its starting value: not empty, and not so
/// wide that its steps are beyond double precision.
void validate_range(const std::string& parameter, double from, double to) {
  const double range = std::abs(to - from);
  if (range == 0.0) throw input_error("--to {}: equals the starting value of '{}'", to, parameter);
  if (range > 1e12 * std::max(1.0, std::abs(from)))
    throw input_error(
        "--to {}: the range from {} = {} is more than 1e12 times the starting value; expected a "
        "physical range",
        to, parameter, from);
}

/// What the options' own ranges (--help) cannot say: --dt against --t-end.
void validate(const SimulateOptions& s) {
  if (s.dt != 0.0) require_in("--dt", s.dt, 1e-12, s.t_end);
  if (s.dt != 0.0 && s.t_end / s.dt > 1e7)
    throw io::usage_error("--t-end {} / --dt {} = {:g} output samples: expected at most 1e7 (raise --dt)", s.t_end,
                          s.dt, s.t_end / s.dt);
}

analyse::EigenOptions eigen_options(const Common& c) {
  analyse::EigenOptions e;
  e.method = c.eigen == "dense"    ? analyse::EigenMethod::dense
             : c.eigen == "sparse" ? analyse::EigenMethod::sparse
                                   : analyse::EigenMethod::automatic;
  return e;
}

std::pair<double, double> parse_range(const std::string& s) {
  const auto colon = s.find(':');
  double lo = NAN, hi = NAN;
  if (colon != std::string::npos) {
    for (const auto& [text, value] : {std::pair{s.substr(0, colon), &lo}, std::pair{s.substr(colon + 1), &hi}})
      if (const std::string problem = io::read_number(text, *value); !problem.empty())
        throw io::usage_error("--second-range {}: {}", s, problem);
  }
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo >= hi)
    throw io::usage_error("--second-range {}: expected LO:HI with finite LO < HI", s);
  return {lo, hi};
}

std::filesystem::path prepare_output_dir(const std::string& dir) {
  const std::filesystem::path p(dir);
  if (std::filesystem::exists(p) && !std::filesystem::is_directory(p))
    throw io::usage_error(
        "--output-dir {}: is a file; expected a folder, where the subcommand writes its files under fixed names "
        "(<subcommand>.h5, ...)",
        dir);
  if (!std::filesystem::is_directory(p))
    throw io::usage_error("--output-dir {}: not a directory (create it first)", dir);
  // Before the work (a read-only folder had failed after it, naming a hidden temporary file).
  if (::access(p.c_str(), W_OK | X_OK) != 0)
    throw input_error("--output-dir {}: not writable ({}); expected a folder this user may write in", dir,
                      std::strerror(errno));
  return p;
}

/// What every output file records of the run: the program, the system file's hash, the
/// subcommand's options.
io::Provenance provenance(const Common& c, const std::string& subcommand, const std::string& extra) {
  io::Provenance pv;
  pv.program = "shimmy-analyse";
  if (std::filesystem::exists(c.system)) pv.inputs.push_back(io::hashed_input(c.system));
  std::string options =
      fmt::format("subcommand = \"{}\"\nsystem = \"{}\"\neigen = \"{}\"\n", subcommand, c.system, c.eigen);
  for (const auto& s : c.settings) options += fmt::format("# set {}\n", s);
  pv.options = options + extra;
  return pv;
}

/// --plot: the plot script on `file` (a branch file, or `--history` and a simulation table).
void plot(const Common& c, const std::filesystem::path& file, const std::string& mode = "") {
  if (!c.plot) return;
  // With -q the script's own lines ("wrote ...png") are dropped too; its errors stay.
  const bool quiet = spdlog::get_level() > spdlog::level::info;
  const std::string cmd = fmt::format("'{}' '{}' {}'{}'{}", SHIMMY_PYTHON, SHIMMY_PLOT_SCRIPT,
                                      mode.empty() ? "" : mode + " ", file.string(), quiet ? " > /dev/null" : "");
  spdlog::info("plotting: {}", cmd);
  // This program's lines first: stdout to a file is block-buffered, and the script's lines
  // had come out before them.
  std::fflush(nullptr);
  if (std::system(cmd.c_str()) != 0)
    throw input_error("plotting {} failed (it needs /usr/bin/python3 with python3-matplotlib and python3-h5py)",
                      file.string());
}

/// The equilibrium at the given parameters, from the system's starting guess. Where Newton
/// fails on a residual that is not finite at the start, that is said, naming the equation
/// (Newton reported "residual 0 after 0 iterations").
Vector equilibrium(const analyse::System& system, const Vector& start, const Vector& p, const analyse::EigenOptions& eo,
                   const std::vector<std::string>& names) {
  Vector u = start;
  const auto r = analyse::solve_equilibrium(system, u, p, {.max_iterations = 50}, analyse::use_sparse(system, eo));
  if (r.converged) return u;
  Vector f;
  system.residual(start, p, f);
  for (Eigen::Index i = 0; i < f.size(); ++i)
    if (!std::isfinite(f[i]))
      throw numerical_error(
          "the model's equations are not finite at its starting state: equation {} of {} ({}) is {} (a force "
          "element or tire that evaluates to NaN or infinity there: a spring between coincident markers, a curve "
          "beyond its numbers' range)",
          i + 1, f.size(), static_cast<std::size_t>(i) < names.size() ? names[static_cast<std::size_t>(i)] : "?", f[i]);
  throw NoConvergence(
      fmt::format("no equilibrium found from the starting guess (Newton residual {:.3g} after {} iterations)",
                  r.residual_norm, r.iterations),
      r.iterations, r.residual_norm);
}

void log_special(const analyse::Branch& b) {
  int unlocated = 0;
  for (const auto& s : b.special) {
    std::string params;
    if (s.located) {
      for (int k : b.free_parameters) params += fmt::format(" {} = {:.10g}", b.parameter_names[k], s.p[k]);
    } else {
      ++unlocated;
      params = fmt::format(" NOT LOCATED: {} in [{:.10g}, {:.10g}]", b.parameter_names[b.free_parameters[0]],
                           s.bracket_lo, s.bracket_hi);
    }
    std::string extra;
    if (s.type == analyse::PointType::hopf)
      extra = fmt::format(", omega = {:.8g} rad/s ({:.6g} Hz), l1 = {:.4g} ({})", s.omega, s.omega / (2 * M_PI), s.l1,
                          std::isnan(s.l1) ? "?"
                          : s.l1 < 0       ? "supercritical"
                                           : "subcritical");
    if (s.located && s.newton_iterations > 0)
      extra += fmt::format("; located in {} Newton iterations, scaled residual {:.2g}", s.newton_iterations,
                           s.scaled_residual);
    spdlog::info("  {} {}{}{}{}", analyse::label(s.type), analyse::describe(s.type), params, extra,
                 s.note.empty() ? "" : " [" + s.note + "]");
  }
  if (unlocated > 0)
    spdlog::warn("{} special point(s) detected but not located: only their brackets are known (see the CSV)",
                 unlocated);
  if (b.discarded_events > 0)
    spdlog::info(
        "  {} eigenvalue-count change(s) at the edge of the computed (sparse) spectrum, with no pair "
        "crossing the axis: not bifurcations",
        b.discarded_events);
}

analyse::BranchOptions branch_options(const Common& c, const ContinueOptions& o, double from, io::Progress& progress) {
  analyse::BranchOptions bo;
  const double range = std::abs(o.to - from);
  validate_range(o.parameter, from, o.to);
  bo.continuation.initial_step = o.step > 0 ? o.step : 0.01 * range;
  bo.continuation.max_step = o.max_step > 0 ? o.max_step : 0.1 * range;
  bo.continuation.min_step = o.min_step;
  // A range so short that its steps would be below the smallest step: said in the terms of
  // --to, not of the derived options ("min_step = 1e-08: expected at most max_step").
  if (o.max_step <= 0 && bo.continuation.max_step < bo.continuation.min_step)
    throw input_error(
        "--to {}: {:g} from the start, {} = {}: expected a range of at least {:g} (the largest step is a tenth of "
        "it, and --min-step is {:g})",
        o.to, range, o.parameter, from, 10.0 * o.min_step, o.min_step);
  bo.continuation.max_points = o.max_points;
  // The range from a little behind the start (the starting value is itself a bound) to
  // --to exactly: the last point lands on the value asked for (it had landed 1e-12 of the
  // range past it, c_yaw = -2.1e-11 on a damping that cannot be negative).
  const double behind = 1e-12 * (1 + range);
  bo.continuation.parameter_min = o.to > from ? from - behind : o.to;
  bo.continuation.parameter_max = o.to > from ? o.to : from + behind;
  bo.continuation.direction = o.to > from ? +1 : -1;
  bo.eigen = eigen_options(c);
  bo.lyapunov = !o.no_lyapunov;
  bo.store_critical_modes = o.modes;
  bo.monitors.push_back({"norm_u", [](const Vector& u, const Vector&) { return u.norm(); }});
  bo.progress = [&progress, from, range](int, double p) {
    progress.update(static_cast<std::uint64_t>(std::clamp(std::abs(p - from) / range, 0.0, 1.0) * 1000));
  };
  return bo;
}

/// Steps 1-3 of every subcommand: the output folder, the system with its parameters set,
/// and its equilibrium, checked against the model's data.
struct Setup {
  std::filesystem::path dir;
  stages::LoadedSystem ls;
  Vector p;
  analyse::EigenOptions eo;
  Vector u;
  [[nodiscard]] const analyse::System& system() const { return *ls.system; }
};

/// InputError for a --signal the system has no state of, with the likely name it misspells.
InputError unknown_state(const stages::LoadedSystem& ls, const std::string& name) {
  const std::string hint = io::nearest_name(name, ls.state_names);
  return input_error("--signal {}: no such state{} (the names are those of equilibrium_state.csv, such as '{}')", name,
                     hint.empty() ? std::string() : fmt::format("; did you mean '{}'?", hint),
                     ls.state_names.empty() ? std::string() : ls.state_names.front());
}

/// The heap a thread of this stage works in on `system`: about two dozen dense complex
/// n x n matrices (factors, pencils, their copies) at a time; 16 MiB for the nose gear's
/// 206 states, at most 64 MiB (larger models take the sparse paths).
constexpr std::size_t k_main_heap_bytes = std::size_t{16} << 20;
std::size_t working_heap_bytes(const analyse::System& system) {
  const auto n = static_cast<std::size_t>(system.dimension());
  return std::min<std::size_t>(24 * 16 * n * n, std::size_t{64} << 20);
}

/// `ranges` (optional) checks, before any work, the values the command will take the
/// parameters to (a continuation's --to, a curve's --second-range) against their ranges.
Setup set_up(const Common& c, const std::function<void(const stages::LoadedSystem&, const Vector&)>& ranges = {}) {
  Setup st;
  // 1. The output folder, before any work.
  st.dir = prepare_output_dir(c.output_dir);
  // 2. The system and its parameters.
  // Each first touch of a 4 KiB page costs about 10 us on a virtual machine: the main
  // thread's heap in 2 MiB pages, faulted in by another thread while the model is read (its
  // size is not known yet: that of the nose gear's 206 states), the curve threads' by JobPool.
  const io::HeapReservation heap(k_main_heap_bytes);
  st.ls = stages::load_system(c.system);
  const analyse::System& system = *st.ls.system;
  st.p = st.ls.p0;
  stages::apply_settings(st.ls, st.p, c.settings);
  if (ranges) ranges(st.ls, st.p);
  st.eo = eigen_options(c);
  spdlog::info("shimmy-analyse: {} ({} states; parameters {})", st.ls.description, system.dimension(),
               fmt::join(system.parameter_names(), ", "));
  // 3. The equilibrium, of independent constraints (a model assembled with --allow-redundant
  // failed later, with "the dense eigenvalue solver failed" or "the Jacobian has no
  // one-dimensional kernel", naming no joint).
  auto refuse_redundant = [&](const Vector& u, const char* where) {
    if (!st.ls.redundant_constraints) return;
    const std::vector<std::string> redundant = st.ls.redundant_constraints(u, st.p);
    if (!redundant.empty())
      throw input_error(
          "--system {}: the joint constraints are redundant at {} (the model was assembled with --allow-redundant):\n  "
          "{}\nits equilibria, modes and branches are not unique there; expected independent constraints (remove the "
          "redundant joints, or free their equations)",
          c.system, where, fmt::join(redundant, "\n  "));
  };
  // Checked where it matters: at the equilibrium (the flag exists for a configuration
  // singular only where the model starts), and at the start where Newton found none there.
  try {
    st.u = equilibrium(system, st.ls.u0, st.p, st.eo, st.ls.state_names);
  } catch (const NumericalError&) {
    refuse_redundant(st.ls.u0, "its starting state, from which Newton found no equilibrium");
    throw;
  }
  refuse_redundant(st.u, "the equilibrium");
  if (st.ls.check_point) {  // an equilibrium outside the model's data is not the model's
    std::vector<std::string> errors, warnings;
    st.ls.check_point(st.u, st.p, errors, warnings);
    for (const auto& w : warnings) spdlog::warn("{}", w);
    if (!errors.empty()) throw input_error("{}", fmt::join(errors, "\n"));
  }
  return st;
}

/// The equilibrium's finite eigenvalues with their mode shapes.
analyse::Spectrum modes(const Setup& st) {
  const analyse::System& system = st.system();
  analyse::SparseMatrix j;
  system.jacobian(st.u, st.p, j, nullptr);
  analyse::EigenOptions e2 = st.eo;
  e2.vectors = true;
  if (!analyse::use_sparse(system, st.eo)) e2.method = analyse::EigenMethod::dense;
  return analyse::pencil_spectrum(j, system.mass(st.u, st.p), system.identity_mass(), system.finite_eigenvalue_count(),
                                  e2);
}

/// The motion that dominates mode shape q: the differential state with the largest
/// component among those that are a motion (not a multiplier, a force); -1 when none is.
/// Where every motion is round-off beside the shape's largest differential state, that
/// state: a tire's relaxation mode moves no body (its largest motion, 1e-21 of its tire
/// forces, had named it "fork rotation about z").
int dominant_motion(const Setup& st, const std::vector<bool>& differential, const analyse::CVector& q) {
  int dom = -1, any = -1;
  for (int i = 0; i < st.u.size(); ++i) {
    if (!differential[i]) continue;
    if (any < 0 || std::abs(q[i]) > std::abs(q[any])) any = i;
    if (st.ls.is_motion(i) && (dom < 0 || std::abs(q[i]) > std::abs(q[dom]))) dom = i;
  }
  if (dom >= 0 && std::abs(q[dom]) <= 1e-10 * std::abs(q[any])) return any;
  return dom;
}

/// The name of what dominates a mode (dominant_motion): the motion, or the state that moves
/// no body.
std::string dominant_label(const Setup& st, int dom) {
  if (dom < 0) return "-";
  return st.ls.is_motion(dom) ? st.ls.motion_label(dom) : st.ls.state_names.at(dom) + " (no body motion)";
}

/// `equilibrium`: the steady state and its linear modes, as two tables and equilibrium.h5.
void run_equilibrium(const Common& c, const Setup& st) {
  const analyse::System& system = st.system();
  const Vector& u = st.u;
  // 4. The modes.
  const analyse::Spectrum s = modes(st);
  spdlog::info("equilibrium: |u| = {:.6g}; {} finite eigenvalues{}, {} unstable", u.norm(), s.values.size(),
               s.complete ? "" : " (nearest the shift)", s.unstable);
  spdlog::info("  {:>4} {:>14} {:>14} {:>14} {:>10}  {}", "mode", "Re", "Im", "f [Hz]", "zeta", "dominant state");
  const auto diff = analyse::differential_components(system, u, st.p);
  // 5. Files: the two tables and equilibrium.h5 appear together.
  io::OutputSet outputs;
  const std::filesystem::path csv = st.dir / "equilibrium_modes.csv";
  io::write_text_file(outputs.add(csv), [&](std::ostream& f) {
    f << "mode,real,imag,frequency_hz,damping_ratio,dominant_state\n";
    int mode = 0;  // numbered as the reader counts them: a pair is one mode
    for (int k = 0; k < s.values.size(); ++k) {
      const auto l = s.values[k];
      if (l.imag() < 0) continue;  // one line per pair
      ++mode;
      // A real eigenvalue is a mode without a frequency or a damping ratio: its rate
      // alone says how fast it decays or grows.
      const bool oscillatory = l.imag() > 0;
      const double mag = std::abs(l);
      // (+ 0.0: an undamped mode's -0 had been "-0" in the table; the printed one is 0 below
      // its four decimals, where round-off had shown "-0.0000".)
      const double fhz = mag / (2 * M_PI), zeta = (mag > 0 ? -l.real() / mag : 0.0) + 0.0;
      const double zeta_shown = std::abs(zeta) < 5e-5 ? 0.0 : zeta;
      const int dom = dominant_motion(st, diff, s.vectors.col(k));
      const std::string label = dominant_label(st, dom);
      if (oscillatory) {
        f << fmt::format("{},{:.12g},{:.12g},{:.12g},{:.12g},{}\n", mode, l.real(), l.imag(), fhz, zeta, label);
        spdlog::info("  {:4d} {:14.6g} {:14.6g} {:14.6g} {:10.4f}  {}", mode, l.real(), l.imag(), fhz, zeta_shown,
                     label);
      } else {
        f << fmt::format("{},{:.12g},0,,,{}\n", mode, l.real(), label);
        spdlog::info("  {:4d} {:14.6g} {:>14} {:>14} {:>10}  {} (real mode)", mode, l.real(), "0", "-", "-", label);
      }
    }
  });
  io::write_text_file(outputs.add(st.dir / "equilibrium_state.csv"), [&](std::ostream& fs) {
    fs << "index,name,value\n";
    for (int i = 0; i < u.size(); ++i) fs << fmt::format("{},{},{:.15g}\n", i, st.ls.state_names[i], u[i]);
  });
  // The state and the modes with their shapes, for scripts (schema shimmy.equilibrium).
  const std::filesystem::path h5 = st.dir / "equilibrium.h5";
  io::h5::write_file(outputs.add(h5), [&](io::h5::Group& root) {
    io::Provenance pv = provenance(c, "equilibrium", "");
    pv.schema = "shimmy.equilibrium";
    io::write_provenance(root, pv);
    root.write_strings("state_names", st.ls.state_names);
    root.write_strings("parameter_names", system.parameter_names());
    root.write_vector("parameters", st.p, "(n_parameters,)");
    root.write_vector("state", u, "(n_states,)", "the equilibrium");
    analyse::Matrix values(s.values.size(), 2);
    for (int k = 0; k < s.values.size(); ++k) values.row(k) << s.values[k].real(), s.values[k].imag();
    root.write_matrix("eigenvalues", values, "(n_modes, 2)", "real and imaginary parts [1/s]");
    root.write_matrix("vectors_real", s.vectors.real(), "(n_states, n_modes)", "mode shapes, real parts");
    root.write_matrix("vectors_imag", s.vectors.imag(), "(n_states, n_modes)", "mode shapes, imaginary parts");
  });
  outputs.commit();
  spdlog::info("wrote {}, {} and {}", csv.string(), (st.dir / "equilibrium_state.csv").string(), h5.string());
}

/// `simulate`: a time simulation from the equilibrium perturbed along a mode, classified,
/// as simulate.csv (the signal) and simulate.h5 (every state).
void run_simulate(const Common& c, SimulateOptions so, const Setup& st) {
  const analyse::System& system = st.system();
  const stages::LoadedSystem& ls = st.ls;
  const Vector& u = st.u;
  const Vector& p = st.p;
  const std::unique_ptr<analyse::System> stabilised = ls.simulation_system ? ls.simulation_system() : nullptr;
  const analyse::System& integ = stabilised ? *stabilised : system;
  if (!stabilised && !system.identity_mass() && system.finite_eigenvalue_count() >= 0)
    throw input_error(
        "--system {}: an index-3 system without a stabilised form cannot be integrated; "
        "use a model.h5 (GGL form) or an ODE demo",
        c.system);
  // 4. The mode to perturb along: the rightmost of at least --min-frequency (the spectrum
  // is sorted), scaled so that its largest motion is --amplitude.
  const analyse::Spectrum s = modes(st);
  if (s.values.size() == 0) throw numerical_error("simulate: the equilibrium has no finite eigenvalue to perturb");
  const auto diff = analyse::differential_components(system, u, p);
  int mode = -1;
  for (int k = 0; k < s.values.size() && mode < 0; ++k)
    if (std::abs(s.values[k].imag()) / (2 * M_PI) >= so.min_frequency) mode = k;
  if (mode < 0)
    throw input_error("--min-frequency {}: no mode of the equilibrium has that frequency or more", so.min_frequency);
  analyse::CVector q = s.vectors.col(mode);
  int signal = std::max(0, dominant_motion(st, diff, q));
  // Phase and scale: the dominant motion real and positive, the solver's phase choice gone.
  const double motion = std::abs(q[signal]);
  q *= motion > 0 ? std::conj(q[signal]) / (motion * motion) : 1.0 / q.cwiseAbs().maxCoeff();
  if (!so.signal.empty()) {
    const auto it = std::find(ls.state_names.begin(), ls.state_names.end(), so.signal);
    if (it == ls.state_names.end()) throw unknown_state(ls, so.signal);
    signal = static_cast<int>(it - ls.state_names.begin());
  }
  Vector u0 = Vector::Zero(integ.dimension()), up0 = Vector::Zero(integ.dimension());
  u0.head(u.size()) = u + so.amplitude * q.real();
  up0.head(u.size()) = so.amplitude * (s.values[mode] * q).real();
  for (const auto& [state, rate] : ls.simulation_rates) u0[rate] = up0[state];  // s' = w_s
  // On the constraints exactly (the mode meets them to first order: IDA failed at t = 0 from
  // an amplitude of 3e-3 rad on), with the rates its differential equations give there.
  if (!integ.identity_mass()) {
    Vector reference = Vector::Zero(integ.dimension());
    reference.head(u.size()) = u;
    const int iterations = analyse::project_onto_constraints(integ, u0, p, &reference);
    if (iterations > 0) {
      up0 = analyse::derivative_guess(integ, u0, p);
      spdlog::debug("simulate: the perturbed start put on the constraints in {} Gauss-Newton iterations", iterations);
    }
  }
  if (so.dt == 0.0) {
    // Enough samples to see the perturbed mode's cycles (and classify them).
    const double f = std::abs(s.values[mode].imag()) / (2 * M_PI);
    so.dt = std::min({0.01, f > 0 ? 1.0 / (20.0 * f) : 0.01, so.t_end / 10.0});
    spdlog::info("output every {:.4g} s ({})", so.dt,
                 f > 0 ? fmt::format("20 samples per period of the perturbed mode, {:.4g} Hz", f)
                       : std::string("the perturbed mode is real"));
  }
  // A verdict needs samples: --dt 1 over --t-end 1 (two samples) was called "marginal", and
  // --dt 0.25 on a 4.85 Hz mode aliased it to 0 Hz, each with exit 0.
  {
    const double f = std::abs(s.values[mode].imag()) / (2 * M_PI);
    const double samples = so.t_end / so.dt;
    if (samples < 10.0)
      throw io::usage_error(
          "--dt {:g} with --t-end {:g}: {:.3g} intervals; expected at least 10 to classify the motion", so.dt, so.t_end,
          samples);
    if (f > 0 && so.dt > 0.25 / f)
      throw input_error(
          "--dt {:g}: the perturbed mode ({:.4g} Hz) would be sampled {:.3g} times per period and alias; expected "
          "--dt at most a quarter of its period, {:.3g} s (the default gives 20 samples per period)",
          so.dt, f, 1.0 / (f * so.dt), 0.25 / f);
    if (f > 0 && so.dt > 0.1 / f)
      spdlog::warn(
          "--dt {:g}: {:.3g} samples per period of the perturbed mode ({:.4g} Hz); its growth and amplitude "
          "are estimated coarsely (10 or more resolve them)",
          so.dt, 1.0 / (f * so.dt), f);
  }
  // 5. The run. Every output goes to the classifier; every k-th is kept for the files, so
  // that memory and files stay bounded however long the run (--samples).
  analyse::SimulationOptions sim_options;
  sim_options.t_end = so.t_end;
  sim_options.output_interval = so.dt;
  sim_options.rtol = so.rtol;
  sim_options.max_order = so.max_order;
  io::Progress progress("simulation", 1000);
  sim_options.progress = [&](double t) { progress.update(static_cast<std::uint64_t>(1000 * t / so.t_end)); };
  const std::size_t n_outputs = analyse::output_count(sim_options);
  const std::size_t stride =
      (n_outputs + static_cast<std::size_t>(so.samples) - 1) / static_cast<std::size_t>(so.samples);
  analyse::StreamingClassifier classifier(n_outputs, u[signal]);
  analyse::Trajectory kept;
  std::size_t index = 0;
  sim_options.keep_states = false;
  sim_options.on_output = [&](double t, const Vector& x) {
    classifier.add(t, x[signal]);
    if (index++ % stride == 0 || index == n_outputs) {
      kept.t.push_back(t);
      kept.u.push_back(x);
    }
  };
  if (stride > 1) {
    spdlog::info("{} outputs: every {}th written ({} samples, --samples {})", n_outputs, stride,
                 (n_outputs + stride - 1) / stride, so.samples);
  }
  analyse::Trajectory run = analyse::simulate(integ, u0, up0, p, sim_options);
  run.t = std::move(kept.t);
  run.u = std::move(kept.u);
  progress.finish();
  analyse::Classification cl = classifier.result();
  // A bounded, steady motion from an equilibrium whose perturbed mode grows (linear theory:
  // at least four times over the run) is a limit cycle the start was near, not a neutral
  // mode ("marginal" had been said of three stable cycles of the castering wheel).
  if (cl.behaviour == analyse::Behaviour::marginal && cl.settled && std::isfinite(cl.frequency_hz) &&
      s.values[mode].real() * so.t_end > std::log(4.0))
    cl.behaviour = analyse::Behaviour::limit_cycle;
  // The amplitude in the signal's units, an Euler parameter also as the rotation simulate.csv
  // shows (the summary gave 0.0272 where the table peaked at 3.1 deg); the frequency only
  // where the last fifth of the run holds enough cycles to measure it (it said "0 Hz" of a
  // pendulum swinging at 0.69 Hz).
  const int e0 = ls.euler_scalar_of(signal);
  const std::string amplitude =
      e0 >= 0 ? fmt::format("{:.3g} (Euler parameter: {:.3g} deg)", cl.amplitude, 2.0 * cl.amplitude * 180.0 / M_PI)
              : fmt::format("{:.3g}", cl.amplitude);
  const std::string frequency =
      std::isnan(cl.frequency_hz) ? std::string("frequency not measured: fewer than 3 zero crossings in the last fifth")
                                  : fmt::format("{:.4g} Hz", cl.frequency_hz);
  spdlog::info(
      "simulation: {} steps ({} residuals, {} Jacobians) in {:.3f} s; perturbed mode {:.6g}{:+.6g}i (rightmost "
      "{:.6g}{:+.6g}i); "
      "signal {}: {} (growth {:.3g}, amplitude {}, {})",
      run.steps, run.residual_evaluations, run.jacobian_evaluations, run.seconds, s.values[mode].real(),
      s.values[mode].imag(), s.values[0].real(), s.values[0].imag(), ls.state_names[signal],
      analyse::describe(cl.behaviour), cl.growth, amplitude, frequency);
  // 6. Files: simulate.csv and simulate.h5 appear together. An Euler parameter is written
  // as the rotation it stands for, in degrees (what an engineer reads off a yaw trace);
  // simulate.h5 keeps the states themselves.
  const std::filesystem::path csv = st.dir / "simulate.csv";
  io::OutputSet outputs;
  io::write_text_file(outputs.add(csv), [&](std::ostream& f) {
    f << "t," << (e0 >= 0 ? ls.motion_label(signal) + " [deg]" : ls.state_names[signal]) << "\n";
    for (std::size_t i = 0; i < run.t.size(); ++i) {
      const double value = e0 >= 0 ? 2.0 * std::atan2(run.u[i][signal], run.u[i][e0]) * 180.0 / M_PI : run.u[i][signal];
      f << fmt::format("{:.9g},{:.12g}\n", run.t[i], value);
    }
    f << fmt::format("# {} growth={:.6g} amplitude={:.6g} frequency_hz={:.6g}\n", analyse::describe(cl.behaviour),
                     cl.growth, cl.amplitude, cl.frequency_hz);
  });
  // The whole history, every state, in HDF5 (schema shimmy.simulation, docs/schema.md).
  const std::filesystem::path h5 = st.dir / "simulate.h5";
  io::h5::write_file(outputs.add(h5), [&](io::h5::Group& root) {
    io::Provenance pv = provenance(
        c, "simulate",
        fmt::format("t_end = {}\ndt = {}\namplitude = {}\nsamples = {}\n", so.t_end, so.dt, so.amplitude, so.samples));
    pv.schema = "shimmy.simulation";
    io::write_provenance(root, pv);
    analyse::Matrix hist(run.t.size(), integ.dimension());
    for (std::size_t i = 0; i < run.t.size(); ++i) hist.row(i) = run.u[i].transpose();
    root.write_vector("t", Eigen::Map<const Vector>(run.t.data(), run.t.size()), "(n_t,)", "time [s]");
    root.write_matrix("u", hist, "(n_t, n_states)", "state history");
    std::vector<std::string> names = ls.state_names;
    for (int i = static_cast<int>(names.size()); i < integ.dimension(); ++i) names.push_back(fmt::format("aux{}", i));
    root.write_strings("state_names", names);
    root.set_attribute("signal", ls.state_names[signal]);
    root.set_attribute("behaviour", std::string(analyse::describe(cl.behaviour)));
    root.set_attribute("growth", cl.growth);
    root.set_attribute("amplitude", cl.amplitude);
    root.set_attribute("frequency_hz", cl.frequency_hz);
  });
  outputs.commit();
  spdlog::info("wrote {} and {}", csv.string(), h5.string());
  // 7. Pictures.
  plot(c, csv, "--history");
}

/// The second parameter of a curve run: its index and range, checked before any work.
struct SecondParameter {
  int index = -1;
  double lo = NAN, hi = NAN;
};

SecondParameter second_parameter(const analyse::System& system, const ContinueOptions& o, int first) {
  SecondParameter s;
  s.index = system.parameter_index(o.second);
  if (s.index == first) throw io::usage_error("--second {}: must differ from --parameter", o.second);
  std::tie(s.lo, s.hi) = parse_range(o.second_range);
  for (double v : o.at_second)
    if (!std::isfinite(v) || v < s.lo || v > s.hi)
      throw io::usage_error("--at-second {}: expected finite values inside --second-range {}", v, o.second_range);
  for (std::size_t k = 0; k < o.at_second.size(); ++k)
    for (std::size_t l = 0; l < k; ++l)
      if (o.at_second[k] == o.at_second[l])
        throw io::usage_error("--at-second {}: listed twice (expected each value once)", o.at_second[k]);
  return s;
}

/// The threads of the curves: one when the BLAS library cannot be called from several
/// threads at once (io/blas.h), whatever was asked.
int curve_threads(int requested) {
  const int threads = analyse::thread_count(requested, 1 << 20);
  if (threads > 1 && !io::blas_is_thread_safe()) {
    spdlog::warn(
        "the BLAS library ({}) is not safe to call from several threads at once: the curves are continued on one "
        "thread (scripts/install-deps.sh installs libopenblas0-pthread, which is)",
        io::blas_configuration());
    return 1;
  }
  return threads;
}

/// The Hopf or fold curves in (first, second) from every located point of `want` on the
/// branch, in both directions: independent jobs, each started as soon as the branch has
/// located its point (so that the curves of the first Hopf point run while the branch goes
/// on), and reported in the order of the points whatever the number of threads.
class CurveJobs {
 public:
  CurveJobs(const analyse::System& system, analyse::PointType want, int k, const SecondParameter& second,
            const ContinueOptions& o, const analyse::BranchOptions& bo, const analyse::EigenOptions& eo)
      : system_(system),
        want_(want),
        k_(k),
        second_(second),
        o_(o),
        bo_(bo),
        eo_(eo),
        threads_(curve_threads(o.jobs)),
        pool_(threads_, working_heap_bytes(system)) {}

  /// Queues the two curves of a located point of the wanted type, the longer first when
  /// several threads share them (estimated along the start tangent; the results are the
  /// same). Their start is computed here, once for both. From the branch's thread, or from
  /// the one that located the point.
  void add(const analyse::SpecialPoint& sp) {
    if (sp.type != want_ || !sp.located) return;
    // A start that fails fails both curves, in their jobs, as a curve's own start would.
    auto start = std::make_shared<analyse::CurveStart>();
    std::exception_ptr failed;
    std::pair<double, double> reach{0.0, 0.0};
    try {
      *start = analyse::curve_start(system_, sp, k_, second_.index, options_for(+1));
      reach = analyse::curve_reach(*start, options_for(+1));
    } catch (...) {
      failed = std::current_exception();
    }
    const std::scoped_lock lock(adding_);
    for (int direction : {+1, -1}) {
      points_.push_back(sp.index);
      starts_.push_back(sp.p[k_]);
      directions_.push_back(direction);
      curves_.push_back(std::make_unique<analyse::Branch>());
      analyse::Branch* out = curves_.back().get();
      pool_.submit(
          [this, start, failed, direction, out] {
            if (failed) std::rethrow_exception(failed);
            analyse::CurveOptions co = options_for(direction);
            // Between its points a curve runs the branch's spectra and Hopf locations that
            // are waiting: the branch, on the critical path, then waits for none of them.
            if (threads_ > 1) co.after_point = [this] { pool_.run_urgent(); };
            *out = analyse::continue_curve(system_, *start, co);
          },
          direction > 0 ? reach.first : reach.second);
    }
  }

  /// Whether the pool has a worker beside the branch's thread, for the branch's Hopf
  /// locations (BranchOptions::defer).
  [[nodiscard]] bool has_workers() const { return threads_ > 1; }
  /// A Hopf point's location for a worker, before any curve (the curves start from it).
  void defer(std::function<void()> task) { pool_.submit(std::move(task), std::numeric_limits<double>::infinity()); }

  /// After the branch: the remaining curves on every thread, then their summaries.
  std::vector<analyse::Branch> finish() {
    const std::size_t threads = std::min<std::size_t>(threads_, curves_.size());
    if (!curves_.empty())
      spdlog::info("continuing {} {} curves on {} thread{}", curves_.size(), analyse::describe(want_), threads,
                   threads == 1 ? "" : "s");
    pool_.finish();
    // In the order of the points along the branch (they may have been located on other
    // threads, and added in another order), each point's +1 curve first.
    std::vector<std::size_t> order(curves_.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return points_[a] < points_[b]; });
    std::vector<analyse::Branch> curves;
    curves.reserve(curves_.size());
    for (const std::size_t i : order) {
      const analyse::Branch& cb = *curves_[i];
      spdlog::info("{} curve from {} = {:.6g}, direction {:+d}: {} points ({}), {} special points, {:.2f} s",
                   analyse::describe(want_), o_.parameter, starts_[i], directions_[i], cb.u.size(),
                   analyse::describe(cb.stop_reason), cb.special.size(), cb.seconds);
      log_special(cb);
      if (cb.unlocated_requests > 0)
        spdlog::warn("  {} of the --at-second points on this curve could not be located (Newton failed there)",
                     cb.unlocated_requests);
      curves.push_back(std::move(*curves_[i]));
    }
    if (curves.empty())
      spdlog::warn("no located {} point on the branch: no curves to continue", analyse::describe(want_));
    return curves;
  }

 private:
  [[nodiscard]] analyse::CurveOptions options_for(int direction) const {
    analyse::CurveOptions co;
    co.continuation = bo_.continuation;
    // Curve steps are fractions of the parameters' ranges (CurveOptions).
    const double range = bo_.continuation.parameter_max - bo_.continuation.parameter_min;
    const analyse::ContinuationOptions defaults = analyse::curve_steps();
    co.continuation.initial_step = o_.step > 0 ? o_.step / range : defaults.initial_step;
    co.continuation.max_step = o_.max_step > 0 ? o_.max_step / range : defaults.max_step;
    co.continuation.min_step = std::min(o_.min_step, 1e-3 * co.continuation.initial_step);
    co.continuation.max_turn = defaults.max_turn;
    co.continuation.direction = direction;
    // The curves stay in the first parameter's range of the one-parameter run.
    co.continuation.parameter_min = bo_.continuation.parameter_min;
    co.continuation.parameter_max = bo_.continuation.parameter_max;
    co.second_min = second_.lo;
    co.second_max = second_.hi;
    co.second_values = o_.at_second;
    co.eigen = eo_;
    return co;
  }

  const analyse::System& system_;
  analyse::PointType want_;
  int k_;
  SecondParameter second_;
  const ContinueOptions& o_;
  analyse::BranchOptions bo_;  // a copy: the caller's carries the callback into this
  analyse::EigenOptions eo_;
  int threads_;
  // Written by `add` under `adding_` until the branch has returned; each job writes only
  // its own Branch.
  std::mutex adding_;
  std::vector<int> points_;  // the point's index on the branch
  std::vector<double> starts_;
  std::vector<int> directions_;
  std::vector<std::unique_ptr<analyse::Branch>> curves_;
  analyse::JobPool pool_;  // last: joined before the members its jobs use go
};

/// `continue`, `hopf-curve`, `fold-curve`: the branch of equilibria in one parameter (and
/// the curves of its Hopf points or folds in two), as <sub>.h5 with its tables.
void run_continuation(const Common& c, const ContinueOptions& o, const std::string& sub, const Setup& st) {
  const analyse::System& system = st.system();
  const int k = system.parameter_index(o.parameter);
  const bool curves_wanted = sub != "continue";
  const SecondParameter second = curves_wanted ? second_parameter(system, o, k) : SecondParameter{};
  // 4. The branch.
  io::Progress progress(fmt::format("continuation in {}", o.parameter), 1000);
  analyse::BranchOptions bo = branch_options(c, o, st.p[k], progress);
  // 5. The curves, each from its point as the branch locates it.
  const analyse::PointType want = sub == "hopf-curve" ? analyse::PointType::hopf : analyse::PointType::fold;
  std::optional<CurveJobs> jobs;
  if (curves_wanted) {
    jobs.emplace(system, want, k, second, o, bo, st.eo);
    bo.located = [&jobs](const analyse::SpecialPoint& sp) { jobs->add(sp); };
    // Hopf points are located on the worker while the branch goes on (the first one long
    // before the branch ends); only where there is a worker.
    if (jobs->has_workers()) bo.defer = [&jobs](std::function<void()> task) { jobs->defer(std::move(task)); };
  }
  analyse::Branch branch = analyse::continue_equilibria(system, st.u, st.p, k, bo);
  progress.finish();
  spdlog::info("equilibria: {} points from {} = {:.6g} to {:.6g} in {:.3f} s ({}); {} special points", branch.u.size(),
               o.parameter, branch.p.front()[k], branch.p.back()[k], branch.seconds,
               analyse::describe(branch.stop_reason), branch.special.size());
  // A Hopf point on an equilibrium where a tire has no slip: its l1 is that of the rounding
  // of the slip law's |alpha| (the castering wheel's l1 halved with twice the load, and its
  // limit cycle grows in proportion to V - V_c, not as the square root that l1 implies).
  if (st.ls.tires_at_zero_slip)
    for (analyse::SpecialPoint& sp : branch.special)
      if (sp.located && sp.type == analyse::PointType::hopf && std::isfinite(sp.l1))
        if (const auto tires = st.ls.tires_at_zero_slip(sp.u, sp.p); !tires.empty())
          sp.note = fmt::format(
              "{}l1 measures the rounding of |slip| of tire{} '{}', at zero slip, where the slip law's alpha |alpha| "
              "is not smooth: its sign gives the criticality, its magnitude is not the tire's",
              sp.note.empty() ? "" : sp.note + "; ", tires.size() == 1 ? "" : "s", fmt::join(tires, "', '"));
  log_special(branch);
  const std::vector<analyse::Branch> curves = jobs ? jobs->finish() : std::vector<analyse::Branch>{};
  // 6. Files: the branch file and its tables appear together.
  std::vector<analyse::NamedBranch> named{{"equilibria", &branch}};
  for (std::size_t i = 0; i < curves.size(); ++i)
    named.push_back({fmt::format("{}_{}", want == analyse::PointType::hopf ? "hopf" : "fold", i + 1), &curves[i]});
  const std::filesystem::path h5 = st.dir / (sub + ".h5");
  const std::filesystem::path csv = st.dir / (sub + "_special_points.csv");
  std::string options = fmt::format("parameter = \"{}\"\nto = {}\n", o.parameter, o.to);
  if (curves_wanted)
    options += fmt::format("second = \"{}\"\nsecond_range = \"{}\"\nat_second = [{}]\n", o.second, o.second_range,
                           fmt::join(o.at_second, ", "));
  analyse::BranchLabels labels{st.ls.state_names, st.ls.parameter_units};
  if (labels.parameter_units.size() != system.parameter_names().size()) labels.parameter_units.clear();
  io::OutputSet outputs;
  analyse::write_branch_file(outputs, h5, named, provenance(c, sub, options), labels);
  analyse::write_special_points_csv(outputs, csv, named);
  if (!curves_wanted) {
    outputs.commit();
    spdlog::info("wrote {} and {}", h5.string(), csv.string());
  } else {
    // The boundary itself as a table: every curve point in the two parameters.
    const std::filesystem::path points = st.dir / (sub + "_points.csv");
    const std::vector<std::string>& pn = system.parameter_names();
    io::write_text_file(outputs.add(points), [&](std::ostream& f) {
      f << fmt::format("curve,point,{},{},omega,frequency_hz,l1\n", pn[k], pn[second.index]);
      for (std::size_t i = 0; i < curves.size(); ++i)
        for (std::size_t j = 0; j < curves[i].p.size(); ++j) {
          const double w = j < curves[i].omega.size() ? curves[i].omega[j] : std::numeric_limits<double>::quiet_NaN();
          const double l1 = j < curves[i].l1.size() ? curves[i].l1[j] : std::numeric_limits<double>::quiet_NaN();
          f << fmt::format("{},{},{:.12g},{:.12g},{:.12g},{:.12g},{:.6g}\n", named[i + 1].name, j, curves[i].p[j][k],
                           curves[i].p[j][second.index], w, w / (2 * M_PI), l1);
        }
    });
    outputs.commit();
    spdlog::info("wrote {}, {} and {}", h5.string(), csv.string(), points.string());
  }
  // 7. Pictures.
  plot(c, h5);
}

}  // namespace

int main(int argc, char** argv) {
  io::CommandLine app("shimmy-analyse: equilibria, stability, continuation and Hopf curves", "shimmy-analyse",
                      "  shimmy-analyse equilibrium --system demo:lorenz --set rho=28 -o out\n"
                      "  shimmy-analyse continue --system demo:ab --set B=14 --parameter D --to 0.4 -o out --plot\n"
                      "  shimmy-analyse hopf-curve --system demo:ab --parameter D --to 0.2 --second B "
                      "--second-range 10:30 -o out\n",
                      io::MallocSetup::in_process);  // curves free and allocate the same buffers
  app.require_subcommand();
  Common c;
  ContinueOptions o;

  const io::Command eq = app.subcommand("equilibrium", "Steady state and its linear modes (frequency, damping ratio)");
  add_system_options(eq, c);
  const io::Command cont =
      app.subcommand("continue", "One-parameter continuation with Hopf/fold/branch-point detection");
  add_system_options(cont, c);
  add_continue_options(cont, o, false);
  const io::Command hopf = app.subcommand("hopf-curve", "Hopf points in one parameter, then their curves in two");
  add_system_options(hopf, c);
  add_continue_options(hopf, o, true);
  SimulateOptions so;
  io::Command sim =
      app.subcommand("simulate", "Time simulation from the equilibrium, perturbed along its rightmost mode");
  add_system_options(sim, c);
  sim.option("--t-end", so.t_end, "End time [s] (default 10)").in_range(1e-9, 1e7);
  sim.option("--dt", so.dt,
             "Output interval [s], at most --t-end / 10 (default: 20 samples per period of the perturbed mode, at "
             "most 0.01 s)")
      .in_range(1e-12, 1e6);
  sim.option("--amplitude", so.amplitude,
             "Perturbation along the mode: its largest motion, m or Euler parameter (default 1e-6; the start is put "
             "on the joints' constraints)")
      .positive();
  sim.option("--max-order", so.max_order,
             "Highest BDF order, 1 to 5 (default 5; 2 steps over a flexible body's lightly damped kHz modes)")
      .in_range(1, 5);
  sim.option("--min-frequency", so.min_frequency,
             "Perturb the rightmost mode of at least this frequency [Hz] (default 0: the rightmost)")
      .in_range(0.0, 1e12);
  sim.option("--signal", so.signal, "State whose history is classified (default: the mode's largest)");
  sim.option("--rtol", so.rtol, "Relative tolerance of the integrator (default 1e-7)").in_range(1e-14, 1e-2);
  sim.option("--samples", so.samples,
             "Most samples written to simulate.csv and simulate.h5: beyond it, every k-th output (the "
             "classification still sees every output; default 20000)")
      .in_range(10, 1e7);
  const io::Command fold = app.subcommand("fold-curve", "Folds in one parameter, then their curves in two");
  add_system_options(fold, c);
  add_continue_options(fold, o, true);

  return app.run(argc, argv, [&] {
    // Options that need no system, checked before any work; then the subcommand.
    if (sim.chosen()) validate(so);
    if (cont.chosen() || hopf.chosen() || fold.chosen()) validate(o);
    // It had drawn nothing, without a word.
    if (eq.chosen() && c.plot)
      throw io::usage_error(
          "--plot: equilibrium draws no picture (its modes are in equilibrium_modes.csv; continue --plot draws their "
          "eigenvalue traces along a branch)");
    const bool continuation = cont.chosen() || hopf.chosen() || fold.chosen();
    const Setup st = set_up(c, [&](const stages::LoadedSystem& ls, const Vector& p) {
      if (sim.chosen() && !so.signal.empty() &&
          std::find(ls.state_names.begin(), ls.state_names.end(), so.signal) == ls.state_names.end())
        throw unknown_state(ls, so.signal);
      if (!continuation) return;
      const analyse::System& system = *ls.system;
      const int k = stages::named_parameter(system, o.parameter, "--parameter " + o.parameter);
      ls.check_parameter(k, p[k], fmt::format("--parameter {} (its starting value)", o.parameter));
      ls.check_parameter(k, o.to, fmt::format("--to {:g}", o.to));
      if (!cont.chosen()) {
        const auto [lo, hi] = parse_range(o.second_range);
        const int j = stages::named_parameter(system, o.second, "--second " + o.second);
        ls.check_parameter(j, lo, "--second-range " + o.second_range);
        ls.check_parameter(j, hi, "--second-range " + o.second_range);
      }
    });
    if (eq.chosen()) return run_equilibrium(c, st);
    if (sim.chosen()) return run_simulate(c, so, st);
    run_continuation(c, o, cont.chosen() ? "continue" : hopf.chosen() ? "hopf-curve" : "fold-curve", st);
  });
}
