#pragma once
/// \file The multibody model as data: parameters, bodies, markers, joints, force elements
/// and tires, with every numeric value either a constant or bound to a named parameter.
/// `model_file.h` reads it from model.toml; `multibody.h` turns it into equations.

#include "io/eigen_types.h"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace shimmy::assemble {

/// A number in the model: a constant, or the value of parameter `parameter` (scaled).
struct Value {
  double constant = 0.0;
  int parameter = -1;  // index into Model::parameters, -1 for a constant
  double scale = 1.0;  // value = scale * p[parameter]

  [[nodiscard]] static Value of(double v) { return Value{v, -1, 1.0}; }
  template <typename T, typename P>
  [[nodiscard]] T eval(const P& p) const {
    if (parameter < 0) return T(constant);
    return scale * p[parameter];
  }
};
using Value3 = std::array<Value, 3>;

struct Parameter {
  std::string name;
  double value = 0.0;
  std::string unit;
};

/// What a flexible body needs from its modes.h5 (reduce/invariants.h for the definitions),
/// restricted to the kept modes: invariants about the FE origin, modal stiffness, and the
/// mode shapes at the interface masters (3 translation and 3 rotation rows each).
struct FlexibleData {
  std::string file;
  std::string sha256;
  double mass = 0.0;
  Vector3 first_moment = Vector3::Zero();
  Matrix3 inertia = Matrix3::Zero();
  Matrix s_psi, i_psi, m_ee;     // 3 x m, 3 x m, m x m
  std::vector<Matrix3> j1, j2;   // m, m * m (k * m + l)
  std::vector<Matrix> g;         // m of 3 x m
  Vector omega2;                 // modal stiffness (mass-normalised modes)
  double damping_ratio = 0.0;
  std::vector<std::string> interfaces;
  Points master_positions;       // 3 x n_interfaces, body (FE) coordinates
  Matrix psi_masters;            // 6 n_interfaces x m
  [[nodiscard]] int modes() const { return static_cast<int>(omega2.size()); }
};

struct Body {
  std::string name;
  std::shared_ptr<const FlexibleData> flexible;  // null for a rigid body
  Value mass;
  Value3 inertia;  // principal moments about the centre of mass, body axes
  Vector3 position = Vector3::Zero();      // initial centre of mass, global
  Matrix3 orientation = Matrix3::Identity();  // initial body axes (columns) in global
  std::string source;  // "file:line" of its table, for messages
};

/// A frame fixed to a body (or to ground, body = -1): origin and axes in body coordinates.
struct Marker {
  std::string name;
  int body = -1;
  int interface = -1;        // flexible bodies: index of the interface master it sits on
  Value3 position;           // body coordinates (relative to the centre of mass)
  Matrix3 axes = Matrix3::Identity();  // columns x, y, z in body coordinates
  std::string source;
};

enum class JointType { fixed, revolute, cylindrical, translational, spherical, universal, driver, point_on_curve };

struct Joint {
  std::string name;
  JointType type = JointType::revolute;
  int marker_i = -1, marker_j = -1;
  /// point_on_curve: marker j's origin stays on the segment from marker i to marker i2
  /// (both on one body, deforming with it), at the extra coordinate s (0 at i, 1 at i2).
  int marker_i2 = -1;
  Value value;  // driver: prescribed distance of marker j's origin along marker i's z
  std::string source;
  /// Number of scalar constraint equations.
  [[nodiscard]] int equations() const;
};

/// A curve y(x) through points, as a natural cubic spline (C2) with linear extrapolation.
struct Curve {
  std::vector<double> x, y;
  std::vector<double> second;  // spline second derivatives at the knots
  [[nodiscard]] bool empty() const { return x.empty(); }
};
/// Fits the natural spline; x must be strictly increasing with at least 2 points.
void fit(Curve& curve);

enum class ForceType { translational, rotational, applied };

struct ForceElement {
  std::string name;
  ForceType type = ForceType::translational;
  int marker_i = -1, marker_j = -1;
  Value stiffness, damping, preload, free_value;  // linear part: k (x - x0) + c x' + preload
  Curve spring, damper;                          // tabulated: force(deflection), force(velocity)
  Value spring_scale = Value::of(1.0), damper_scale = Value::of(1.0);
  Value3 force, torque;  // applied: global force at marker i's origin and global torque
  std::string source;
};

/// Point-contact tire (REFERENCE.md section 4) at a marker whose x axis is the rolling
/// direction and y axis the wheel axle, on a runway z = 0 moving at `speed` along
/// `runway_direction`.
struct Tire {
  std::string name;
  int marker = -1;
  Value cornering_stiffness;  // C_Fa [N/rad]
  Value friction;             // mu
  Value relaxation_length;    // sigma [m]
  Value pneumatic_trail;      // r_p [m]
  Value speed;                // V [m/s]
  bool prescribed_load = true;
  Value load;                          // prescribed F_n [N]
  Value radial_stiffness, radial_damping;  // otherwise: F_n = k pen + c pen'
  Vector3 runway_direction = Vector3::UnitX();
  Value runway_height = Value::of(0.0);  // the runway is the plane z = runway_height
  /// "relaxation" (section 4: the slip of the contact point, relaxed) or "string" (the
  /// straight-tangent approximation of the von Schlippe stretched string: the slip of the
  /// leading contact point, a = contact_half_length ahead, is what relaxes).
  bool string_model = false;
  Value contact_half_length;
  std::string source;
};

struct Model {
  std::string name;
  std::string file;  // where it was read from
  std::vector<Parameter> parameters;
  std::vector<Body> bodies;
  std::vector<Marker> markers;
  std::vector<Joint> joints;
  std::vector<ForceElement> forces;
  std::vector<Tire> tires;
  Vector3 gravity = Vector3::Zero();

  [[nodiscard]] std::vector<std::string> parameter_names() const;
  [[nodiscard]] std::vector<double> parameter_values() const;
};

[[nodiscard]] const char* name_of(JointType type);

}  // namespace shimmy::assemble
