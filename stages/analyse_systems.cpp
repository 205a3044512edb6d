#include "stages/analyse_systems.h"

#include "analyse/demos.h"
#include "assemble/model_h5.h"
#include "assemble/multibody.h"
#include "io/error.h"
#include "io/hdf5.h"
#include "io/provenance.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>

namespace shimmy::stages {

using analyse::Vector;

std::vector<std::string> demo_names() {
  return {"demo:ab", "demo:lorenz", "demo:brusselator[:N]", "demo:pendulum", "demo:pendulum-dae"};
}

namespace {

Vector vec(std::initializer_list<double> v) {
  Vector r(v.size());
  int i = 0;
  for (double x : v) r[i++] = x;
  return r;
}

}  // namespace

LoadedSystem load_system(const std::string& spec) {
  using namespace analyse;
  LoadedSystem s;
  if (spec == "demo:ab") {
    s.system = std::make_unique<AutoDiffSystem<demos::AB>>(demos::AB{});
    s.u0 = vec({0, 0});
    s.p0 = vec({0.0, 14.0, 3.0});
    s.description = "AUTO-07p's ab model (2 states)";
  } else if (spec == "demo:lorenz") {
    s.system = std::make_unique<AutoDiffSystem<demos::Lorenz>>(demos::Lorenz{});
    s.u0 = vec({0, 0, 0});
    s.p0 = vec({0.5, 10.0, 8.0 / 3.0});
    s.description = "Lorenz system (3 states)";
  } else if (spec.rfind("demo:brusselator", 0) == 0) {
    int cells = 50;
    if (spec.size() > 16) {
      const std::string n = spec.substr(16);
      if (n.empty() || n[0] != ':' || std::from_chars(n.data() + 1, n.data() + n.size(), cells).ec != std::errc{} ||
          cells < 2 || cells > 100000)
        throw input_error("--system {}: expected demo:brusselator:N with N an integer from 2 to 100000", spec);
    }
    s.system = std::make_unique<AutoDiffSystem<demos::Brusselator>>(demos::Brusselator{.cells = cells});
    const auto p = demos::Brusselator::default_parameters(cells);
    s.p0 = Eigen::Map<const Vector>(p.data(), p.size());
    s.u0.resize(2 * cells);
    for (int i = 0; i < cells; ++i) s.u0.segment(2 * i, 2) << p[1], p[0] / p[1];
    s.description = fmt::format("Brusselator chain of {} cells ({} states, sparse)", cells, 2 * cells);
  } else if (spec == "demo:pendulum") {
    s.system = std::make_unique<AutoDiffSystem<demos::PendulumMinimal>>(demos::PendulumMinimal{});
    s.u0 = vec({0, 0});
    s.p0 = vec({0.0, 2.0, 0.8, 9.81, 0.3, 0.5});
    s.description = "pendulum with cubic velocity damping, minimal coordinates (2 states)";
  } else if (spec == "demo:pendulum-dae") {
    s.system = std::make_unique<AutoDiffSystem<demos::PendulumCartesian>>(demos::PendulumCartesian{});
    s.p0 = vec({0.0, 2.0, 0.8, 9.81, 0.3, 0.5});
    s.u0 = vec({0.0, -0.8, 0.0, 0.0, 2.0 * 9.81 / (2 * 0.8)});
    s.description = "pendulum with cubic velocity damping, Cartesian index-3 DAE (5 states)";
  } else if (spec.rfind("demo:", 0) == 0) {
    throw input_error("--system {}: unknown demo; known: {}", spec, fmt::join(demo_names(), ", "));
  } else {
    if (!std::filesystem::exists(spec))
      throw input_error("--system {}: no such file (expected a model.h5 from shimmy-assemble or one of {})", spec,
                        fmt::join(demo_names(), ", "));
    assemble::Model model = assemble::read_model_h5(spec);
    const std::string name = model.name;
    assemble::Multibody mb(std::move(model));
    const auto u0 = mb.initial_state();
    const auto p0 = mb.model().parameter_values();
    s.u0 = Eigen::Map<const Vector>(u0.data(), u0.size());
    s.p0 = Eigen::Map<const Vector>(p0.data(), p0.size());
    s.description = fmt::format("multibody model '{}' from {} ({} bodies, {} finite eigenvalues)", name, spec,
                                mb.layout().bodies, mb.finite_eigenvalue_count());
    s.state_names = mb.state_names();
    for (const auto& prm : mb.model().parameters) s.parameter_units.push_back(prm.unit);
    s.motion_labels = mb.motion_labels();
    s.euler_scalars = mb.euler_scalars();
    assemble::Multibody stabilized(mb.model(), /*stabilized=*/true);
    for (int c = 0; c < stabilized.layout().curve_coordinates; ++c)
      s.simulation_rates.emplace_back(stabilized.layout().curve(c), stabilized.layout().curve_rate(c));
    s.simulation_system = std::make_unique<AutoDiffSystem<assemble::Multibody>>(std::move(stabilized));
    auto system = std::make_unique<AutoDiffSystem<assemble::Multibody>>(std::move(mb));
    s.check_point = [model = &system->model()](const Vector& u, const Vector& p, std::vector<std::string>& errors,
                                               std::vector<std::string>& warnings) {
      auto r = model->check_point(std::span<const double>(u.data(), static_cast<std::size_t>(u.size())),
                                  std::span<const double>(p.data(), static_cast<std::size_t>(p.size())));
      errors = std::move(r.errors);
      warnings = std::move(r.warnings);
    };
    s.system = std::move(system);
  }
  if (s.state_names.empty())
    for (int i = 0; i < s.system->dimension(); ++i) s.state_names.push_back(fmt::format("u{}", i));
  return s;
}

void apply_settings(const analyse::System& system, Vector& p, const std::vector<std::string>& settings) {
  std::vector<int> seen;
  for (const std::string& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw input_error("--set {}: expected NAME=VALUE", s);
    const std::string name = s.substr(0, eq), value = s.substr(eq + 1);
    const int k = system.parameter_index(name);
    if (std::find(seen.begin(), seen.end(), k) != seen.end())
      throw input_error("--set {}: parameter '{}' is set twice; expected one --set per parameter", s, name);
    seen.push_back(k);
    double v = 0.0;
    const auto r = std::from_chars(value.data(), value.data() + value.size(), v);
    if (r.ec != std::errc{} || r.ptr != value.data() + value.size() || !std::isfinite(v))
      throw input_error("--set {}: expected a finite number for parameter '{}', got '{}'", s, name, value);
    p[k] = v;
  }
}

}  // namespace shimmy::stages
