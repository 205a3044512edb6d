#pragma once
/// \file Every joint kind, by its `type` in model.toml. A kind is a struct (joints/*.h) with
///   name           its type name
///   equations      how many scalar constraint equations it adds
///   coordinates    (optional) how many coordinates of its own it adds (point_on_curve: s)
///   read(r, j)     (optional) its own keys beyond i and j
///   constrain(e)   its equations and reactions, templated on the number type
///   initial_coordinates(cfg, j, s)  (with coordinates) their values at the initial pose
/// A new kind is one new file and one entry in JointKinds.

#include "assemble/joints/driver.h"
#include "assemble/joints/lower_pairs.h"
#include "assemble/joints/planar.h"
#include "assemble/joints/point_on_curve.h"
#include "assemble/kinds.h"

namespace shimmy::assemble {

using JointKinds = Kinds<joints::Fixed, joints::Revolute, joints::Cylindrical, joints::Translational, joints::Spherical,
                         joints::Universal, joints::Driver, joints::PointOnCurve, joints::Planar>;

namespace joints {
template <typename K>
constexpr int coordinates_of() {
  if constexpr (requires { K::coordinates; })
    return K::coordinates;
  else
    return 0;
}
}  // namespace joints

[[nodiscard]] inline int joint_equations(int kind) {
  int n = 0;
  JointKinds::visit(kind, [&](auto k) { n = decltype(k)::type::equations; });
  return n;
}
/// The joint's own coordinates (point_on_curve: 1).
[[nodiscard]] inline int joint_coordinates(int kind) {
  int n = 0;
  JointKinds::visit(kind, [&](auto k) { n = joints::coordinates_of<typename decltype(k)::type>(); });
  return n;
}
[[nodiscard]] inline std::string_view joint_kind_name(int kind) {
  return JointKinds::names[static_cast<std::size_t>(kind)];
}

}  // namespace shimmy::assemble
