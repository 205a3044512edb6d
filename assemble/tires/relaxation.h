#pragma once
/// \file The point-contact tire with relaxation (REFERENCE.md section 4): the slip of the
/// contact point itself relaxes over the relaxation length.

#include "assemble/element_reader.h"
#include "assemble/tires/contact.h"

namespace shimmy::assemble::tires {

struct Relaxation {
  static constexpr std::string_view name = "relaxation";
  static Relaxation read(ElementReader& /*r*/) { return {}; }
  template <typename T, typename P>
  void adjust_slip(TireContact<T>& /*c*/, const P& /*p*/) const {}
};

}  // namespace shimmy::assemble::tires
