#pragma once
/// \file The straight-tangent approximation of the von Schlippe stretched string: the slip of
/// the leading contact point, a = contact_half_length ahead of the contact (ahead: against
/// the runway's motion), is what relaxes. It adds w x (-a t) to the contact's velocity, so
/// the wheel's yaw rate enters the slip.

#include "assemble/element_reader.h"
#include "assemble/tires/contact.h"

namespace shimmy::assemble::tires {

struct StraightTangentString {
  static constexpr std::string_view name = "string";
  Value contact_half_length;  // a [m]

  static StraightTangentString read(ElementReader& r) { return {r.value("contact_half_length", "m", 0.0, 1e300)}; }
  template <typename T, typename P>
  void adjust_slip(TireContact<T>& c, const P& p) const {
    using namespace mb;
    const V3<T> ahead = scale(-contact_half_length.eval<T>(p), c.runway_direction);
    c.slip = add(c.slip, cross(c.angular_velocity, ahead));
  }
};

}  // namespace shimmy::assemble::tires
