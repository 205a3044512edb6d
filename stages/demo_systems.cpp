// The built-in demos of shimmy-analyse (--system demo:...): textbook systems with closed
// forms, each an AutoDiffSystem of its own.

#include "analyse/demos.h"
#include "io/error.h"
#include "stages/analyse_systems.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>

namespace shimmy::stages {

using analyse::Vector;

LoadedSystem load_demo(const std::string& spec) {
  using namespace analyse;
  LoadedSystem s;
  if (spec == "demo:ab") {
    s.system = std::make_unique<AutoDiffSystem<demos::AB>>(demos::AB{});
    s.u0 = Vector{{0.0, 0.0}};
    s.p0 = Vector{{0.0, 14.0, 3.0}};
    s.description = "AUTO-07p's ab model (2 states)";
  } else if (spec == "demo:lorenz") {
    s.system = std::make_unique<AutoDiffSystem<demos::Lorenz>>(demos::Lorenz{});
    s.u0 = Vector{{0.0, 0.0, 0.0}};
    s.p0 = Vector{{0.5, 10.0, 8.0 / 3.0}};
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
    s.u0 = Vector{{0.0, 0.0}};
    s.p0 = Vector{{0.0, 2.0, 0.8, 9.81, 0.3, 0.5}};
    s.description = "pendulum with cubic velocity damping, minimal coordinates (2 states)";
  } else if (spec == "demo:pendulum-dae") {
    s.system = std::make_unique<AutoDiffSystem<demos::PendulumCartesian>>(demos::PendulumCartesian{});
    s.p0 = Vector{{0.0, 2.0, 0.8, 9.81, 0.3, 0.5}};
    s.u0 = Vector{{0.0, -0.8, 0.0, 0.0, 2.0 * 9.81 / (2 * 0.8)}};
    s.description = "pendulum with cubic velocity damping, Cartesian index-3 DAE (5 states)";
  } else {
    throw input_error("--system {}: unknown demo; known: {}", spec, fmt::join(demo_names(), ", "));
  }
  return s;
}

}  // namespace shimmy::stages
