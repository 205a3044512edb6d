#include "mesh/shape_functions.h"

namespace shimmy::mesh {

Eigen::Vector3d reference_node(ElementType type, int a) {
  if (is_tetrahedron(type)) {
    static constexpr double corners[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    static constexpr int edge[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
    if (a < 4) return {corners[a][0], corners[a][1], corners[a][2]};
    const int p = edge[a - 4][0];
    const int q = edge[a - 4][1];
    return 0.5 * (Eigen::Vector3d(corners[p][0], corners[p][1], corners[p][2]) +
                  Eigen::Vector3d(corners[q][0], corners[q][1], corners[q][2]));
  }
  return {k_hex_nodes[a][0], k_hex_nodes[a][1], k_hex_nodes[a][2]};
}

}  // namespace shimmy::mesh
