#include "tests/support/box_mesh.h"

#include <Eigen/Dense>

#include <map>
#include <random>

namespace shimmy::test {

using mesh::ElementType;

mesh::VolumeMesh box_mesh(ElementType type, const Vector3& size, const std::array<int, 3>& n, double perturb,
                          unsigned seed) {
  mesh::VolumeMesh m;
  m.source = "box_mesh";
  const int nx = n[0] + 1, ny = n[1] + 1, nz = n[2] + 1;
  auto corner = [&](int i, int j, int k) { return static_cast<Index>(i + nx * (j + ny * k)); };
  std::vector<Vector3> nodes(static_cast<std::size_t>(nx * ny * nz));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3 h(size[0] / n[0], size[1] / n[1], size[2] / n[2]);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        Vector3 x(i * h[0], j * h[1], k * h[2]);
        const bool interior = i > 0 && i < nx - 1 && j > 0 && j < ny - 1 && k > 0 && k < nz - 1;
        if (interior && perturb > 0.0) x += perturb * Vector3(u(rng) * h[0], u(rng) * h[1], u(rng) * h[2]);
        nodes[static_cast<std::size_t>(corner(i, j, k))] = x;
      }
    }
  }
  std::map<std::pair<Index, Index>, Index> mid;
  auto midside = [&](Index a, Index b) {
    const auto key = std::minmax(a, b);
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const Index id = static_cast<Index>(nodes.size());
    nodes.push_back(0.5 * (nodes[static_cast<std::size_t>(a)] + nodes[static_cast<std::size_t>(b)]));
    mid.emplace(key, id);
    return id;
  };

  std::vector<std::vector<Index>> elements;
  for (int k = 0; k < n[2]; ++k) {
    for (int j = 0; j < n[1]; ++j) {
      for (int i = 0; i < n[0]; ++i) {
        const std::array<Index, 8> c = {
            corner(i, j, k),     corner(i + 1, j, k),     corner(i + 1, j + 1, k),     corner(i, j + 1, k),
            corner(i, j, k + 1), corner(i + 1, j, k + 1), corner(i + 1, j + 1, k + 1), corner(i, j + 1, k + 1)};
        if (!mesh::is_tetrahedron(type)) {
          std::vector<Index> e(c.begin(), c.end());
          if (type != ElementType::hex8) {
            static constexpr int edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                                 {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
            for (const auto& ed : edges) e.push_back(midside(c[ed[0]], c[ed[1]]));
          }
          elements.push_back(std::move(e));
          continue;
        }
        // Kuhn subdivision along the 0-6 diagonal: conforming on a structured grid.
        static constexpr int tets[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                           {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
        for (const auto& t : tets) {
          std::array<Index, 4> v = {c[t[0]], c[t[1]], c[t[2]], c[t[3]]};
          const Vector3& p0 = nodes[static_cast<std::size_t>(v[0])];
          const double vol = (nodes[static_cast<std::size_t>(v[1])] - p0)
                                 .cross(nodes[static_cast<std::size_t>(v[2])] - p0)
                                 .dot(nodes[static_cast<std::size_t>(v[3])] - p0);
          if (vol < 0.0) std::swap(v[1], v[2]);
          std::vector<Index> e(v.begin(), v.end());
          if (type == ElementType::tet10) {
            static constexpr int edges[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
            for (const auto& ed : edges)
              e.push_back(midside(v[static_cast<std::size_t>(ed[0])], v[static_cast<std::size_t>(ed[1])]));
          }
          elements.push_back(std::move(e));
        }
      }
    }
  }
  m.nodes.resize(3, static_cast<Index>(nodes.size()));
  for (std::size_t i = 0; i < nodes.size(); ++i) m.nodes.col(static_cast<Index>(i)) = nodes[i];
  m.node_ids.resize(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) m.node_ids[i] = static_cast<Index>(i + 1);
  mesh::ElementBlock block;
  block.type = type;
  const int per = mesh::n_element_nodes(type);
  block.connectivity.resize(per, static_cast<Index>(elements.size()));
  for (std::size_t e = 0; e < elements.size(); ++e) {
    for (int a = 0; a < per; ++a)
      block.connectivity(a, static_cast<Index>(e)) = elements[e][static_cast<std::size_t>(a)];
    block.ids.push_back(static_cast<Index>(e + 1));
  }
  m.blocks.push_back(std::move(block));
  return m;
}

std::vector<Index> nodes_on_plane(const mesh::VolumeMesh& mesh, int axis, double value) {
  std::vector<Index> out;
  const double tol = 1e-12 * (mesh.nodes.row(axis).maxCoeff() - mesh.nodes.row(axis).minCoeff() + 1.0);
  for (Index i = 0; i < mesh.n_nodes(); ++i) {
    if (std::abs(mesh.nodes(axis, i) - value) <= tol) out.push_back(i);
  }
  return out;
}

}  // namespace shimmy::test
