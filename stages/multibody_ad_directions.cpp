// The multibody model in ad::Directions (stages/multibody_ad.h), compiled here alone: F and
// F_u [x y] in one pass, the product of each sweep of an iterative refinement.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Directions)
}  // namespace shimmy::assemble
