#pragma once
/// \file The multibody model as data: parameters, bodies, markers, joints, force elements
/// and tires, with every numeric value either a constant or bound to a named parameter.
/// `model_file.h` reads it from model.toml; `multibody.h` turns it into equations.

#include "assemble/curve.h"
#include "assemble/tires/registry.h"
#include "assemble/value.h"
#include "io/eigen_types.h"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace shimmy::assemble {

/// What a flexible body needs from its modes.h5 (reduce/invariants.h for the definitions),
/// restricted to the kept modes: invariants about the FE origin, modal stiffness, and the
/// mode shapes at the interface masters (3 translation and 3 rotation rows each).
struct FlexibleData {
  std::string file;
  std::string sha256;
  double mass = 0.0;
  Vector3 first_moment = Vector3::Zero();
  Matrix3 inertia = Matrix3::Zero();
  Matrix s_psi, i_psi, m_ee;    // 3 x m, 3 x m, m x m
  std::vector<Matrix3> j1, j2;  // m, m * m (k * m + l)
  std::vector<Matrix> g;        // m of 3 x m
  Vector omega2;                // modal stiffness (mass-normalised modes)
  /// The modal damping ratio of every elastic mode: the model file's `modal_damping`, else
  /// the mode set's own (shimmy-reduce --damping; NaN when its modes' ratios differ).
  double damping_ratio = 0.0;
  std::vector<std::string> interfaces;
  Points master_positions;  // 3 x n_interfaces, body (FE) coordinates
  Matrix psi_masters;       // 6 n_interfaces x m
  /// J(eta)'s six entries t = xx, yy, zz, xy, xz, yz (flexible_inertia.h) as
  /// J0_t + J1_t . eta + eta^T A_t eta: J0_t, J1_t,k (6 x m, t major) and the symmetric A_t
  /// (6 x m x m, t then k major), from inertia, j1 and j2 by prepare_inertia_forms.
  std::array<double, 6> j0_forms{};  // J's entries, symmetrised
  std::vector<double> j1_forms, j2_forms;
  [[nodiscard]] int modes() const { return static_cast<int>(omega2.size()); }
  /// Fills the forms from inertia, j1 and j2 (after any change to them). Each entry is
  /// symmetrised over (r, c) and, for A_t, over (k, l): J2_lk = J2_kl^T for a symmetric mass
  /// matrix, so the forms are J(eta) itself, and its symmetric part whatever the invariants.
  void prepare_inertia_forms();
};

struct Body {
  std::string name;
  std::shared_ptr<const FlexibleData> flexible;  // null for a rigid body
  Value mass;
  Value3 inertia;                             // principal moments about the centre of mass, body axes
  Vector3 position = Vector3::Zero();         // initial centre of mass, global
  Matrix3 orientation = Matrix3::Identity();  // initial body axes (columns) in global
  std::string source;                         // "file:line" of its table, for messages
};

/// A frame fixed to a body (or to ground, body = -1): origin and axes in body coordinates.
struct Marker {
  std::string name;
  int body = -1;
  int interface = -1;                  // flexible bodies: index of the interface master it sits on
  Value3 position;                     // body coordinates (relative to the centre of mass)
  Matrix3 axes = Matrix3::Identity();  // columns x, y, z in body coordinates
  std::string source;
};

/// A joint between markers i and j; what it constrains is its kind's (joints/registry.h).
struct Joint {
  std::string name;
  int kind = -1;  // index into JointKinds
  int marker_i = -1, marker_j = -1;
  int marker_i2 = -1;  // a second marker on body i, for the kinds that need one (point_on_curve)
  Value value;         // a kind's prescribed value (driver: the distance along z_i)
  std::string source;
  /// Number of scalar constraint equations.
  [[nodiscard]] int equations() const;
  /// Number of coordinates of its own (point_on_curve: the position s along its segment).
  [[nodiscard]] int coordinates() const;
};

/// A force element between markers i and j (or at marker i); its law is its kind's
/// (forces/registry.h).
struct ForceElement {
  std::string name;
  int kind = -1;  // index into ForceKinds
  int marker_i = -1, marker_j = -1;
  Value stiffness, damping, preload, free_value;  // linear part: k (x - x0) + c x' + preload
  Curve spring, damper;                           // tabulated: force(deflection), force(velocity)
  Value spring_scale = Value::of(1.0), damper_scale = Value::of(1.0);
  Value3 force, torque;  // applied: global force at marker i's origin and global torque
  std::string source;
};

/// A tire (REFERENCE.md section 4) at a marker whose x axis is the rolling direction and y
/// axis the wheel axle, on a runway z = runway_height moving at `speed` along
/// `runway_direction`. What slips and what relaxes is its model's (tires/registry.h); the
/// lateral-force law, the relaxation and the normal load are common.
struct Tire {
  std::string name;
  int marker = -1;
  Value cornering_stiffness;  // C_Fa [N/rad]
  Value friction;             // mu
  Value relaxation_length;    // sigma [m]
  Value pneumatic_trail;      // r_p [m]
  Value speed;                // V [m/s]
  bool prescribed_load = true;
  Value load;                              // prescribed F_n [N]
  Value radial_stiffness, radial_damping;  // otherwise: F_n = k pen + c pen'
  Vector3 runway_direction = Vector3::UnitX();
  Value runway_height = Value::of(0.0);
  TireModel model;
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
  /// What the reader did that the model file does not say ("file:line: ..."), for the
  /// assembling stage to warn of.
  std::vector<std::string> warnings;

  [[nodiscard]] std::vector<std::string> parameter_names() const;
  [[nodiscard]] std::vector<double> parameter_values() const;
};

}  // namespace shimmy::assemble
