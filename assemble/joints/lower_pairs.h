#pragma once
/// \file The lower pairs and their relatives, each a sequence of the constraint primitives
/// of joints/equations.h between markers i and j (axes: 0 x, 1 y, 2 z):
///   fixed          all six relative motions locked
///   revolute       rotation about the common z axis
///   cylindrical    rotation about and translation along z_i
///   translational  translation along z_i
///   spherical      the origins coincide
///   universal      the origins coincide, z_i stays perpendicular to z_j

#include "assemble/joints/equations.h"

namespace shimmy::assemble::joints {

struct Fixed {
  static constexpr std::string_view name = "fixed";
  static constexpr int equations = 6;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.coincide();
    e.perpendicular(2, 0);
    e.perpendicular(2, 1);
    e.perpendicular(0, 1);
  }
};

struct Revolute {
  static constexpr std::string_view name = "revolute";
  static constexpr int equations = 5;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.coincide();
    e.perpendicular(2, 0);
    e.perpendicular(2, 1);
  }
};

struct Cylindrical {
  static constexpr std::string_view name = "cylindrical";
  static constexpr int equations = 4;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.perpendicular(2, 0);
    e.perpendicular(2, 1);
    e.along(0, T(0.0));
    e.along(1, T(0.0));
  }
};

struct Translational {
  static constexpr std::string_view name = "translational";
  static constexpr int equations = 5;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.perpendicular(2, 0);
    e.perpendicular(2, 1);
    e.along(0, T(0.0));
    e.along(1, T(0.0));
    e.perpendicular(0, 1);
  }
};

struct Spherical {
  static constexpr std::string_view name = "spherical";
  static constexpr int equations = 3;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.coincide();
  }
};

struct Universal {
  static constexpr std::string_view name = "universal";
  static constexpr int equations = 4;
  template <typename T>
  static void constrain(JointEquations<T>& e) {
    e.coincide();
    e.perpendicular(2, 2);
  }
};

}  // namespace shimmy::assemble::joints
