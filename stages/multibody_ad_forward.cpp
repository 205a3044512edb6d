// The multibody model in ad::Forward (stages/multibody_ad.h), compiled here alone.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Forward)
SHIMMY_MULTIBODY_MASS(, ad::Forward)
}  // namespace shimmy::assemble
