#include "stages/analyse_systems.h"

#include "io/error.h"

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

LoadedSystem load_system(const std::string& spec) {
  LoadedSystem s;
  if (spec.rfind("demo:", 0) == 0) {
    s = load_demo(spec);
  } else {
    if (!std::filesystem::exists(spec))
      throw input_error("--system {}: no such file (expected a model.h5 from shimmy-assemble or one of {})", spec,
                        fmt::join(demo_names(), ", "));
    s = load_multibody(spec);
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
