#pragma once
/// \file A solid FE mesh: nodes, element blocks and named node sets, independent of
/// where it came from (Gmsh, Abaqus/CalculiX input, or shimmy's own tetrahedralisation).

#include "io/eigen_types.h"
#include "mesh/element_type.h"

#include <map>
#include <string>
#include <vector>

namespace shimmy::mesh {

/// Elements of one type. Node indices are 0-based positions in VolumeMesh::nodes.
struct ElementBlock {
  ElementType type = ElementType::tet10;
  /// n_element_nodes(type) x n_elements; column e lists element e's nodes in Abaqus order.
  Eigen::Matrix<Index, Eigen::Dynamic, Eigen::Dynamic> connectivity;
  /// Element labels from the source file (n_elements), for messages.
  std::vector<Index> ids;
  [[nodiscard]] Index size() const { return connectivity.cols(); }
};

struct VolumeMesh {
  Points nodes;                 ///< 3 x n_nodes coordinates [m]
  std::vector<Index> node_ids;  ///< labels from the source file (n_nodes), for messages
  std::vector<ElementBlock> blocks;
  std::map<std::string, std::vector<Index>> node_sets;  ///< named sets, 0-based node indices
  std::string source;                                   ///< file the mesh came from, for messages

  [[nodiscard]] Index n_nodes() const { return nodes.cols(); }
  [[nodiscard]] Index n_elements() const;
  [[nodiscard]] Index n_dofs() const { return 3 * n_nodes(); }
  /// The label of node `node` for messages: its source-file label, else its index.
  [[nodiscard]] Index node_label(Index node) const {
    return node < static_cast<Index>(node_ids.size()) ? node_ids[static_cast<std::size_t>(node)] : node;
  }
};

/// Removes nodes no element references (orphans would make K singular) and renumbers
/// connectivity and node sets; returns the number removed.
Index remove_unreferenced_nodes(VolumeMesh& mesh);

/// Distinct nodes closer than a tolerance: an unmerged seam, where elements meet without
/// sharing their nodes (two volumes meshed apart, a crack). The part is softer there than
/// the solid it models, or comes apart.
struct CoincidentNodes {
  Index pairs = 0;                ///< how many pairs of nodes lie within the tolerance
  Index first = -1, second = -1;  ///< the first such pair (node indices)
  double distance = 0.0;          ///< their distance [m]
};
/// The pairs of distinct nodes at most `tolerance` [m] apart (tolerance > 0).
[[nodiscard]] CoincidentNodes coincident_nodes(const VolumeMesh& mesh, double tolerance);

/// A connected piece of a mesh: elements joined through shared nodes, or through a group
/// of `connected_pieces`' ties (such as the patch of a rigid interface) that holds each of
/// them at three or more nodes not on one line.
struct MeshPiece {
  Index elements = 0;
  Index node = -1;  ///< one of its nodes, for messages
};
/// The mesh's pieces, the largest first (one for a connected mesh).
[[nodiscard]] std::vector<MeshPiece> connected_pieces(const VolumeMesh& mesh,
                                                      const std::vector<std::vector<Index>>& ties = {});

/// Boundary faces' nodes: the nodes on faces that belong to exactly one element.
/// Returns a flag per node (n_nodes).
[[nodiscard]] std::vector<bool> boundary_nodes(const VolumeMesh& mesh);

}  // namespace shimmy::mesh
