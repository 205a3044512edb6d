#include "assemble/model.h"

#include "assemble/joints/registry.h"

namespace shimmy::assemble {

int Joint::equations() const { return joint_equations(kind); }

int Joint::coordinates() const { return joint_coordinates(kind); }

std::vector<std::string> Model::parameter_names() const {
  std::vector<std::string> r;
  for (const auto& p : parameters) r.push_back(p.name);
  return r;
}

std::vector<double> Model::parameter_values() const {
  std::vector<double> r;
  for (const auto& p : parameters) r.push_back(p.value);
  return r;
}

}  // namespace shimmy::assemble
