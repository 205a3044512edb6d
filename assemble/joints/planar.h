#pragma once
/// \file A planar joint: marker j's origin stays in the plane through marker i normal to z_i,
/// and body j turns only about that normal (a slider pad on a flat guide):
///   (A_i z) . (P_j - P_i) = 0,  (A_i z) . (A_j x) = 0,  (A_i z) . (A_j y) = 0.
/// Three relative motions stay free: two translations in the plane, one rotation about z_i.

#include "assemble/joints/equations.h"

namespace shimmy::assemble::joints {

struct Planar {
  static constexpr std::string_view name = "planar";
  static constexpr int equations = 3;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.along(2, T(0.0));
    e.perpendicular(2, 0);
    e.perpendicular(2, 1);
  }
};

}  // namespace shimmy::assemble::joints
