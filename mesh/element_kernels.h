#pragma once
/// \file Element-level kernels shared by assembly, mass properties and quality: shape
/// tables at quadrature points and the per-element Jacobian.

#include "io/error.h"
#include "mesh/quadrature.h"
#include "mesh/shape_functions.h"
#include "mesh/volume_mesh.h"

#include <fmt/format.h>
#include <Eigen/Dense>

#include <vector>

namespace shimmy::mesh::detail {

/// The corner tetrahedra of a hexahedron (Abaqus corner order): each corner with its three
/// neighbours along the edges, right-handed. The trilinear map's det J (on [-1, 1]^3) at a
/// corner is 6/8 of its tetrahedron's volume.
inline constexpr int k_hex_corner_tets[8][4] = {{0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7},
                                                {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3}};

/// Shape values and reference gradients of `Shape` at the points of `rule`.
template <class Shape>
struct ShapeTable {
  static constexpr int n = Shape::n;
  std::vector<ShapeValues<n>> values;
  std::vector<ShapeGradients<n>> gradients;
  std::vector<double> weights;

  explicit ShapeTable(const QuadratureRule& rule) {
    values.resize(rule.size());
    gradients.resize(rule.size());
    weights = rule.weights;
    for (std::size_t q = 0; q < rule.size(); ++q) Shape::eval(rule.points[q], values[q], gradients[q]);
  }
  [[nodiscard]] std::size_t size() const { return weights.size(); }
};

/// Coordinates of one element's nodes, 3 x n.
template <int N>
Eigen::Matrix<double, 3, N> gather_coordinates(const VolumeMesh& mesh, const ElementBlock& block, Index e) {
  Eigen::Matrix<double, 3, N> x;
  for (int a = 0; a < N; ++a) x.col(a) = mesh.nodes.col(block.connectivity(a, e));
  return x;
}

/// Throws the InputError for an inverted or degenerate element.
[[noreturn]] inline void throw_inverted(const VolumeMesh& mesh, const ElementBlock& block, Index e, double det) {
  std::string nodes;
  for (Index a = 0; a < block.connectivity.rows(); ++a) {
    const Index node = block.connectivity(a, e);
    nodes +=
        fmt::format("{}{}", a ? " " : "", mesh.node_label(node));  // fmt: GCC 12 -Wrestrict misfires on "" + string
  }
  throw input_error(
      "{}: element {} ({}) is inverted or degenerate: det J = {:.3e} at an integration point "
      "(expected > 0; nodes {}). Check the node order or the mesh.",
      mesh.source.empty() ? std::string("mesh") : mesh.source, block.ids.empty() ? e : block.ids[e],
      element_name(block.type), det, nodes);
}

/// Calls f(shape-type tag) for the block's element type: f(Tet10Shape{}), ...
template <class F>
decltype(auto) dispatch_shape(ElementType type, F&& f) {
  switch (type) {
    case ElementType::tet4:
      return f(Tet4Shape{});
    case ElementType::tet10:
      return f(Tet10Shape{});
    case ElementType::hex8:
      return f(Hex8Shape{});
    case ElementType::hex20:
    case ElementType::hex20r:
      return f(Hex20Shape{});
  }
  return f(Tet4Shape{});
}

/// The quadrature rule that integrates stiffness for each element type (Abaqus convention:
/// C3D4 1 point, C3D10 4 points, C3D8 2x2x2, C3D20 3x3x3, C3D20R 2x2x2).
inline const QuadratureRule& stiffness_rule(ElementType type) {
  switch (type) {
    case ElementType::tet4:
      return tet_rule(1);
    case ElementType::tet10:
      return tet_rule(2);
    case ElementType::hex8:
      return hex_gauss_rule(2);
    case ElementType::hex20:
      return hex_gauss_rule(3);
    case ElementType::hex20r:
      return hex_gauss_rule(2);
  }
  return tet_rule(1);
}

}  // namespace shimmy::mesh::detail
