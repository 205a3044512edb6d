#include "mesh/volume_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <span>

namespace shimmy::mesh {
namespace {

// Faces in Abaqus numbering (0-based local nodes): corners first, then mid-edge nodes.
constexpr int k_tet_faces[4][6] = {{0, 1, 2, 4, 5, 6}, {0, 3, 1, 7, 8, 4}, {1, 3, 2, 8, 9, 5}, {2, 3, 0, 9, 7, 6}};
constexpr int k_hex_faces[6][8] = {{0, 1, 2, 3, 8, 9, 10, 11},   {4, 7, 6, 5, 15, 14, 13, 12},
                                   {0, 4, 5, 1, 16, 12, 17, 8},  {1, 5, 6, 2, 17, 13, 18, 9},
                                   {2, 6, 7, 3, 18, 14, 19, 10}, {3, 7, 4, 0, 19, 15, 16, 11}};

struct FaceRef {
  std::array<Index, 4> key;  // sorted corner nodes (-1 padding for triangles)
  std::uint32_t block;
  Index element;
  std::uint8_t face;
};

}  // namespace

Index remove_unreferenced_nodes(VolumeMesh& mesh) {
  const Index n = mesh.n_nodes();
  std::vector<Index> new_index(static_cast<std::size_t>(n), -1);
  for (const auto& block : mesh.blocks) {
    for (Index k = 0; k < block.connectivity.size(); ++k) new_index[block.connectivity.data()[k]] = 0;
  }
  Index next = 0;
  for (auto& v : new_index) {
    if (v == 0) v = next++;
  }
  const Index removed = n - next;
  if (removed == 0) return 0;
  Points nodes(3, next);
  std::vector<Index> ids(static_cast<std::size_t>(next));
  for (Index i = 0; i < n; ++i) {
    if (new_index[i] < 0) continue;
    nodes.col(new_index[i]) = mesh.nodes.col(i);
    if (!mesh.node_ids.empty()) ids[new_index[i]] = mesh.node_ids[i];
  }
  mesh.nodes = std::move(nodes);
  if (!mesh.node_ids.empty()) mesh.node_ids = std::move(ids);
  for (auto& block : mesh.blocks) {
    for (Index k = 0; k < block.connectivity.size(); ++k) {
      block.connectivity.data()[k] = new_index[block.connectivity.data()[k]];
    }
  }
  for (auto& [name, set] : mesh.node_sets) {
    std::vector<Index> kept;
    for (Index i : set) {
      if (new_index[i] >= 0) kept.push_back(new_index[i]);
    }
    set = std::move(kept);
  }
  return removed;
}

std::vector<bool> boundary_nodes(const VolumeMesh& mesh) {
  std::vector<FaceRef> faces;
  faces.reserve(static_cast<std::size_t>(mesh.n_elements()) * 6);
  for (std::uint32_t b = 0; b < mesh.blocks.size(); ++b) {
    const auto& block = mesh.blocks[b];
    const bool tet = is_tetrahedron(block.type);
    const int n_faces = tet ? 4 : 6;
    const int n_corners = tet ? 3 : 4;
    for (Index e = 0; e < block.size(); ++e) {
      for (int f = 0; f < n_faces; ++f) {
        const int* local = tet ? k_tet_faces[f] : k_hex_faces[f];
        FaceRef ref{{-1, -1, -1, -1}, b, e, static_cast<std::uint8_t>(f)};
        for (int c = 0; c < n_corners; ++c) ref.key[c] = block.connectivity(local[c], e);
        std::ranges::sort(std::span(ref.key).first(static_cast<std::size_t>(n_corners)));
        faces.push_back(ref);
      }
    }
  }
  std::sort(faces.begin(), faces.end(), [](const FaceRef& a, const FaceRef& b) { return a.key < b.key; });
  std::vector<bool> on_boundary(static_cast<std::size_t>(mesh.n_nodes()), false);
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i == 1) {
      const auto& ref = faces[i];
      const auto& block = mesh.blocks[ref.block];
      const bool tet = is_tetrahedron(block.type);
      const int n_face_nodes =
          tet ? (block.type == ElementType::tet10 ? 6 : 3) : (block.type == ElementType::hex8 ? 4 : 8);
      const int* local = tet ? k_tet_faces[ref.face] : k_hex_faces[ref.face];
      for (int c = 0; c < n_face_nodes; ++c) on_boundary[block.connectivity(local[c], ref.element)] = true;
    }
    i = j;
  }
  return on_boundary;
}

CoincidentNodes coincident_nodes(const VolumeMesh& mesh, double tolerance) {
  CoincidentNodes out;
  const Index n = mesh.n_nodes();
  if (n < 2 || !(tolerance > 0.0)) return out;
  // Cells of the tolerance's size: nodes within it lie in the same cell or in neighbours.
  // The cell indices stay far from the 64-bit limit (coordinates are below 10 km here).
  const double largest = mesh.nodes.cwiseAbs().maxCoeff();
  const double h = std::max(tolerance, 1e-15 * largest);
  using Key = std::array<std::int64_t, 3>;
  std::vector<std::pair<Key, Index>> cells(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    Key k{};
    for (int d = 0; d < 3; ++d) k[d] = static_cast<std::int64_t>(std::floor(mesh.nodes(d, i) / h));
    cells[static_cast<std::size_t>(i)] = {k, i};
  }
  std::sort(cells.begin(), cells.end());
  const auto by_key = [](const std::pair<Key, Index>& a, const std::pair<Key, Index>& b) { return a.first < b.first; };
  for (const auto& [key, i] : cells) {
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const std::pair<Key, Index> probe{{key[0] + dx, key[1] + dy, key[2] + dz}, 0};
          const auto [lo, hi] = std::equal_range(cells.begin(), cells.end(), probe, by_key);
          for (auto it = lo; it != hi; ++it) {
            const Index j = it->second;
            if (j <= i) continue;  // each pair once
            const double d = (mesh.nodes.col(i) - mesh.nodes.col(j)).norm();
            if (d > tolerance) continue;
            if (out.pairs++ == 0) {
              out.first = i;
              out.second = j;
              out.distance = d;
            }
          }
        }
  }
  return out;
}

std::vector<MeshPiece> connected_pieces(const VolumeMesh& mesh, const std::vector<std::vector<Index>>& ties) {
  std::vector<Index> parent(static_cast<std::size_t>(mesh.n_nodes()));
  std::iota(parent.begin(), parent.end(), Index{0});
  const auto find = [&](Index a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];  // path halving
    return a;
  };
  const auto unite = [&](Index a, Index b) { parent[find(a)] = find(b); };
  for (const auto& block : mesh.blocks)
    for (Index e = 0; e < block.size(); ++e)
      for (Index k = 1; k < block.connectivity.rows(); ++k) unite(block.connectivity(k, e), block.connectivity(0, e));
  // A tie joins the pieces it holds: those with three or more of its nodes not on one line.
  // One it touches at a node, or along a line, still turns freely about it (a rigid patch
  // ties the nodes' translations; a solid element's node has no rotation).
  const auto holds = [&](const std::vector<Index>& nodes) {
    if (nodes.size() < 3) return false;
    const Vector3 p0 = mesh.nodes.col(nodes.front());
    Vector3 p1 = p0;
    for (const Index n : nodes)
      if ((mesh.nodes.col(n) - p0).squaredNorm() > (p1 - p0).squaredNorm()) p1 = mesh.nodes.col(n);
    const Vector3 axis = p1 - p0;
    const double length = axis.norm();
    if (!(length > 0.0)) return false;
    for (const Index n : nodes)
      if ((mesh.nodes.col(n) - p0).cross(axis).norm() > 1e-6 * length * length) return true;
    return false;
  };
  // Until no tie joins more: a tie may hold a piece only once another tie has joined the
  // pieces its nodes lie on.
  for (bool joined_more = true; joined_more;) {
    joined_more = false;
    for (const auto& tie : ties) {
      std::map<Index, std::vector<Index>> by_piece;  // the tie's nodes on each piece (by root)
      for (const Index node : tie) by_piece[find(node)].push_back(node);
      Index joined = -1;
      for (const auto& [root, nodes] : by_piece) {
        if (!holds(nodes)) continue;
        if (joined < 0) {
          joined = root;
        } else {
          unite(root, joined);
          joined_more = true;
        }
      }
    }
  }
  std::map<Index, MeshPiece> pieces;  // by root
  for (const auto& block : mesh.blocks)
    for (Index e = 0; e < block.size(); ++e) {
      MeshPiece& piece = pieces[find(block.connectivity(0, e))];
      ++piece.elements;
      if (piece.node < 0) piece.node = block.connectivity(0, e);
    }
  std::vector<MeshPiece> out;
  out.reserve(pieces.size());
  for (const auto& [root, piece] : pieces) out.push_back(piece);
  std::stable_sort(out.begin(), out.end(),
                   [](const MeshPiece& a, const MeshPiece& b) { return a.elements > b.elements; });
  return out;
}

}  // namespace shimmy::mesh
