#pragma once
/// \file An applied load: a global force at marker i's origin and a global torque, each entry
/// a constant or a parameter (the vertical load Fz on an airframe's slider).

#include "assemble/configuration.h"
#include "assemble/element_reader.h"

namespace shimmy::assemble::forces {

struct Applied {
  static constexpr std::string_view name = "applied";

  static void read(ElementReader& r, ForceElement& f) {
    f.force = r.value3_or_zero("force", "N");
    f.torque = r.value3_or_zero("torque", "N m");
  }

  template <typename T>
  static void apply(const Configuration<T>& cfg, const ForceElement& fe, Loads<T>& loads) {
    Point<T> pt;
    V3<T> pos, vel;
    cfg.where(fe.marker_i, pt, pos, vel);
    cfg.add_point(loads, fe.marker_i, pt, eval3<T>(fe.force, cfg.parameters()));
    cfg.add_torque(loads, fe.marker_i, eval3<T>(fe.torque, cfg.parameters()));
  }
};

}  // namespace shimmy::assemble::forces
