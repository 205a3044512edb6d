#pragma once
/// \file Shape functions N_a(xi) and their reference gradients dN_a/dxi for the solid
/// elements, in Abaqus/CalculiX node order. Header-only kernels with fixed sizes.
///
/// Tetrahedra use the unit simplex with barycentric L1 = 1 - xi - eta - zeta, L2 = xi,
/// L3 = eta, L4 = zeta (node 1 at the origin). Hexahedra use [-1, 1]^3 with node 1 at
/// (-1, -1, -1), nodes 1-4 on zeta = -1 counter-clockwise seen from +zeta.

#include "mesh/element_type.h"

#include <Eigen/Core>

#include <array>

namespace shimmy::mesh {

template <int N>
using ShapeValues = Eigen::Matrix<double, N, 1>;
template <int N>
using ShapeGradients = Eigen::Matrix<double, N, 3>;

struct Tet4Shape {
  static constexpr int n = 4;
  static void eval(const Eigen::Vector3d& x, ShapeValues<n>& N, ShapeGradients<n>& dN) {
    N << 1.0 - x[0] - x[1] - x[2], x[0], x[1], x[2];
    dN << -1, -1, -1, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  }
};

struct Tet10Shape {
  static constexpr int n = 10;
  static void eval(const Eigen::Vector3d& x, ShapeValues<n>& N, ShapeGradients<n>& dN) {
    const double l[4] = {1.0 - x[0] - x[1] - x[2], x[0], x[1], x[2]};
    // dL_i/dxi_j
    static constexpr double dl[4][3] = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    static constexpr int edge[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
    for (int a = 0; a < 4; ++a) {
      N[a] = l[a] * (2.0 * l[a] - 1.0);
      for (int j = 0; j < 3; ++j) dN(a, j) = (4.0 * l[a] - 1.0) * dl[a][j];
    }
    for (int e = 0; e < 6; ++e) {
      const int p = edge[e][0];
      const int q = edge[e][1];
      N[4 + e] = 4.0 * l[p] * l[q];
      for (int j = 0; j < 3; ++j) dN(4 + e, j) = 4.0 * (dl[p][j] * l[q] + l[p] * dl[q][j]);
    }
  }
};

/// Reference coordinates of the 20 hexahedron nodes (the first 8 are the hex8 nodes).
inline constexpr double k_hex_nodes[20][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {-1, -1, 1},
                                              {1, -1, 1},   {1, 1, 1},   {-1, 1, 1}, {0, -1, -1}, {1, 0, -1},
                                              {0, 1, -1},   {-1, 0, -1}, {0, -1, 1}, {1, 0, 1},   {0, 1, 1},
                                              {-1, 0, 1},   {-1, -1, 0}, {1, -1, 0}, {1, 1, 0},   {-1, 1, 0}};

struct Hex8Shape {
  static constexpr int n = 8;
  static void eval(const Eigen::Vector3d& x, ShapeValues<n>& N, ShapeGradients<n>& dN) {
    for (int a = 0; a < 8; ++a) {
      const double* r = k_hex_nodes[a];
      const double fx = 1.0 + r[0] * x[0];
      const double fy = 1.0 + r[1] * x[1];
      const double fz = 1.0 + r[2] * x[2];
      N[a] = 0.125 * fx * fy * fz;
      dN(a, 0) = 0.125 * r[0] * fy * fz;
      dN(a, 1) = 0.125 * fx * r[1] * fz;
      dN(a, 2) = 0.125 * fx * fy * r[2];
    }
  }
};

struct Hex20Shape {
  static constexpr int n = 20;
  static void eval(const Eigen::Vector3d& x, ShapeValues<n>& N, ShapeGradients<n>& dN) {
    for (int a = 0; a < 20; ++a) {
      const double* r = k_hex_nodes[a];
      const double fx = 1.0 + r[0] * x[0];
      const double fy = 1.0 + r[1] * x[1];
      const double fz = 1.0 + r[2] * x[2];
      if (a < 8) {
        const double s = r[0] * x[0] + r[1] * x[1] + r[2] * x[2] - 2.0;
        N[a] = 0.125 * fx * fy * fz * s;
        dN(a, 0) = 0.125 * r[0] * fy * fz * (s + fx);
        dN(a, 1) = 0.125 * fx * r[1] * fz * (s + fy);
        dN(a, 2) = 0.125 * fx * fy * r[2] * (s + fz);
      } else if (r[0] == 0.0) {
        const double g = 1.0 - x[0] * x[0];
        N[a] = 0.25 * g * fy * fz;
        dN(a, 0) = -0.5 * x[0] * fy * fz;
        dN(a, 1) = 0.25 * g * r[1] * fz;
        dN(a, 2) = 0.25 * g * fy * r[2];
      } else if (r[1] == 0.0) {
        const double g = 1.0 - x[1] * x[1];
        N[a] = 0.25 * fx * g * fz;
        dN(a, 0) = 0.25 * r[0] * g * fz;
        dN(a, 1) = -0.5 * x[1] * fx * fz;
        dN(a, 2) = 0.25 * fx * g * r[2];
      } else {
        const double g = 1.0 - x[2] * x[2];
        N[a] = 0.25 * fx * fy * g;
        dN(a, 0) = 0.25 * r[0] * fy * g;
        dN(a, 1) = 0.25 * fx * r[1] * g;
        dN(a, 2) = -0.5 * x[2] * fx * fy;
      }
    }
  }
};

/// Reference coordinates of node a of an element type (for tests and readers).
[[nodiscard]] Eigen::Vector3d reference_node(ElementType type, int a);

}  // namespace shimmy::mesh
