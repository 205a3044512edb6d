#pragma once
/// \file Rigid-body mass properties of a part from its mass matrix: with R the n_dof x 6
/// rigid-body modes about the origin, R^T M R = [[m I, -m [c]x], [m [c]x, J_O]].

#include "io/eigen_types.h"
#include "mesh/volume_mesh.h"

namespace shimmy::mesh {

struct MassProperties {
  double mass = 0.0;                         ///< [kg]
  Vector3 center_of_mass = Vector3::Zero();  ///< [m]
  Matrix3 inertia = Matrix3::Zero();         ///< about the centre of mass, in part axes [kg m^2]
  Eigen::Matrix<double, 6, 6> rigid_body_mass = Eigen::Matrix<double, 6, 6>::Zero();  ///< R^T M R about the origin
};

/// n_dof x 6 rigid-body modes about the origin: node a gets [I, -[x_a]x].
[[nodiscard]] Matrix rigid_body_modes(const Points& nodes);

/// From a consistent (or any symmetric) mass matrix.
[[nodiscard]] MassProperties mass_properties(const Points& nodes, const SparseMatrix& mass);
/// From a diagonal (lumped) mass.
[[nodiscard]] MassProperties mass_properties(const Points& nodes, const Vector& lumped_mass);

}  // namespace shimmy::mesh
