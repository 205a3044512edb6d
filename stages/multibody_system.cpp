// A model.h5 from shimmy-assemble as the systems shimmy-analyse runs on: the multibody
// model's AutoDiffSystem, and its GGL-stabilised form for time simulation. The model's
// residual templates (assemble/multibody.h) are compiled in plain doubles here, in the AD
// numbers in units of their own (multibody_ad.h).

#include "assemble/budget.h"
#include "assemble/model_h5.h"
#include "assemble/multibody.h"
#include "stages/analyse_systems.h"
#include "stages/multibody_ad.h"

#include <fmt/format.h>

#include <span>

namespace shimmy::stages {

using analyse::Vector;

LoadedSystem load_multibody(const std::string& spec) {
  using namespace analyse;
  LoadedSystem s;
  assemble::Model model = assemble::read_model_h5(spec);
  const std::string name = model.name;
  assemble::Multibody mb(std::move(model));
  const auto u0 = mb.initial_state();
  const auto p0 = mb.model().parameter_values();
  s.u0 = Eigen::Map<const Vector>(u0.data(), u0.size());
  s.p0 = Eigen::Map<const Vector>(p0.data(), p0.size());
  const int finite = mb.finite_eigenvalue_count();  // from the equations' count: negative where they are redundant
  s.description = fmt::format("multibody model '{}' from {} ({} bodies, {})", name, spec, mb.layout().bodies,
                              finite >= 0 ? fmt::format("{} finite eigenvalues", finite)
                                          : std::string("more constraint equations than coordinates"));
  s.state_names = mb.state_names();
  for (const auto& prm : mb.model().parameters) {
    s.parameter_units.push_back(prm.unit);
    s.parameter_ranges.push_back({prm.min, prm.max, prm.min_reason, prm.max_reason});
  }
  s.motion_labels = mb.motion_labels();
  s.euler_scalars = mb.euler_scalars();
  {
    const assemble::Multibody stabilized(mb.model(), /*stabilized=*/true);
    for (int c = 0; c < stabilized.layout().curve_coordinates; ++c)
      s.simulation_rates.emplace_back(stabilized.layout().curve(c), stabilized.layout().curve_rate(c));
  }
  auto system = std::make_unique<AutoDiffSystem<assemble::Multibody>>(std::move(mb));
  s.simulation_system = [model = &system->model()]() -> std::unique_ptr<System> {
    return std::make_unique<AutoDiffSystem<assemble::Multibody>>(assemble::Multibody(model->model(), true));
  };
  s.check_point = [model = &system->model()](const Vector& u, const Vector& p, std::vector<std::string>& errors,
                                             std::vector<std::string>& warnings) {
    auto r = model->check_point(std::span<const double>(u.data(), static_cast<std::size_t>(u.size())),
                                std::span<const double>(p.data(), static_cast<std::size_t>(p.size())));
    errors = std::move(r.errors);
    warnings = std::move(r.warnings);
  };
  s.redundant_constraints = [model = &system->model()](const Vector& u, const Vector& p) {
    return assemble::redundant_joints(*model, std::span<const double>(u.data(), static_cast<std::size_t>(u.size())),
                                      std::span<const double>(p.data(), static_cast<std::size_t>(p.size())));
  };
  s.tires_at_zero_slip = [model = &system->model()](const Vector& u, const Vector& p) {
    return model->tires_at_zero_slip(std::span<const double>(u.data(), static_cast<std::size_t>(u.size())),
                                     std::span<const double>(p.data(), static_cast<std::size_t>(p.size())));
  };
  s.system = std::move(system);
  return s;
}

}  // namespace shimmy::stages
