#include "mesh/volume_mesh.h"

#include <algorithm>
#include <array>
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

}  // namespace shimmy::mesh
