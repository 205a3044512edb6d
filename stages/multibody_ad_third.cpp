// The multibody model in ad::Third (stages/multibody_ad.h), compiled here alone.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Third)
}  // namespace shimmy::assemble
