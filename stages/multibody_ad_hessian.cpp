// The multibody model in ad::Hessian (stages/multibody_ad.h), compiled here alone.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Hessian)
SHIMMY_MULTIBODY_MASS(, ad::Hessian)
}  // namespace shimmy::assemble
