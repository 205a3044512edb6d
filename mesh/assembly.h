#pragma once
/// \file Assembly of the global stiffness K and mass M of a solid mesh (linear isotropic
/// elasticity, small strains). DOF numbering: 3 * node + component (x, y, z).

#include "io/eigen_types.h"
#include "mesh/material.h"
#include "mesh/volume_mesh.h"

namespace shimmy::mesh {

struct AssemblyOptions {
  /// Degree of the tetrahedral rule for the Tet10 mass matrix: 5 (14 points) is exact for
  /// straight-sided elements; 2 (4 points) is what CalculiX uses.
  int tet10_mass_degree = 5;
  /// Gauss points per direction for the C3D20R (hex20r) mass matrix: 3 (full, positive
  /// definite, the default) or 2 (reduced, as CalculiX does; singular element mass).
  int hex20r_mass_points = 3;
  /// Show a progress display for large meshes.
  bool progress = true;
};

struct FeMatrices {
  SparseMatrix stiffness;  ///< K, n_dof x n_dof, symmetric, both triangles stored [N/m]
  SparseMatrix mass;       ///< consistent M [kg]; stores only like-component couplings
  /// HRZ-lumped diagonal mass (n_dof): each element's consistent diagonal scaled so the
  /// element's mass is preserved per direction (Hinton, Rock, Zienkiewicz 1976).
  Vector lumped_mass;
};

/// Assembles K, M and the lumped mass. Throws InputError for an inverted or degenerate
/// element (det J <= 0 at an integration point), naming the element and its source file.
[[nodiscard]] FeMatrices assemble(const VolumeMesh& mesh, const Material& material,
                                  const AssemblyOptions& options = {});

/// Per-element quality measures, in block order.
struct ElementQuality {
  /// Corner-tetrahedron mean ratio 12 (3V)^(2/3) / sum(l_ij^2) (1 = regular, tets only;
  /// hexahedra report the minimum over their corner tetrahedra).
  Vector mean_ratio;
  /// min det J / max det J over the stiffness integration points (1 = affine).
  Vector jacobian_ratio;
};
[[nodiscard]] ElementQuality element_quality(const VolumeMesh& mesh);

/// Total volume [m^3] by integrating det J.
[[nodiscard]] double mesh_volume(const VolumeMesh& mesh);

}  // namespace shimmy::mesh
