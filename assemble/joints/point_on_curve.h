#pragma once
/// \file A point on a curve: marker j's origin stays on the segment from marker i to marker i2,
/// both on one body and deforming with it (a piston's bearing sliding along a flexible
/// cylinder), at the joint's own coordinate s (0 at i, 1 at i2):
///   P_j = (1 - s) P_i + s P_i2   (3 equations).
/// s has no inertia, so the reaction has no component along the curve: t . lambda = 0 with
/// t = P_i2 - P_i, the coordinate's own row.

#include "assemble/element_reader.h"
#include "assemble/joints/equations.h"

#include "io/error.h"

namespace shimmy::assemble::joints {

struct PointOnCurve {
  static constexpr std::string_view name = "point_on_curve";
  static constexpr int equations = 3;
  static constexpr int coordinates = 1;

  static void read(ElementReader& r, Joint& j) {
    j.marker_i2 = r.marker("i2");
    if (r.body_of(j.marker_i2) != r.body_of(j.marker_i))
      throw input_error("{}: the curve's two markers i and i2 must be on the same body", r.where("i2"));
  }

  template <typename T>
  static void constrain(JointEquations<T>& e) {
    using namespace mb;
    const Point<T>& ptb = e.cfg.point(e.joint.marker_i2);
    const V3<T>& pb = e.cfg.position_of(e.joint.marker_i2);
    const T sc = e.coordinates[e.coordinate];
    const V3<T> c = sub(e.p_j, add(scale(T(1.0) - sc, e.p_i), scale(sc, pb)));
    for (int k = 0; k < 3; ++k) e.phi[e.row + k] = c[k];
    const V3<T> l = {e.lambda(e.row), e.lambda(e.row + 1), e.lambda(e.row + 2)};
    if (e.with_reactions) {
      e.cfg.add_point(e.loads, e.joint.marker_j, e.pt_j, scale(T(-1.0), l));
      e.cfg.add_point(e.loads, e.joint.marker_i, e.pt_i, scale(T(1.0) - sc, l));
      e.cfg.add_point(e.loads, e.joint.marker_i2, ptb, scale(sc, l));
    }
    if (!e.coordinate_rows.empty()) e.coordinate_rows[e.coordinate] = dot(sub(pb, e.p_i), l);
    e.row += 3;
    ++e.coordinate;
  }

  /// The projection of marker j's origin on the segment.
  static void initial_coordinates(const Configuration<double>& cfg, const Joint& j, std::span<double> s) {
    auto at = [&](int m) {
      const V3<double> g = cfg.position(cfg.point(m));
      return Vector3(g[0], g[1], g[2]);
    };
    const Vector3 a = at(j.marker_i), b = at(j.marker_i2), c = at(j.marker_j);
    s[0] = (c - a).dot(b - a) / (b - a).squaredNorm();
  }
};

}  // namespace shimmy::assemble::joints
