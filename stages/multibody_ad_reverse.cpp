// The multibody model in ad::Reverse (stages/multibody_ad.h), compiled here alone.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Reverse)
}  // namespace shimmy::assemble
