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
// Steps: 1. options; 2. the system and its parameters; 3. the equilibrium; 4. the run;
// 5. files; 6. pictures.

#include "analyse/bifurcation.h"
#include "analyse/branch_file.h"
#include "io/cli.h"
#include "io/error.h"
#include "io/progress.h"
#include "stages/analyse_systems.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace {

using namespace shimmy;
using analyse::Vector;

struct Common {
  std::string system = "demo:ab";
  std::vector<std::string> settings;
  std::string output_dir = ".";
  std::string eigen = "auto";
  bool plot = false;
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
};

void add_system_options(CLI::App* app, Common& c) {
  app->add_option("--system", c.system,
                  fmt::format("System: a model.h5 or one of {} (default demo:ab)", fmt::join(stages::demo_names(), ", ")));
  app->add_option("--set", c.settings, "Parameter value NAME=VALUE (repeatable)");
  app->add_option("-o,--output-dir", c.output_dir, "Directory for the outputs (default .)");
  app->add_option("--eigen", c.eigen, "Eigenvalue method: auto, dense or sparse (default auto)")
      ->check(CLI::IsMember({"auto", "dense", "sparse"}));
  app->add_flag("--plot", c.plot, "Also draw the bifurcation diagram and eigenvalue traces (PNG)");
}

void add_continue_options(CLI::App* app, ContinueOptions& o, bool curve) {
  app->add_option("--parameter", o.parameter, "Parameter to continue in")->required();
  app->add_option("--to", o.to, "End value of the parameter")->required();
  app->add_option("--step", o.step, "Initial arclength step (default 1% of the range)")->check(CLI::PositiveNumber);
  app->add_option("--max-step", o.max_step, "Largest arclength step (default 10% of the range)")->check(CLI::PositiveNumber);
  app->add_option("--min-step", o.min_step, "Smallest arclength step (default 1e-8)")->check(CLI::PositiveNumber);
  app->add_option("--max-points", o.max_points, "Largest number of points per branch (default 1000)")
      ->check(CLI::Range(2, 1000000));
  app->add_flag("--no-lyapunov", o.no_lyapunov, "Skip first Lyapunov coefficients at Hopf points");
  app->add_flag("--modes", o.modes, "Store the critical eigenvector (rightmost eigenvalue) at every point");
  if (curve) {
    app->add_option("--second", o.second, "Second parameter of the curves")->required();
    app->add_option("--second-range", o.second_range, "Range LO:HI of the second parameter")->required();
  }
}

analyse::EigenOptions eigen_options(const Common& c) {
  analyse::EigenOptions e;
  e.method = c.eigen == "dense" ? analyse::EigenMethod::dense
             : c.eigen == "sparse" ? analyse::EigenMethod::sparse
                                   : analyse::EigenMethod::automatic;
  return e;
}

std::pair<double, double> parse_range(const std::string& s) {
  const auto colon = s.find(':');
  double lo = NAN, hi = NAN;
  try {
    if (colon != std::string::npos) {
      std::size_t a = 0, b = 0;
      lo = std::stod(s.substr(0, colon), &a);
      hi = std::stod(s.substr(colon + 1), &b);
      if (a != colon || b != s.size() - colon - 1) lo = NAN;
    }
  } catch (const std::exception&) {
    lo = NAN;
  }
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo >= hi)
    throw input_error("--second-range {}: expected LO:HI with finite LO < HI", s);
  return {lo, hi};
}

std::filesystem::path prepare_output_dir(const std::string& dir) {
  const std::filesystem::path p(dir);
  if (!std::filesystem::is_directory(p))
    throw input_error("--output-dir {}: not a directory (create it first)", dir);
  return p;
}

io::Provenance provenance(const Common& c, const std::string& subcommand, const std::string& extra) {
  io::Provenance pv;
  pv.program = "shimmy-analyse";
  if (std::filesystem::exists(c.system)) pv.inputs.push_back(io::hashed_input(c.system));
  std::string options = fmt::format("subcommand = \"{}\"\nsystem = \"{}\"\neigen = \"{}\"\n", subcommand, c.system, c.eigen);
  for (const auto& s : c.settings) options += fmt::format("# set {}\n", s);
  pv.options = options + extra;
  return pv;
}

void plot(const Common& c, const std::filesystem::path& h5) {
  if (!c.plot) return;
  const std::string cmd = fmt::format("'{}' '{}' '{}'", SHIMMY_PYTHON, SHIMMY_PLOT_SCRIPT, h5.string());
  spdlog::info("plotting: {}", cmd);
  if (std::system(cmd.c_str()) != 0)
    throw input_error("plotting {} failed (it needs /usr/bin/python3 with python3-matplotlib and python3-h5py)",
                      h5.string());
}

/// The equilibrium at the given parameters, from the system's starting guess.
Vector equilibrium(const analyse::System& system, Vector u, const Vector& p, const analyse::EigenOptions& eo) {
  const auto r = analyse::solve_equilibrium(system, u, p, {.max_iterations = 50}, analyse::use_sparse(system, eo));
  if (!r.converged)
    throw numerical_error("no equilibrium found from the starting guess (Newton residual {:.3g} after {} iterations)",
                          r.residual_norm, r.iterations);
  return u;
}

void log_special(const analyse::Branch& b) {
  for (const auto& s : b.special) {
    std::string params;
    for (int k : b.free_parameters) params += fmt::format(" {} = {:.10g}", b.parameter_names[k], s.p[k]);
    std::string extra;
    if (s.type == analyse::PointType::hopf)
      extra = fmt::format(", omega = {:.8g} rad/s ({:.6g} Hz), l1 = {:.4g} ({})", s.omega, s.omega / (2 * M_PI), s.l1,
                          std::isnan(s.l1) ? "?" : s.l1 < 0 ? "supercritical" : "subcritical");
    spdlog::info("  {} {}{}{}{}", analyse::label(s.type), analyse::describe(s.type), params, extra,
                 s.note.empty() ? "" : " [" + s.note + "]");
  }
}

analyse::BranchOptions branch_options(const Common& c, const ContinueOptions& o, double from, io::Progress& progress) {
  analyse::BranchOptions bo;
  const double range = std::abs(o.to - from);
  if (range == 0.0) throw input_error("--to {}: equals the starting value of '{}'", o.to, o.parameter);
  bo.continuation.initial_step = o.step > 0 ? o.step : 0.01 * range;
  bo.continuation.max_step = o.max_step > 0 ? o.max_step : 0.1 * range;
  bo.continuation.min_step = o.min_step;
  bo.continuation.max_points = o.max_points;
  bo.continuation.parameter_min = std::min(from, o.to);
  bo.continuation.parameter_max = std::max(from, o.to);
  // Start a little inside the range: the starting value is itself a bound.
  bo.continuation.parameter_min -= 1e-12 * (1 + range);
  bo.continuation.parameter_max += 1e-12 * (1 + range);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"shimmy-analyse: equilibria, stability, continuation and Hopf curves", "shimmy-analyse"};
  io::CommonOptions common;
  io::add_common_options(app, common, "shimmy-analyse",
                         "  shimmy-analyse equilibrium --system demo:lorenz --set rho=28 -o out\n"
                         "  shimmy-analyse continue --system demo:ab --set B=14 --parameter D --to 0.4 -o out --plot\n"
                         "  shimmy-analyse hopf-curve --system demo:ab --parameter D --to 0.2 --second B "
                         "--second-range 10:30 -o out\n");
  app.require_subcommand(1);
  app.fallthrough();  // -q, -v after the subcommand too
  Common c;
  ContinueOptions o;

  CLI::App* eq = app.add_subcommand("equilibrium", "Steady state and its linear modes (frequency, damping ratio)");
  add_system_options(eq, c);
  CLI::App* cont = app.add_subcommand("continue", "One-parameter continuation with Hopf/fold/branch-point detection");
  add_system_options(cont, c);
  add_continue_options(cont, o, false);
  CLI::App* hopf = app.add_subcommand("hopf-curve", "Hopf points in one parameter, then their curves in two");
  add_system_options(hopf, c);
  add_continue_options(hopf, o, true);
  CLI::App* fold = app.add_subcommand("fold-curve", "Folds in one parameter, then their curves in two");
  add_system_options(fold, c);
  add_continue_options(fold, o, true);

  return io::run_stage(app, common, argc, argv, [&] {
    // 1-2. The system and its parameters.
    const std::filesystem::path dir = prepare_output_dir(c.output_dir);
    stages::LoadedSystem ls = stages::load_system(c.system);
    const analyse::System& system = *ls.system;
    Vector p = ls.p0;
    stages::apply_settings(system, p, c.settings);
    const analyse::EigenOptions eo = eigen_options(c);
    spdlog::info("shimmy-analyse: {} ({} states; parameters {})", ls.description, system.dimension(),
                 fmt::join(system.parameter_names(), ", "));
    // 3. The equilibrium.
    const Vector u = equilibrium(system, ls.u0, p, eo);

    if (app.got_subcommand(eq)) {
      analyse::SparseMatrix j;
      system.jacobian(u, p, j, nullptr);
      analyse::EigenOptions e2 = eo;
      if (!analyse::use_sparse(system, eo)) e2.method = analyse::EigenMethod::dense;
      const analyse::Spectrum s =
          analyse::pencil_spectrum(j, system.mass(u, p), system.identity_mass(), system.finite_eigenvalue_count(), e2);
      const std::filesystem::path csv = dir / "equilibrium_modes.csv";
      std::ofstream f(csv);
      f << "mode,real,imag,frequency_hz,damping_ratio\n";
      spdlog::info("equilibrium: |u| = {:.6g}; {} finite eigenvalues{}, {} unstable", u.norm(), s.values.size(),
                   s.complete ? "" : " (nearest the shift)", s.unstable);
      spdlog::info("  {:>4} {:>14} {:>14} {:>14} {:>10}", "mode", "Re", "Im", "f [Hz]", "zeta");
      for (int k = 0; k < s.values.size(); ++k) {
        const auto l = s.values[k];
        if (l.imag() < 0) continue;  // one line per pair
        const double mag = std::abs(l);
        const double fhz = mag / (2 * M_PI), zeta = mag > 0 ? -l.real() / mag : 0.0;
        f << fmt::format("{},{:.12g},{:.12g},{:.12g},{:.12g}\n", k + 1, l.real(), l.imag(), fhz, zeta);
        spdlog::info("  {:4d} {:14.6g} {:14.6g} {:14.6g} {:10.4f}", k + 1, l.real(), l.imag(), fhz, zeta);
      }
      std::ofstream fs(dir / "equilibrium_state.csv");
      fs << "index,value\n";
      for (int i = 0; i < u.size(); ++i) fs << fmt::format("{},{:.15g}\n", i, u[i]);
      spdlog::info("wrote {} and {}", csv.string(), (dir / "equilibrium_state.csv").string());
      return;
    }

    // 4. Continuation.
    const int k = system.parameter_index(o.parameter);
    if (!std::isfinite(o.to)) throw input_error("--to: expected a finite number");
    io::Progress progress(fmt::format("continuation in {}", o.parameter), 1000);
    const analyse::BranchOptions bo = branch_options(c, o, p[k], progress);
    analyse::Branch branch = analyse::continue_equilibria(system, u, p, k, bo);
    progress.finish();
    spdlog::info("equilibria: {} points from {} = {:.6g} to {:.6g} in {:.3f} s ({}); {} special points",
                 branch.u.size(), o.parameter, branch.p.front()[k], branch.p.back()[k], branch.seconds,
                 branch.stop_reason, branch.special.size());
    log_special(branch);

    std::vector<analyse::Branch> curves;
    const std::string sub = app.got_subcommand(cont) ? "continue" : app.got_subcommand(hopf) ? "hopf-curve" : "fold-curve";
    if (sub != "continue") {
      const int k2 = system.parameter_index(o.second);
      if (k2 == k) throw input_error("--second {}: must differ from --parameter", o.second);
      const auto [lo, hi] = parse_range(o.second_range);
      const analyse::PointType want = sub == "hopf-curve" ? analyse::PointType::hopf : analyse::PointType::fold;
      for (const auto& sp : branch.special) {
        if (sp.type != want || !sp.located) continue;
        for (int direction : {+1, -1}) {
          analyse::CurveOptions co;
          co.continuation = bo.continuation;
          co.continuation.direction = direction;
          co.continuation.parameter_min = -INFINITY;
          co.continuation.parameter_max = INFINITY;
          co.second_min = lo;
          co.second_max = hi;
          co.eigen = eo;
          analyse::Branch cb = want == analyse::PointType::hopf ? analyse::continue_hopf_curve(system, sp, k, k2, co)
                                                                : analyse::continue_fold_curve(system, sp, k, k2, co);
          spdlog::info("{} curve from {} = {:.6g}, direction {:+d}: {} points ({}), {} special points",
                       analyse::describe(want), o.parameter, sp.p[k], direction, cb.u.size(), cb.stop_reason,
                       cb.special.size());
          log_special(cb);
          curves.push_back(std::move(cb));
        }
      }
      if (curves.empty())
        spdlog::warn("no located {} point on the branch: no curves to continue", analyse::describe(want));
    }

    // 5. Files.
    std::vector<analyse::NamedBranch> named{{"equilibria", &branch}};
    for (std::size_t i = 0; i < curves.size(); ++i)
      named.push_back({fmt::format("{}_{}", sub == "hopf-curve" ? "hopf" : "fold", i + 1), &curves[i]});
    const std::filesystem::path h5 = dir / (sub + ".h5");
    const std::filesystem::path csv = dir / (sub + "_special_points.csv");
    analyse::write_branch_file(h5, named,
                               provenance(c, sub, fmt::format("parameter = \"{}\"\nto = {}\n", o.parameter, o.to)));
    analyse::write_special_points_csv(csv, named);
    spdlog::info("wrote {} and {}", h5.string(), csv.string());
    // 6. Pictures.
    plot(c, h5);
  });
}
