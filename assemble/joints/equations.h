#pragma once
/// \file The equations of one joint, written from three constraint primitives whose virtual
/// variations give the joint's reactions -Phi_v^T lambda:
///   coincide():            P_j - P_i = 0                       (3 equations)
///   perpendicular(a, b):   (A_i a) . (A_j b) = 0               (1)
///   along(a, offset):      (A_i a) . (P_j - P_i) = offset      (1)
/// with a, b axes of the markers i and j (0: x, 1: y, 2: z). A joint kind (joints/*.h) is a
/// sequence of these; a kind with its own coordinates (point_on_curve) also writes them.

#include "assemble/configuration.h"

namespace shimmy::assemble {

template <typename T>
class JointEquations {
 public:
  /// Joint `joint`'s rows start at `row` of phi and multipliers; its own coordinates (if any)
  /// at `coordinate` of `coordinates` and `coordinate_rows`.
  JointEquations(const Configuration<T>& configuration, const Joint& of, Loads<T>& reactions, std::span<T> rows,
                 bool wanted, std::span<const T> lambdas, std::span<const T> own, std::span<T> own_rows, int first_row,
                 int first_coordinate)
      : cfg(configuration),
        joint(of),
        loads(reactions),
        phi(rows),
        with_reactions(wanted),
        multipliers(lambdas),
        coordinates(own),
        coordinate_rows(own_rows),
        row(first_row),
        coordinate(first_coordinate),
        pt_i(configuration.point(of.marker_i)),
        pt_j(configuration.point(of.marker_j)),
        p_i(configuration.position_of(of.marker_i)),
        p_j(configuration.position_of(of.marker_j)) {}

  /// P_j - P_i = 0.
  void coincide() {
    using namespace mb;
    const V3<T> c = sub(p_j, p_i);
    for (int k = 0; k < 3; ++k) phi[row + k] = c[k];
    if (with_reactions) {
      const V3<T> l = {lambda(row), lambda(row + 1), lambda(row + 2)};
      cfg.add_point(loads, joint.marker_j, pt_j, scale(T(-1.0), l));
      cfg.add_point(loads, joint.marker_i, pt_i, l);
    }
    row += 3;
  }
  /// (A_i a) . (A_j b) = 0.
  void perpendicular(int ka, int kb) {
    using namespace mb;
    const V3<T>& a = pt_i.axes[ka];
    const V3<T>& b = pt_j.axes[kb];
    const V3<T> ag = mul(cfg.frame(pt_i.body).a, a), bg = mul(cfg.frame(pt_j.body).a, b);
    phi[row] = dot(ag, bg);
    if (with_reactions) {
      const T l = lambda(row);
      cfg.add_vector(loads, joint.marker_i, pt_i, ka, scale(-l, bg));
      cfg.add_vector(loads, joint.marker_j, pt_j, kb, scale(-l, ag));
    }
    ++row;
  }
  /// (A_i a) . (P_j - P_i) = offset.
  void along(int ka, const T& offset) {
    using namespace mb;
    const V3<T>& a = pt_i.axes[ka];
    const V3<T> ag = mul(cfg.frame(pt_i.body).a, a);
    const V3<T> d = sub(p_j, p_i);
    phi[row] = dot(ag, d) - offset;
    if (with_reactions) {
      const T l = lambda(row);
      cfg.add_vector(loads, joint.marker_i, pt_i, ka, scale(-l, d));
      cfg.add_point(loads, joint.marker_i, pt_i, scale(l, ag));
      cfg.add_point(loads, joint.marker_j, pt_j, scale(-l, ag));
    }
    ++row;
  }
  [[nodiscard]] T lambda(int k) const { return multipliers[k]; }

  const Configuration<T>& cfg;
  const Joint& joint;
  Loads<T>& loads;
  std::span<T> phi;
  bool with_reactions;
  std::span<const T> multipliers, coordinates;
  std::span<T> coordinate_rows;  // empty: not wanted
  int row, coordinate;
  Point<T> pt_i, pt_j;  // the markers now
  V3<T> p_i, p_j;       // and their global positions
};

}  // namespace shimmy::assemble
