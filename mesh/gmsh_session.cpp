#include "mesh/gmsh_session.h"

#include "io/check.h"
#include "io/error.h"
#include "mesh/shape_functions.h"

#include <gmsh.h>

#include <atomic>
#include <unordered_map>

namespace shimmy::mesh {
namespace {
std::atomic<int> g_sessions{0};

// Gmsh element type codes (see the Gmsh reference manual, "MSH file format").
constexpr int k_gmsh_tet4 = 4;
constexpr int k_gmsh_tet10 = 11;
constexpr int k_gmsh_hex8 = 5;
constexpr int k_gmsh_hex20 = 17;

/// perm[a] = Gmsh local index of our (Abaqus) node a, matched on reference coordinates.
std::vector<int> gmsh_permutation(int gmsh_type, ElementType type) {
  std::string name;
  int dim = 0;
  int order = 0;
  int n_nodes = 0;
  int n_primary = 0;
  std::vector<double> local;
  gmsh::model::mesh::getElementProperties(gmsh_type, name, dim, order, n_nodes, local, n_primary);
  const int n = n_element_nodes(type);
  SHIMMY_CHECK(n_nodes == n, "Gmsh element node count {} differs from {}", n_nodes, n);
  std::vector<int> perm(static_cast<std::size_t>(n), -1);
  for (int a = 0; a < n; ++a) {
    const Eigen::Vector3d ref = reference_node(type, a);
    for (int g = 0; g < n; ++g) {
      const Eigen::Vector3d gref(local[3 * g], local[3 * g + 1], local[3 * g + 2]);
      if ((gref - ref).norm() < 1e-9) perm[static_cast<std::size_t>(a)] = g;
    }
    SHIMMY_CHECK(perm[static_cast<std::size_t>(a)] >= 0, "Gmsh reference node {} not matched", a);
  }
  return perm;
}

}  // namespace

GmshSession::GmshSession(bool verbose) {
  if (g_sessions.fetch_add(1) != 0) {
    g_sessions.fetch_sub(1);
    SHIMMY_FAIL("only one GmshSession may be open at a time");
  }
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", verbose ? 1 : 0);
  gmsh::option::setNumber("General.Verbosity", verbose ? 4 : 1);
}

GmshSession::~GmshSession() {
  try {
    gmsh::finalize();
  } catch (...) {  // never throw from a destructor
  }
  g_sessions.fetch_sub(1);
}

std::string gmsh_last_error() {
  std::string error;
  try {
    gmsh::logger::getLastError(error);
  } catch (...) {
    return {};
  }
  return error;
}

VolumeMesh volume_mesh_from_gmsh_model(const std::string& source) {
  VolumeMesh mesh;
  mesh.source = source;

  std::vector<std::size_t> node_tags;
  std::vector<double> coords;
  std::vector<double> parametric;
  gmsh::model::mesh::getNodes(node_tags, coords, parametric, -1, -1, false, false);
  std::unordered_map<std::size_t, Index> index_of;
  index_of.reserve(node_tags.size());
  mesh.nodes.resize(3, static_cast<Index>(node_tags.size()));
  mesh.node_ids.resize(node_tags.size());
  for (std::size_t i = 0; i < node_tags.size(); ++i) {
    index_of[node_tags[i]] = static_cast<Index>(i);
    mesh.node_ids[i] = static_cast<Index>(node_tags[i]);
    mesh.nodes.col(static_cast<Index>(i)) = Eigen::Vector3d(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
  }

  std::vector<int> types;
  std::vector<std::vector<std::size_t>> element_tags;
  std::vector<std::vector<std::size_t>> element_nodes;
  gmsh::model::mesh::getElements(types, element_tags, element_nodes, 3, -1);
  for (std::size_t t = 0; t < types.size(); ++t) {
    ElementType type{};
    switch (types[t]) {
      case k_gmsh_tet4:
        type = ElementType::tet4;
        break;
      case k_gmsh_tet10:
        type = ElementType::tet10;
        break;
      case k_gmsh_hex8:
        type = ElementType::hex8;
        break;
      case k_gmsh_hex20:
        type = ElementType::hex20;
        break;
      default: {
        std::string name;
        int dim = 0, order = 0, n_nodes = 0, n_primary = 0;
        std::vector<double> local;
        gmsh::model::mesh::getElementProperties(types[t], name, dim, order, n_nodes, local, n_primary);
        throw input_error(
            "{}: 3-D element type '{}' (Gmsh type {}) is not supported; expected 4-node or 10-node "
            "tetrahedra, 8-node or 20-node hexahedra",
            source, name, types[t]);
      }
    }
    const auto perm = gmsh_permutation(types[t], type);
    const int n = n_element_nodes(type);
    const auto n_elements = static_cast<Index>(element_tags[t].size());
    ElementBlock block{type, Eigen::Matrix<Index, Eigen::Dynamic, Eigen::Dynamic>(n, n_elements), {}};
    block.ids.reserve(static_cast<std::size_t>(n_elements));
    for (Index e = 0; e < n_elements; ++e) {
      block.ids.push_back(static_cast<Index>(element_tags[t][static_cast<std::size_t>(e)]));
      for (int a = 0; a < n; ++a) {
        const std::size_t tag = element_nodes[t][static_cast<std::size_t>(e * n + perm[static_cast<std::size_t>(a)])];
        block.connectivity(a, e) = index_of.at(tag);
      }
    }
    mesh.blocks.push_back(std::move(block));
  }
  if (mesh.blocks.empty()) {
    throw input_error("{}: contains no 3-D elements (expected a volume mesh of tetrahedra or hexahedra)", source);
  }

  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups, -1);
  for (const auto& [dim, tag] : groups) {
    std::string name;
    gmsh::model::getPhysicalName(dim, tag, name);
    if (name.empty()) name = "physical_" + std::to_string(dim) + "_" + std::to_string(tag);
    std::vector<std::size_t> tags;
    std::vector<double> xyz;
    gmsh::model::mesh::getNodesForPhysicalGroup(dim, tag, tags, xyz);
    auto& set = mesh.node_sets[name];
    for (auto t : tags) set.push_back(index_of.at(t));
    std::sort(set.begin(), set.end());
    set.erase(std::unique(set.begin(), set.end()), set.end());
  }
  remove_unreferenced_nodes(mesh);
  return mesh;
}

}  // namespace shimmy::mesh
