// The multibody model in ad::Second (stages/multibody_ad.h), compiled here alone.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Second)
SHIMMY_MULTIBODY_MASS(, ad::Second)
}  // namespace shimmy::assemble
