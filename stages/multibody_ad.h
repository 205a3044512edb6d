#pragma once
/// \file The multibody model's residual and mass products (assemble/multibody.h) in the AD
/// numbers of AutoDiffSystem (analyse/system.h), declared here and compiled once each in a
/// unit of its own (multibody_ad_*.cpp, the library shimmy::multibody_ad). Every unit that
/// builds an AutoDiffSystem<Multibody> includes this header and links the library: it then
/// compiles only the adapter, and the release build compiles the instantiations side by
/// side, none of them as long as the one unit that held them all (the duals' operators are
/// always inlined, dual.h: 98 s in one unit).

#include "analyse/dual.h"
#include "analyse/tape.h"
#include "assemble/multibody.h"

#include <span>

namespace shimmy::assemble {

namespace ad {
using Forward = analyse::Dual<double, 12>;                                   // F_u, F_p, B by colours
using Directions = analyse::Dual<double, 2>;                                 // F and F_u [x y]
using Second = analyse::Dual<analyse::Dual<double, 1>, 1>;                   // bilinear forms
using Hessian = analyse::Dual<analyse::Dual<double, 2>, 8>;                  // d(F_u x)/du by colours
using Third = analyse::Dual<analyse::Dual<analyse::Dual<double, 1>, 1>, 1>;  // trilinear forms
using Reverse = analyse::Taped<analyse::Dual<double, 2>>;                    // rows w^H d(F_u v)/du
using Chunk4 = analyse::Dual<double, 4>;                                     // bench_derivatives' widths
using Chunk8 = analyse::Dual<double, 8>;
}  // namespace ad

// The residual in T, and (WITH_MASS) the mass products B(u) z.
#define SHIMMY_MULTIBODY_RHS(EXTERN, T) \
  EXTERN template void Multibody::rhs<T>(std::span<const T>, std::span<const T>, std::span<T>) const;
#define SHIMMY_MULTIBODY_MASS(EXTERN, T)                                                                    \
  EXTERN template void Multibody::mass_times<T>(std::span<const T>, std::span<const T>, std::span<const T>, \
                                                std::span<T>) const;

SHIMMY_MULTIBODY_RHS(extern, ad::Forward)
SHIMMY_MULTIBODY_MASS(extern, ad::Forward)
SHIMMY_MULTIBODY_RHS(extern, ad::Directions)
SHIMMY_MULTIBODY_RHS(extern, ad::Second)
SHIMMY_MULTIBODY_MASS(extern, ad::Second)
SHIMMY_MULTIBODY_RHS(extern, ad::Hessian)
SHIMMY_MULTIBODY_MASS(extern, ad::Hessian)
SHIMMY_MULTIBODY_RHS(extern, ad::Third)
SHIMMY_MULTIBODY_RHS(extern, ad::Reverse)
SHIMMY_MULTIBODY_RHS(extern, ad::Chunk4)
SHIMMY_MULTIBODY_RHS(extern, ad::Chunk8)

}  // namespace shimmy::assemble
