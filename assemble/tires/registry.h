#pragma once
/// \file Every tire model, by its `model` in model.toml. A model is a struct (tires/*.h),
/// held by value in the Tire's variant (templated AD code cannot call virtual functions),
/// with
///   name                    its model name
///   read(r)                 its own keys, returning the model
///   adjust_slip(c, p)       which slip relaxes (see tires/contact.h)
///   yaw_moment(c, |V_x|, p) (optional) a moment about the runway normal acting directly
/// A new model is one new file and one entry in TireModel.

#include "assemble/kinds.h"
#include "assemble/tires/relaxation.h"
#include "assemble/tires/straight_tangent.h"
#include "assemble/tires/tread_width.h"

#include <variant>

namespace shimmy::assemble {

using TireModel = std::variant<tires::Relaxation, tires::StraightTangentString, tires::TreadWidth>;

namespace tires {
template <typename V>
struct ModelsOf;
template <typename... K>
struct ModelsOf<std::variant<K...>> {
  using type = Kinds<K...>;
};
}  // namespace tires
using TireModels = tires::ModelsOf<TireModel>::type;

/// The model called `name` (one of TireModels::names), with its keys read.
[[nodiscard]] inline TireModel read_tire_model(int kind, ElementReader& r) {
  TireModel m;
  TireModels::visit(kind, [&](auto k) { m = decltype(k)::type::read(r); });
  return m;
}

}  // namespace shimmy::assemble
