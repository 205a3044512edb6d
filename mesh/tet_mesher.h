#pragma once
/// \file Tetrahedral meshing of a closed surface with the Gmsh library (never a home-made
/// mesher): the surface is classified into patches at sharp edges, reparametrized and
/// remeshed at the target size, then the enclosed volume is filled with tetrahedra.

#include "mesh/surface.h"
#include "mesh/volume_mesh.h"

#include <cstdint>
#include <string>

namespace shimmy::mesh {

struct TetMeshOptions {
  double size = 0.0;            ///< target element size [m] (> 0)
  double min_size = 0.0;        ///< lower size bound [m] (0: none)
  int order = 2;                ///< 1: tet4, 2: tet10
  bool remesh_surface = true;   ///< false: keep the input triangles as the boundary mesh
  double feature_angle = 40.0;  ///< [deg] dihedral angle kept as a sharp edge when remeshing
  bool curved = false;          ///< place mid-edge nodes on the geometry (true) or straight (false)
  bool verbose = false;         ///< Gmsh log on the terminal
  int threads = 1;
  /// Refuse a size whose estimated element count (enclosed volume over the volume of a
  /// regular tetrahedron of that edge) exceeds this, before Gmsh starts: a size in mm read
  /// as m, or a typo, would otherwise mesh until memory runs out (Gmsh's allocation failure
  /// inside its OpenMP region ends the process). Part files raise it with mesh.max_elements.
  std::int64_t max_elements = 2'000'000;
  /// The surface's enclosed volume when the caller has it (its surface check), so that the
  /// estimate does not walk the surface again; 0: computed here.
  double enclosed_volume = 0.0;
};

/// The number of tetrahedra of edge `size` that fill `volume` (regular ones: V / (h^3 / 6 sqrt 2)).
[[nodiscard]] double estimated_tetrahedra(double volume, double size);
/// InputError naming `source` when that estimate for `volume` exceeds options.max_elements.
void check_element_estimate(const std::string& source, double volume, const TetMeshOptions& options);

/// Meshes the closed surface. Throws InputError naming the surface when Gmsh fails
/// (self-intersecting or too coarse a surface), with Gmsh's message.
[[nodiscard]] VolumeMesh tetrahedralize(const TriangleSurface& surface, const TetMeshOptions& options);

/// Reads a Gmsh `.msh` volume mesh (format 2 or 4) through the Gmsh library.
[[nodiscard]] VolumeMesh read_msh(const std::filesystem::path& path, bool verbose = false);

}  // namespace shimmy::mesh
