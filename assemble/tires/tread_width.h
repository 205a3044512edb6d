#pragma once
/// \file The point-contact tire with relaxation plus the tread-width moment (I. J. M. Besselink,
/// Shimmy of Aircraft Main Landing Gears, TU Delft 2000, chapter 3): a tire of finite width that
/// yaws while rolling scrubs its contact patch, which gives an aligning moment against the
/// yaw rate psi' (about the runway normal), acting directly, not relaxed:
///   M_tw = -(kappa / |V_x|) psi',   kappa = tread_width_coefficient [N m^2/rad].
/// It is zero at every equilibrium and adds yaw damping kappa / V to the linearised gear.

#include "assemble/element_reader.h"
#include "assemble/tires/contact.h"

namespace shimmy::assemble::tires {

struct TreadWidth {
  static constexpr std::string_view name = "tread_width";
  Value coefficient;  // kappa [N m^2/rad]

  static TreadWidth read(ElementReader& r) { return {r.value("tread_width_coefficient", "N m^2/rad", 0.0, 1e300)}; }
  template <typename T, typename P>
  void adjust_slip(TireContact<T>& /*c*/, const P& /*p*/) const {}
  /// The moment about the runway normal (+z), at |V_x| = vx_abs.
  template <typename T, typename P>
  T yaw_moment(const TireContact<T>& c, const T& vx_abs, const P& p) const {
    return -coefficient.eval<T>(p) * c.angular_velocity[2] / vx_abs;
  }
};

}  // namespace shimmy::assemble::tires
