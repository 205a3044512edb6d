#pragma once
/// \file Closed triangulated surfaces: import through assimp (STL, OBJ, PLY, glTF, 3MF,
/// and every other format assimp reads) and the checks a surface must pass before it is
/// meshed into tetrahedra: watertight, manifold, consistently oriented, enclosing volume.

#include "io/eigen_types.h"

#include <filesystem>
#include <string>

namespace shimmy::mesh {

struct TriangleSurface {
  Points vertices;                                    ///< 3 x n_vertices [m]
  Eigen::Matrix<Index, 3, Eigen::Dynamic> triangles;  ///< vertex indices, counter-clockwise seen from outside
  std::string source;                                 ///< file, for messages
  [[nodiscard]] Index n_triangles() const { return triangles.cols(); }
};

/// The largest coordinate a part's vertex may have [m]: 10 km, past any structure shimmy
/// models; a larger one is a unit mistake or a damaged file.
inline constexpr double k_max_coordinate = 1e4;

/// Reads every mesh of the file (node transforms applied), triangulates polygons, scales
/// coordinates by `length_scale` (file unit -> m) and welds coincident vertices.
/// Throws InputError naming the file when assimp cannot read it, it holds no triangles, or a
/// vertex is not finite or lies beyond k_max_coordinate.
[[nodiscard]] TriangleSurface read_surface(const std::filesystem::path& path, double length_scale);

/// Merges vertices closer than `tolerance` and drops triangles that collapse; returns the
/// number of dropped triangles.
Index weld_vertices(TriangleSurface& surface, double tolerance);

struct SurfaceReport {
  Index n_boundary_edges = 0;     ///< edges with one triangle: holes
  Index n_nonmanifold_edges = 0;  ///< edges with more than two triangles
  Index n_misoriented_edges = 0;  ///< edges whose two triangles run the same way
  Index n_degenerate = 0;         ///< triangles of (near) zero area
  double signed_volume = 0.0;     ///< enclosed volume, > 0 when normals point outward [m^3]
  double area = 0.0;              ///< [m^2]
  std::string first_problem;      ///< description of the first offending edge or triangle
  [[nodiscard]] bool closed() const {
    return n_boundary_edges == 0 && n_nonmanifold_edges == 0 && n_misoriented_edges == 0 && n_degenerate == 0;
  }
};

[[nodiscard]] SurfaceReport check_surface(const TriangleSurface& surface);

/// The closed, outward-oriented surface of the box [0, size]: 8 vertices, 12 triangles.
[[nodiscard]] TriangleSurface box_surface(const Vector3& size);

/// Throws InputError (file, counts, the first offending edge and its coordinates) unless
/// the surface is closed, manifold and consistently oriented; flips every triangle when
/// the normals point inward. Returns the report.
SurfaceReport require_closed_surface(TriangleSurface& surface);

}  // namespace shimmy::mesh
