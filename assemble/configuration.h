#pragma once
/// \file The bodies of a model at one state, on any number type: each body's frame (pose,
/// velocities, modal coordinates), where a marker is and how it moves, and the virtual work
/// of forces, vectors and torques on markers as generalised loads (REFERENCE.md section 2).
/// Every element kind (joints/, forces/, tires/) is written against this.
///
/// Markers on flexible bodies sit on interface masters and move and rotate with the modes
/// (small rotations Phi eta of the master): a force on such a marker also does work on the
/// modal coordinates through the master's rows of the mode shapes.

#include "assemble/kinematics.h"
#include "assemble/layout.h"
#include "assemble/model.h"

#include <optional>
#include <span>
#include <vector>

namespace shimmy::assemble {

/// A body's current pose and velocities (ground: identity, zero).
template <typename T>
struct Frame {
  V3<T> r{}, v{}, w{};  // w in body axes
  M3<T> a{};
  std::vector<T> eta, eta_dot;
};

/// A generalised force on a body: global force, body-axes torque, modal forces.
template <typename T>
struct Load {
  V3<T> f{}, n{};
  std::vector<T> q;
};

/// Loads of every body, indexed body + 1 (slot 0: ground, which takes none).
template <typename T>
using Loads = std::vector<Load<T>>;

/// A marker now: its body, its position and axes in body coordinates.
template <typename T>
struct Point {
  int body = -1;
  V3<T> s{};
  M3<T> axes{};  // rows: x, y, z axes in body coordinates
};

template <typename T>
class Configuration {
 public:
  Configuration(const Model& model, const Layout& layout, std::span<const T> u, std::span<const T> p)
      : model_(model), layout_(layout), p_(p), frames_(layout.bodies + 1), markers_(model.markers.size()) {
    frames_[0].a = {V3<T>{T(1.0), T(0.0), T(0.0)}, V3<T>{T(0.0), T(1.0), T(0.0)}, V3<T>{T(0.0), T(0.0), T(1.0)}};
    for (int b = 0; b < layout.bodies; ++b) {
      Frame<T>& fr = frames_[b + 1];
      const int q = layout.q(b), v = layout.v(b), nm = layout.modes[b];
      fr.r = {u[q], u[q + 1], u[q + 2]};
      fr.a = mb::rotation(&u[q + 3]);
      fr.v = {u[v], u[v + 1], u[v + 2]};
      fr.w = {u[v + 3], u[v + 4], u[v + 5]};
      fr.eta.assign(u.begin() + layout.eta(b), u.begin() + layout.eta(b) + nm);
      fr.eta_dot.assign(u.begin() + layout.eta_dot(b), u.begin() + layout.eta_dot(b) + nm);
    }
  }
  Configuration(const Configuration&) = delete;
  Configuration& operator=(const Configuration&) = delete;

  [[nodiscard]] const Model& model() const { return model_; }
  [[nodiscard]] const Layout& layout() const { return layout_; }
  [[nodiscard]] std::span<const T> parameters() const { return p_; }
  /// The frame of body b (-1: ground).
  [[nodiscard]] const Frame<T>& frame(int body) const { return frames_[body + 1]; }
  [[nodiscard]] Loads<T> zero_loads() const {
    Loads<T> loads(layout_.bodies + 1);
    for (int b = 0; b < layout_.bodies; ++b) loads[b + 1].q.assign(layout_.modes[b], T(0.0));
    return loads;
  }

  /// Where marker m is now, in its body's coordinates: on an interface master of a flexible
  /// body displaced by Psi eta and turned by Phi eta. Kept for the configuration's life
  /// (a marker serves several elements: the nose gear's trunnion five).
  [[nodiscard]] const Point<T>& point(int marker) const {
    std::optional<Point<T>>& kept = markers_[marker].point;
    if (!kept) kept = point_now(marker);
    return *kept;
  }
  /// A marker's point in global coordinates.
  [[nodiscard]] V3<T> position(const Point<T>& pt) const {
    const Frame<T>& fb = frame(pt.body);
    return mb::add(fb.r, mb::mul(fb.a, pt.s));
  }
  /// Marker m's global position (kept, as its point).
  [[nodiscard]] const V3<T>& position_of(int marker) const {
    std::optional<V3<T>>& kept = markers_[marker].position;
    if (!kept) kept = position(point(marker));
    return *kept;
  }
  /// A marker's point, and its global position and velocity (with Psi eta' on a flexible body).
  void where(int marker, Point<T>& pt, V3<T>& pos, V3<T>& vel) const {
    pt = point(marker);
    pos = position_of(marker);
    std::optional<V3<T>>& kept = markers_[marker].velocity;
    if (!kept) {
      const Frame<T>& fb = frame(pt.body);
      V3<T> rel = mb::cross(fb.w, pt.s);
      const Marker& mk = model_.markers[marker];
      if (mk.interface >= 0)
        mb::add_modal(rel, model_.bodies[mk.body].flexible->psi_masters, 6 * mk.interface, fb.eta_dot);
      kept = mb::add(fb.v, mb::mul(fb.a, rel));
    }
    vel = *kept;
  }
  /// The global angular velocity of a marker's axes: the body's, plus on a flexible body the
  /// modes' rotation rate at its interface master (Phi eta').
  [[nodiscard]] V3<T> angular_velocity(int marker) const {
    const Marker& mk = model_.markers[marker];
    const Frame<T>& fb = frame(mk.body);
    V3<T> w = fb.w;
    if (mk.interface >= 0)
      mb::add_modal(w, model_.bodies[mk.body].flexible->psi_masters, 6 * mk.interface + 3, fb.eta_dot);
    return mb::mul(fb.a, w);
  }
  /// Axis k of a marker's point, global.
  [[nodiscard]] V3<T> axis(const Point<T>& pt, int k) const { return mb::mul(frame(pt.body).a, pt.axes[k]); }

  /// Virtual work of a global force w at the marker's point.
  void add_point(Loads<T>& loads, int marker, const Point<T>& pt, const V3<T>& w) const {
    if (pt.body < 0) return;
    Load<T>& l = loads[pt.body + 1];
    const V3<T> wb = mb::mul_t(frame(pt.body).a, w);
    l.f = mb::add(l.f, w);
    l.n = mb::add(l.n, mb::cross(pt.s, wb));
    const Marker& mk = model_.markers[marker];
    if (mk.interface >= 0)
      mb::add_modal_transpose(l.q, model_.bodies[mk.body].flexible->psi_masters, 6 * mk.interface, wb);
  }
  /// Virtual work of w on axis k of the marker's point pt (body coordinates pt.axes[k]): the
  /// body's virtual rotation turns the axis as it is, pt.axes[k] x A^T w. On a flexible body
  /// the modes turn it by (Phi eta) x a0 (point: a = a0 + (Phi eta) x a0, linear in eta),
  /// so their virtual rotation works through the undeformed axis a0 x A^T w: the reactions
  /// stay the exact variation of the joint's equations (ideal: they do no work on any
  /// motion the joint allows, modal or rigid).
  void add_vector(Loads<T>& loads, int marker, const Point<T>& pt, int k, const V3<T>& w) const {
    const Marker& mk = model_.markers[marker];
    if (mk.body < 0) return;
    Load<T>& l = loads[mk.body + 1];
    const V3<T> wb = mb::mul_t(frame(mk.body).a, w);
    l.n = mb::add(l.n, mb::cross(pt.axes[k], wb));
    if (mk.interface >= 0)
      mb::add_modal_transpose(l.q, model_.bodies[mk.body].flexible->psi_masters, 6 * mk.interface + 3,
                              mb::cross(mb::lift<T>(mk.axes.col(k)), wb));
  }
  /// Virtual work of a global torque at the marker.
  void add_torque(Loads<T>& loads, int marker, const V3<T>& tau) const {
    const Marker& mk = model_.markers[marker];
    if (mk.body < 0) return;
    Load<T>& l = loads[mk.body + 1];
    const V3<T> tb = mb::mul_t(frame(mk.body).a, tau);
    l.n = mb::add(l.n, tb);
    if (mk.interface >= 0)
      mb::add_modal_transpose(l.q, model_.bodies[mk.body].flexible->psi_masters, 6 * mk.interface + 3, tb);
  }

 private:
  const Model& model_;
  const Layout& layout_;
  std::span<const T> p_;
  std::vector<Frame<T>> frames_;

  [[nodiscard]] Point<T> point_now(int marker) const {
    const Marker& mk = model_.markers[marker];
    Point<T> pt;
    pt.body = mk.body;
    for (int k = 0; k < 3; ++k) pt.axes[k] = mb::lift<T>(mk.axes.col(k));
    if (mk.interface < 0) {
      pt.s = eval3<T>(mk.position, p_);
      return pt;
    }
    const FlexibleData& fx = *model_.bodies[mk.body].flexible;
    const std::vector<T>& eta = frame(mk.body).eta;
    V3<T> disp{T(0.0), T(0.0), T(0.0)}, rot{T(0.0), T(0.0), T(0.0)};
    mb::add_modal(disp, fx.psi_masters, 6 * mk.interface, eta);
    mb::add_modal(rot, fx.psi_masters, 6 * mk.interface + 3, eta);
    pt.s = mb::add(mb::lift<T>(fx.master_positions.col(mk.interface)), disp);
    for (int k = 0; k < 3; ++k) pt.axes[k] = mb::add(pt.axes[k], mb::cross(rot, pt.axes[k]));
    return pt;
  }
  // What is known of each marker at this state, computed on first use.
  struct Kept {
    std::optional<Point<T>> point;
    std::optional<V3<T>> position, velocity;
  };
  mutable std::vector<Kept> markers_;
};

}  // namespace shimmy::assemble
