#pragma once
// Test support: structured meshes of a box [0, a] x [0, b] x [0, c] for every element type,
// with optional random displacement of interior corner nodes (straight element edges).

#include "mesh/volume_mesh.h"

#include <array>

namespace shimmy::test {

/// n = cells per direction; tetrahedra split each cell into 6 (Kuhn); `perturb` moves
/// interior corner nodes by up to that fraction of the cell size.
[[nodiscard]] mesh::VolumeMesh box_mesh(mesh::ElementType type, const Vector3& size, const std::array<int, 3>& n,
                                        double perturb = 0.0, unsigned seed = 1);

/// Nodes with coordinate `axis` equal to `value` (within 1e-12 of the box size).
[[nodiscard]] std::vector<Index> nodes_on_plane(const mesh::VolumeMesh& mesh, int axis, double value);

}  // namespace shimmy::test
