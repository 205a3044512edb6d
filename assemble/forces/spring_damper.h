#pragma once
/// \file Spring-dampers between markers i and j: a force (translational, along the line of
/// the origins) or a moment (rotational, about z_i) of
///   F = k (x - x0) + c x' + preload + s_k spring(x - x0) + s_c damper(x')
/// with x the distance of the origins or the angle from x_i to x_j about z_i, spring and
/// damper optional tabulated curves (a shock absorber's progressive spring, a shimmy
/// damper's quadratic law) scaled by s_k, s_c. A positive F pulls the markers together
/// (tension) or turns j back towards i.

#include "assemble/configuration.h"
#include "assemble/curve.h"
#include "assemble/element_reader.h"

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

namespace shimmy::assemble::forces {

/// A spring-damper's deflection from its free value, its rate, and its line of action (global).
template <typename T>
struct Stretch {
  T x, rate;
  V3<T> dir;
};

template <bool Rotational>
struct SpringDamper {
  static constexpr std::string_view name = Rotational ? "rotational" : "translational";

  static void read(ElementReader& r, ForceElement& f) {
    f.marker_j = r.marker("j");
    f.stiffness = r.value_or("stiffness", 0.0, Rotational ? "N m/rad" : "N/m", 0.0, 1e300);
    f.damping = r.value_or("damping", 0.0, Rotational ? "N m s/rad" : "N s/m", 0.0, 1e300);
    f.preload = r.value_or("preload", 0.0, Rotational ? "N m" : "N", -1e300, 1e300);
    f.free_value = r.value_or(Rotational ? "free_angle" : "free_length", 0.0, Rotational ? "rad" : "m", -1e300, 1e300);
    if (r.has("spring_curve")) f.spring = r.curve("spring_curve");
    if (r.has("damper_curve")) f.damper = r.curve("damper_curve");
    f.spring_scale = r.value_or("spring_scale", 1.0, "1", 0.0, 1e300);
    f.damper_scale = r.value_or("damper_scale", 1.0, "1", 0.0, 1e300);
  }

  template <typename T>
  static Stretch<T> stretch(const Configuration<T>& cfg, const ForceElement& fe, const Point<T>& pti,
                            const Point<T>& ptj, const V3<T>& pi, const V3<T>& vi, const V3<T>& pj, const V3<T>& vj) {
    using namespace mb;
    using std::atan2;
    using std::sqrt;
    const auto p = cfg.parameters();
    if constexpr (!Rotational) {
      const V3<T> d = sub(pj, pi);
      const T len = sqrt(dot(d, d));
      const V3<T> dir = scale(T(1.0) / len, d);
      return {len - fe.free_value.eval<T>(p), dot(dir, sub(vj, vi)), dir};
    } else {
      const Frame<T>&fi = cfg.frame(pti.body), &fj = cfg.frame(ptj.body);
      const V3<T> zi = mul(fi.a, pti.axes[2]), xi = mul(fi.a, pti.axes[0]), xj = mul(fj.a, ptj.axes[0]);
      const V3<T> wi = cfg.angular_velocity(fe.marker_i), wj = cfg.angular_velocity(fe.marker_j);
      return {atan2(dot(cross(xi, xj), zi), dot(xi, xj)) - fe.free_value.eval<T>(p), dot(sub(wj, wi), zi), zi};
    }
  }

  template <typename T>
  static void apply(const Configuration<T>& cfg, const ForceElement& fe, Loads<T>& loads) {
    using namespace mb;
    const auto p = cfg.parameters();
    Point<T> pti, ptj;
    V3<T> pi, vi, pj, vj;
    cfg.where(fe.marker_i, pti, pi, vi);
    cfg.where(fe.marker_j, ptj, pj, vj);
    const auto [x, xdot, dir] = stretch<T>(cfg, fe, pti, ptj, pi, vi, pj, vj);
    T force = fe.stiffness.eval<T>(p) * x + fe.damping.eval<T>(p) * xdot + fe.preload.eval<T>(p);
    if (!fe.spring.empty()) force = force + fe.spring_scale.eval<T>(p) * spline(fe.spring, x);
    if (!fe.damper.empty()) force = force + fe.damper_scale.eval<T>(p) * spline(fe.damper, xdot);
    if constexpr (!Rotational) {
      cfg.add_point(loads, fe.marker_i, pti, scale(force, dir));
      cfg.add_point(loads, fe.marker_j, ptj, scale(-force, dir));
    } else {
      cfg.add_torque(loads, fe.marker_i, scale(force, dir));
      cfg.add_torque(loads, fe.marker_j, scale(-force, dir));
    }
  }

  /// A deflection outside the spring curve's table is an error at an operating point: the
  /// extrapolation is not the model.
  static void check(const Configuration<double>& cfg, const ForceElement& fe, std::vector<std::string>& errors) {
    if (fe.spring.empty()) return;
    const Point<double> pi = cfg.point(fe.marker_i), pj = cfg.point(fe.marker_j);
    const V3<double> rest{};
    const double x = stretch<double>(cfg, fe, pi, pj, cfg.position(pi), rest, cfg.position(pj), rest).x;
    if (x < fe.spring.x.front() || x > fe.spring.x.back())
      errors.push_back(
          fmt::format("{}: force element '{}': the deflection {:.6g} is outside its spring curve "
                      "[{:.6g}, {:.6g}] at this equilibrium",
                      fe.source, fe.name, x, fe.spring.x.front(), fe.spring.x.back()));
  }
};

using Translational = SpringDamper<false>;
using Rotational = SpringDamper<true>;

}  // namespace shimmy::assemble::forces
