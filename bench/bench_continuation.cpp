// Benchmark of the continuation engine against AUTO-07p (Debian's auto-07p, single thread)
// on the same problems, measured side by side in one run:
//   1. AUTO's `ab` demo, B = 14..18: Hopf and fold values in D against the closed forms;
//   2. the Brusselator chain, n = 100, 200, 400, 800 states, B from 4.5 to 12: the Hopf
//      points found (exact B_k known), and the cost per continuation step, at a small step
//      (AUTO DSMAX = 0.05) and a large one (DSMAX = 0.5).
//
//   bench_continuation [--no-auto] [--max-cells N] [--small-steps]
//
// AUTO runs through bench/auto/run_auto.sh (compiled once per problem, only the run timed).
// --small-steps adds AUTO's DSMAX = 0.05 runs, which take minutes at n = 800.

#include "analyse/bifurcation.h"
#include "analyse/demos.h"
#include "bench/bench_support.h"

#include <fmt/format.h>

#include <cstring>
#include <map>
#include <sstream>

using namespace shimmy;
using namespace shimmy::analyse;

namespace {

struct AutoRun {
  bool ok = false;
  std::vector<std::pair<std::string, double>> special;
  int steps = 0;
  double ms_per_step = 0;
};

AutoRun run_auto(const std::string& args) {
  AutoRun r;
  const std::string cmd = std::string(SHIMMY_SOURCE_DIR) + "/bench/auto/run_auto.sh " + args + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char line[512];
  while (fgets(line, sizeof line, pipe)) {
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "special") {
      std::string type;
      double v = 0;
      in >> type >> v;
      r.special.emplace_back(type, v);
    } else if (key == "steps") {
      in >> r.steps;
    } else if (key == "ms_per_step") {
      in >> r.ms_per_step;
    }
  }
  r.ok = pclose(pipe) == 0 && r.steps > 0;
  return r;
}

Vector vec(std::initializer_list<double> v) {
  Vector r(v.size());
  int i = 0;
  for (double x : v) r[i++] = x;
  return r;
}

double ab_d(double x1, double b) { return x1 * std::exp(-b * x1 / 4.0) / (1.0 - x1); }

void ab_table(bool with_auto) {
  fmt::print("\n== ab model: special points in D (beta = 3) ==\n");
  fmt::print("{:>4} {:>3} {:>18} {:>18} {:>18} {:>10} {:>10}\n", "B", "", "closed form", "shimmy", "AUTO-07p",
             "|shimmy|", "|AUTO|");
  AutoDiffSystem<demos::AB> system(demos::AB{});
  for (double b : {14.0, 15.0, 16.0, 17.0, 18.0}) {
    BranchOptions o;
    o.continuation.max_step = 0.05;
    o.continuation.parameter_max = 0.25;  // AUTO's demo stops at D = 0.25
    const Branch br = continue_equilibria(system, vec({0, 0}), vec({0.0, b, 3.0}), 0, o);
    // Closed forms along the branch (x1 increasing): Hopf roots of B x1^2 - (4+B) x1 + 5,
    // folds of B x1^2 - B x1 + 4.
    std::vector<std::pair<double, std::string>> ref;
    const double dh = std::sqrt((4 + b) * (4 + b) - 20 * b);
    for (double x1 : {((4 + b) - dh) / (2 * b), ((4 + b) + dh) / (2 * b)})
      if (b * x1 * x1 - b * x1 + 4 > 0 && ab_d(x1, b) < 0.25) ref.emplace_back(x1, "HB");
    if (b > 16)
      for (double x1 : {(b - std::sqrt(b * b - 16 * b)) / (2 * b), (b + std::sqrt(b * b - 16 * b)) / (2 * b)})
        if (ab_d(x1, b) < 0.25) ref.emplace_back(x1, "LP");
    std::sort(ref.begin(), ref.end());
    const AutoRun a = with_auto ? run_auto(fmt::format("ab {}", b)) : AutoRun{};
    std::vector<std::pair<std::string, double>> ours;
    for (const auto& s : br.special) ours.emplace_back(label(s.type), s.p[0]);
    for (std::size_t k = 0; k < ref.size(); ++k) {
      const double exact = ab_d(ref[k].first, b);
      auto pick = [&](const std::vector<std::pair<std::string, double>>& v) {
        double best = NAN;
        for (const auto& [t, d] : v)
          if (t == ref[k].second && (std::isnan(best) || std::abs(d - exact) < std::abs(best - exact))) best = d;
        return best;
      };
      const double s = pick(ours), au = pick(a.special);
      fmt::print("{:4.0f} {:>3} {:18.12f} {:18.12f} {:18.12f} {:10.1e} {:10.1e}\n", b, ref[k].second, exact, s, au,
                 std::abs(s - exact), std::abs(au - exact));
    }
  }
}

struct OurRun {
  int steps = 0;
  double ms_per_step = 0;
  std::vector<double> hopf;
};

OurRun ours(int cells, EigenMethod method, int target_steps) {
  AutoDiffSystem<demos::Brusselator> system(demos::Brusselator{.cells = cells});
  const auto pv = demos::Brusselator::default_parameters(cells, 4.5);
  const Vector p = Eigen::Map<const Vector>(pv.data(), pv.size());
  Vector u(2 * cells);
  for (int i = 0; i < cells; ++i) u.segment(2 * i, 2) << p[1], p[0] / p[1];
  BranchOptions o;
  o.eigen.method = method;
  o.lyapunov = false;  // AUTO computes none
  o.continuation.parameter_max = 12.0;
  // Arclength per unit B on this branch (u = A, v = B / A in every cell), in the engine's
  // scaled unknowns (each state over its starting magnitude, at least 1; B in its own
  // units): sqrt(1 + N / (A d_v)^2) with d_v = max(B0 / A, 1). Pick the step for the
  // target count.
  const double d_v = std::max(std::abs(p[0] / p[1]), 1.0);
  const double per_b = std::sqrt(1.0 + cells / (p[1] * p[1] * d_v * d_v));
  o.continuation.max_step = o.continuation.initial_step = 7.5 / target_steps * per_b;
  o.continuation.max_points = 100000;
  const auto t0 = bench::Clock::now();
  const Branch br = continue_equilibria(system, u, p, 0, o);
  OurRun r;
  r.steps = static_cast<int>(br.u.size()) - 1;
  r.ms_per_step = 1e3 * bench::seconds_since(t0) / r.steps;
  for (const auto& s : br.special)
    if (s.type == PointType::hopf) r.hopf.push_back(s.p[0]);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  bool with_auto = true, small_steps = false;
  int max_cells = 400;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--no-auto"))
      with_auto = false;
    else if (!std::strcmp(argv[i], "--small-steps"))
      small_steps = true;
    else if (!std::strcmp(argv[i], "--max-cells") && i + 1 < argc)
      max_cells = std::atoi(argv[++i]);
    else {
      fmt::print(stderr, "usage: bench_continuation [--no-auto] [--max-cells N] [--small-steps]\n");
      return 2;
    }
  }
  ab_table(with_auto);

  fmt::print("\n== Brusselator chain, B from 4.5 to 12: Hopf points found and cost per step ==\n");
  fmt::print("AUTO: DSMAX on its RMS-weighted norm; shimmy: the step for the same number of steps.\n");
  fmt::print("{:>5} {:>6} {:>6} | {:>9} {:>5} {:>9} | {:>9} {:>5} {:>9} | {:>9} {:>5} {:>9} | {:>8} {:>8}\n", "n",
             "DSMAX", "exact", "AUTO ms", "steps", "AUTO HB", "dense ms", "steps", "dense HB", "sparse ms", "steps",
             "sparse HB", "AUTO/dns", "AUTO/spr");
  for (int cells : {50, 100, 200, 400}) {
    if (cells > max_cells) break;
    const auto pv = demos::Brusselator::default_parameters(cells, 4.5);
    int exact = 0;
    double exact_b[64];
    for (int k = 1; k <= cells && exact < 64; ++k) {
      const double bk = demos::Brusselator::hopf_value(k, cells, pv);
      if (bk > 4.5 && bk < 12.0) exact_b[exact++] = bk;
    }
    for (double dsmax : {0.5, 0.05}) {
      if (dsmax == 0.05 && !small_steps && cells > 100) continue;
      const AutoRun a = with_auto ? run_auto(fmt::format("brusselator {} {}", cells, dsmax)) : AutoRun{};
      int auto_hb = 0;
      for (const auto& [t, v] : a.special) auto_hb += t == "HB";
      const int target = a.ok ? a.steps : (dsmax == 0.5 ? 24 : 166);
      const OurRun d = ours(cells, EigenMethod::dense, target);
      const OurRun s = ours(cells, EigenMethod::sparse, target);
      auto err = [&](const OurRun& r) {
        double e = 0;
        for (int k = 0; k < exact; ++k) {
          double best = INFINITY;
          for (double h : r.hopf) best = std::min(best, std::abs(h - exact_b[k]));
          e = std::max(e, best);
        }
        return e;
      };
      fmt::print(
          "{:5d} {:6.2f} {:6d} | {:9.2f} {:5d} {:9d} | {:9.2f} {:5d} {:5d}/{:.0e} | {:9.2f} {:5d} {:5d}/{:.0e} | "
          "{:8.1f} {:8.1f}\n",
          2 * cells, dsmax, exact, a.ms_per_step, a.steps, auto_hb, d.ms_per_step, d.steps,
          static_cast<int>(d.hopf.size()), err(d), s.ms_per_step, s.steps, static_cast<int>(s.hopf.size()), err(s),
          a.ok ? a.ms_per_step / d.ms_per_step : double(NAN), a.ok ? a.ms_per_step / s.ms_per_step : double(NAN));
      std::fflush(stdout);
    }
  }
  fmt::print("\nHB columns: Hopf points found (shimmy: found/max error against the exact B_k).\n");
  return 0;
}
