#pragma once
/// \file Every force-element kind, by its `type` in model.toml. A kind is a struct
/// (forces/*.h) with
///   name               its type name
///   read(r, f)         its keys beyond i
///   apply(cfg, f, l)   its generalised loads, templated on the number type
///   check(cfg, f, e)   (optional) errors at an operating point outside its data
/// A new kind is one new file and one entry in ForceKinds.

#include "assemble/forces/applied.h"
#include "assemble/forces/spring_damper.h"
#include "assemble/kinds.h"

namespace shimmy::assemble {

using ForceKinds = Kinds<forces::Translational, forces::Rotational, forces::Applied>;

}  // namespace shimmy::assemble
