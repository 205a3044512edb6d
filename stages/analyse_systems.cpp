#include "stages/analyse_systems.h"

#include "io/cli.h"
#include "io/error.h"
#include "io/spelling.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace shimmy::stages {

using analyse::Vector;

std::vector<std::string> demo_names() {
  return {"demo:ab", "demo:lorenz", "demo:brusselator[:N]", "demo:pendulum", "demo:pendulum-dae"};
}

LoadedSystem load_system(const std::string& spec) {
  LoadedSystem s;
  if (spec.rfind("demo:", 0) == 0) {
    s = load_demo(spec);
  } else {
    if (!std::filesystem::exists(spec))
      throw input_error("--system {}: no such file (expected a model.h5 from shimmy-assemble or one of {})", spec,
                        fmt::join(demo_names(), ", "));
    // A model file given for its model.h5: said so ("not an HDF5 file" named no way on).
    const std::string ext = std::filesystem::path(spec).extension().string();
    if (ext == ".toml")
      throw input_error(
          "--system {}: a TOML file; expected a model.h5 (assemble the model file first: shimmy-assemble {} -o "
          "model.h5)",
          spec, spec);
    s = load_multibody(spec);
  }
  if (s.state_names.empty())
    for (int i = 0; i < s.system->dimension(); ++i) s.state_names.push_back(fmt::format("u{}", i));
  return s;
}

void LoadedSystem::check_parameter(int k, double v, const std::string& what) const {
  if (k < 0 || static_cast<std::size_t>(k) >= parameter_ranges.size()) return;
  const ParameterRange& r = parameter_ranges[static_cast<std::size_t>(k)];
  const std::string& name = system->parameter_names().at(static_cast<std::size_t>(k));
  if (v < r.min)
    throw input_error("{}: parameter '{}' = {:g} is below the least value it may take, {:g} ({})", what, name, v, r.min,
                      r.min_reason);
  if (v > r.max)
    throw input_error("{}: parameter '{}' = {:g} is above the largest value it may take, {:g} ({})", what, name, v,
                      r.max, r.max_reason);
}

int named_parameter(const analyse::System& system, const std::string& name, const std::string& what) {
  // A name the system has not is misuse of the command line, as a malformed one is (exit 2;
  // it had exited 1).
  const std::vector<std::string>& names = system.parameter_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    const std::string hint = io::nearest_name(name, names);
    throw io::usage_error("{}: unknown parameter '{}'{}; the system has {}", what, name,
                          hint.empty() ? std::string() : fmt::format(" (did you mean '{}'?)", hint),
                          fmt::join(names, ", "));
  }
  return system.parameter_index(name);
}

void apply_settings(const LoadedSystem& ls, Vector& p, const std::vector<std::string>& settings) {
  const analyse::System& system = *ls.system;
  std::vector<int> seen;
  for (const std::string& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw io::usage_error("--set {}: expected NAME=VALUE", s);
    const std::string name = s.substr(0, eq), value = s.substr(eq + 1);
    const int k = named_parameter(system, name, "--set " + s);
    if (std::find(seen.begin(), seen.end(), k) != seen.end())
      throw io::usage_error("--set {}: parameter '{}' is set twice; expected one --set per parameter", s, name);
    seen.push_back(k);
    double v = 0.0;
    if (const std::string problem = io::read_number(value, v); !problem.empty())
      throw io::usage_error("--set {}: parameter '{}': {}", s, name, problem);
    if (!std::isfinite(v))
      throw io::usage_error("--set {}: expected a finite number for parameter '{}', got '{}'", s, name, value);
    ls.check_parameter(k, v, "--set " + s);
    p[k] = v;
  }
}

}  // namespace shimmy::stages
