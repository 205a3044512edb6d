#pragma once
/// \file A driver: marker j's origin held at a prescribed distance along marker i's z axis
/// (a locked shock-absorber stroke, a displacement set by a parameter).

#include "assemble/element_reader.h"
#include "assemble/joints/equations.h"

namespace shimmy::assemble::joints {

struct Driver {
  static constexpr std::string_view name = "driver";
  static constexpr int equations = 1;
  static void read(ElementReader& r, Joint& j) { j.value = r.value("distance", "m", -1e300, 1e300); }
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.along(2, e.joint.value.template eval<T>(e.cfg.parameters()));
  }
};

}  // namespace shimmy::assemble::joints
