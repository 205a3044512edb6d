#include "mesh/assembly.h"

#include "io/memory.h"
#include "io/progress.h"
#include "mesh/element_kernels.h"

#include <algorithm>
#include <cmath>

namespace shimmy::mesh {
namespace {

using detail::ShapeTable;
using StorageIndex = SparseMatrix::StorageIndex;

/// Node adjacency in CSR form: the neighbours (including itself) of each node, sorted.
struct NodeGraph {
  std::vector<Index> ptr;  // n_nodes + 1
  std::vector<Index> adj;
  [[nodiscard]] Index degree(Index node) const { return ptr[node + 1] - ptr[node]; }
};

NodeGraph build_node_graph(const VolumeMesh& mesh) {
  const Index n_nodes = mesh.n_nodes();
  // node -> (block, element) incidence
  std::vector<Index> count(static_cast<std::size_t>(n_nodes + 1), 0);
  std::vector<Index> block_offset;
  Index n_total = 0;
  for (const auto& block : mesh.blocks) {
    block_offset.push_back(n_total);
    n_total += block.size();
    for (Index e = 0; e < block.size(); ++e) {
      for (Index a = 0; a < block.connectivity.rows(); ++a) ++count[block.connectivity(a, e) + 1];
    }
  }
  for (Index i = 0; i < n_nodes; ++i) count[i + 1] += count[i];
  std::vector<Index> incidence(static_cast<std::size_t>(count[n_nodes]));
  std::vector<Index> fill(count.begin(), count.end() - 1);
  for (std::size_t b = 0; b < mesh.blocks.size(); ++b) {
    const auto& block = mesh.blocks[b];
    for (Index e = 0; e < block.size(); ++e) {
      for (Index a = 0; a < block.connectivity.rows(); ++a) {
        incidence[fill[block.connectivity(a, e)]++] = block_offset[b] + e;
      }
    }
  }
  // Global element index -> (block, local) lookup.
  auto element_nodes = [&](Index g, auto&& visit) {
    std::size_t b =
        static_cast<std::size_t>(std::upper_bound(block_offset.begin(), block_offset.end(), g) - block_offset.begin()) -
        1;
    const auto& block = mesh.blocks[b];
    const Index e = g - block_offset[b];
    for (Index a = 0; a < block.connectivity.rows(); ++a) visit(block.connectivity(a, e));
  };

  NodeGraph graph;
  graph.ptr.assign(static_cast<std::size_t>(n_nodes + 1), 0);
  std::vector<Index> marker(static_cast<std::size_t>(n_nodes), -1);
  std::vector<Index> scratch;
  graph.adj.reserve(static_cast<std::size_t>(n_nodes) * 30);
  for (Index node = 0; node < n_nodes; ++node) {
    scratch.clear();
    for (Index k = count[node]; k < count[node + 1]; ++k) {
      element_nodes(incidence[k], [&](Index other) {
        if (marker[other] != node) {
          marker[other] = node;
          scratch.push_back(other);
        }
      });
    }
    std::sort(scratch.begin(), scratch.end());
    graph.adj.insert(graph.adj.end(), scratch.begin(), scratch.end());
    graph.ptr[node + 1] = static_cast<Index>(graph.adj.size());
  }
  return graph;
}

/// CSC pattern from the node graph. With `couple_components`, column 3b+j holds rows 3a+i
/// for every neighbour a and component i (stiffness); without, rows 3a+j only (the scalar
/// consistent mass couples like components: a third of the entries).
void build_pattern(const NodeGraph& graph, Index n_nodes, bool couple_components, SparseMatrix& a) {
  const Index per_node = couple_components ? 3 : 1;
  const Index n_dof = 3 * n_nodes;
  const Index nnz = 3 * per_node * static_cast<Index>(graph.adj.size());
  a.resize(n_dof, n_dof);
  a.resizeNonZeros(nnz);
  io::advise_huge_pages(a.valuePtr(), static_cast<std::size_t>(nnz) * sizeof(double));
  io::advise_huge_pages(a.innerIndexPtr(), static_cast<std::size_t>(nnz) * sizeof(StorageIndex));
  StorageIndex* outer = a.outerIndexPtr();
  StorageIndex* inner = a.innerIndexPtr();
  outer[0] = 0;
  for (Index b = 0; b < n_nodes; ++b) {
    const Index deg = graph.degree(b);
    for (int j = 0; j < 3; ++j) {
      const Index start = 3 * per_node * graph.ptr[b] + j * per_node * deg;
      outer[3 * b + j + 1] = static_cast<StorageIndex>(start + per_node * deg);
      for (Index k = 0; k < deg; ++k) {
        const Index node_a = graph.adj[graph.ptr[b] + k];
        for (Index i = 0; i < per_node; ++i) {
          inner[start + per_node * k + i] = static_cast<StorageIndex>(3 * node_a + (couple_components ? i : j));
        }
      }
    }
  }
  std::fill(a.valuePtr(), a.valuePtr() + nnz, 0.0);
}

template <class Shape>
void assemble_block(const VolumeMesh& mesh, const ElementBlock& block, const Material& material,
                    const AssemblyOptions& options, const NodeGraph& graph, SparseMatrix& k_global,
                    SparseMatrix& m_global, Vector& lumped, io::Progress& progress, Index& done) {
  constexpr int n = Shape::n;
  const ShapeTable<Shape> k_table(detail::stiffness_rule(block.type));
  const QuadratureRule* mass_rule = nullptr;
  switch (block.type) {
    case ElementType::tet4:
      mass_rule = &tet_rule(2);
      break;
    case ElementType::tet10:
      mass_rule = &tet_rule(options.tet10_mass_degree);
      break;
    case ElementType::hex8:
      mass_rule = &hex_gauss_rule(2);
      break;
    case ElementType::hex20:
      mass_rule = &hex_gauss_rule(3);
      break;
    case ElementType::hex20r:
      mass_rule = &hex_gauss_rule(options.hex20r_mass_points);
      break;
  }
  const ShapeTable<Shape> m_table(*mass_rule);
  const double lambda = material.lambda();
  const double mu = material.mu();
  const double rho = material.density;

  Eigen::Matrix<double, 3 * n, 3 * n> ke;
  Eigen::Matrix<double, n, n> me;
  Eigen::Matrix<Index, n, n> position;    // K value index of block (a, b), row 0 / col 0
  Eigen::Matrix<Index, n, n> m_position;  // M value index of (3a, 3b)
  Eigen::Matrix<double, n, 3> grad;
  double* k_values = k_global.valuePtr();
  double* m_values = m_global.valuePtr();

  for (Index e = 0; e < block.size(); ++e) {
    const auto x = detail::gather_coordinates<n>(mesh, block, e);
    ke.setZero();
    for (std::size_t q = 0; q < k_table.size(); ++q) {
      const Eigen::Matrix3d jac = x * k_table.gradients[q];  // dx_i / dxi_j
      const double det = jac.determinant();
      if (!(det > 0.0)) detail::throw_inverted(mesh, block, e, det);
      grad.noalias() = k_table.gradients[q] * jac.inverse();
      const double w = k_table.weights[q] * det;
      for (int b = 0; b < n; ++b) {
        const Eigen::RowVector3d gb = grad.row(b);
        for (int a = b; a < n; ++a) {
          const Eigen::RowVector3d ga = grad.row(a);
          const double dot = w * mu * ga.dot(gb);
          // K_ab(i, j) = lambda g_a,i g_b,j + mu g_a,j g_b,i + mu delta_ij g_a . g_b
          for (int j = 0; j < 3; ++j) {
            for (int i = 0; i < 3; ++i) {
              ke(3 * a + i, 3 * b + j) += w * (lambda * ga[i] * gb[j] + mu * ga[j] * gb[i]) + (i == j ? dot : 0.0);
            }
          }
        }
      }
    }
    me.setZero();
    for (std::size_t q = 0; q < m_table.size(); ++q) {
      const Eigen::Matrix3d jac = x * m_table.gradients[q];
      const double det = jac.determinant();
      if (!(det > 0.0)) detail::throw_inverted(mesh, block, e, det);
      me.noalias() += (rho * m_table.weights[q] * det) * m_table.values[q] * m_table.values[q].transpose();
    }
    // Fill the upper triangle of ke from the lower one.
    for (int c = 0; c < 3 * n; ++c) {
      for (int r = 0; r < c; ++r) ke(r, c) = ke(c, r);
    }

    // Scatter. position(a, b): start of node a's 3 rows in column 3b (component 0).
    for (int b = 0; b < n; ++b) {
      const Index node_b = block.connectivity(b, e);
      const Index* first = graph.adj.data() + graph.ptr[node_b];
      const Index* last = graph.adj.data() + graph.ptr[node_b + 1];
      for (int a = 0; a < n; ++a) {
        const Index node_a = block.connectivity(a, e);
        const Index k = std::lower_bound(first, last, node_a) - first;
        position(a, b) = 9 * graph.ptr[node_b] + 3 * k;
        m_position(a, b) = 3 * graph.ptr[node_b] + k;
      }
    }
    for (int b = 0; b < n; ++b) {
      const Index degree = graph.degree(block.connectivity(b, e));
      for (int a = 0; a < n; ++a) {
        const Index base = position(a, b);
        for (int j = 0; j < 3; ++j) {
          double* kcol = k_values + base + j * 3 * degree;
          for (int i = 0; i < 3; ++i) kcol[i] += ke(3 * a + i, 3 * b + j);
          m_values[m_position(a, b) + j * degree] += me(a, b);
        }
      }
    }
    // HRZ lumping: scale the diagonal to the element mass.
    const double element_mass = me.sum();
    const double diagonal_sum = me.diagonal().sum();
    const double scale = element_mass / diagonal_sum;
    for (int a = 0; a < n; ++a) {
      const Index node_a = block.connectivity(a, e);
      for (int i = 0; i < 3; ++i) lumped[3 * node_a + i] += scale * me(a, a);
    }
    if ((++done & 1023) == 0) progress.update(static_cast<std::uint64_t>(done));
  }
}

}  // namespace

Index VolumeMesh::n_elements() const {
  Index n = 0;
  for (const auto& b : blocks) n += b.size();
  return n;
}

FeMatrices assemble(const VolumeMesh& mesh, const Material& material, const AssemblyOptions& options) {
  FeMatrices out;
  const NodeGraph graph = build_node_graph(mesh);
  build_pattern(graph, mesh.n_nodes(), true, out.stiffness);
  build_pattern(graph, mesh.n_nodes(), false, out.mass);
  out.lumped_mass = Vector::Zero(mesh.n_dofs());
  io::Progress progress("assembling K and M", static_cast<std::uint64_t>(mesh.n_elements()), options.progress);
  Index done = 0;
  for (const auto& block : mesh.blocks) {
    detail::dispatch_shape(block.type, [&](auto shape) {
      assemble_block<decltype(shape)>(mesh, block, material, options, graph, out.stiffness, out.mass, out.lumped_mass,
                                      progress, done);
    });
  }
  progress.finish();
  return out;
}

ElementQuality element_quality(const VolumeMesh& mesh) {
  ElementQuality q;
  q.mean_ratio.resize(mesh.n_elements());
  q.jacobian_ratio.resize(mesh.n_elements());
  Index g = 0;
  using detail::k_hex_corner_tets;
  auto tet_mean_ratio = [](const Vector3& p0, const Vector3& p1, const Vector3& p2, const Vector3& p3) {
    const double v = (p1 - p0).cross(p2 - p0).dot(p3 - p0) / 6.0;
    const double l2 = (p1 - p0).squaredNorm() + (p2 - p0).squaredNorm() + (p3 - p0).squaredNorm() +
                      (p2 - p1).squaredNorm() + (p3 - p1).squaredNorm() + (p3 - p2).squaredNorm();
    if (v <= 0.0) return 0.0;
    return 12.0 * std::pow(3.0 * v, 2.0 / 3.0) / l2;
  };
  for (const auto& block : mesh.blocks) {
    detail::dispatch_shape(block.type, [&](auto shape) {
      using Shape = decltype(shape);
      const ShapeTable<Shape> table(detail::stiffness_rule(block.type));
      for (Index e = 0; e < block.size(); ++e, ++g) {
        const auto x = detail::gather_coordinates<Shape::n>(mesh, block, e);
        double lo = std::numeric_limits<double>::max();
        double hi = -lo;
        for (std::size_t k = 0; k < table.size(); ++k) {
          const double det = (x * table.gradients[k]).determinant();
          lo = std::min(lo, det);
          hi = std::max(hi, det);
        }
        q.jacobian_ratio[g] = hi > 0.0 ? lo / hi : 0.0;
        if (is_tetrahedron(block.type)) {
          q.mean_ratio[g] = tet_mean_ratio(x.col(0), x.col(1), x.col(2), x.col(3));
        } else {
          double worst = 1.0;
          for (const auto& t : k_hex_corner_tets) {
            worst = std::min(worst, tet_mean_ratio(x.col(t[0]), x.col(t[1]), x.col(t[2]), x.col(t[3])));
          }
          q.mean_ratio[g] = worst;
        }
      }
    });
  }
  return q;
}

double mesh_volume(const VolumeMesh& mesh) {
  double volume = 0.0;
  for (const auto& block : mesh.blocks) {
    detail::dispatch_shape(block.type, [&](auto shape) {
      using Shape = decltype(shape);
      const ShapeTable<Shape> table(is_tetrahedron(block.type) ? tet_rule(2) : hex_gauss_rule(3));
      for (Index e = 0; e < block.size(); ++e) {
        const auto x = detail::gather_coordinates<Shape::n>(mesh, block, e);
        for (std::size_t k = 0; k < table.size(); ++k) {
          volume += table.weights[k] * (x * table.gradients[k]).determinant();
        }
      }
    });
  }
  return volume;
}

}  // namespace shimmy::mesh
