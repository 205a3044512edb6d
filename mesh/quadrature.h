#pragma once
/// \file Quadrature rules on the reference tetrahedron (unit simplex, volume 1/6) and the
/// reference hexahedron [-1, 1]^3. Exactness degrees are verified in tests/mesh.

#include "io/eigen_types.h"

#include <vector>

namespace shimmy::mesh {

struct QuadratureRule {
  std::vector<Vector3> points;
  std::vector<double> weights;
  int degree = 0;  ///< polynomials up to this total degree are integrated exactly
  [[nodiscard]] std::size_t size() const { return weights.size(); }
};

/// Rules on the unit tetrahedron: degree 1 (1 point), 2 (4 points), 5 (14 points,
/// Walkington's symmetric rule with positive weights).
[[nodiscard]] const QuadratureRule& tet_rule(int degree);

/// Tensor Gauss-Legendre rule with n points per direction on [-1, 1]^3 (n = 1, 2, 3).
[[nodiscard]] const QuadratureRule& hex_gauss_rule(int n);

}  // namespace shimmy::mesh
