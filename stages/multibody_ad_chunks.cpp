// The multibody model in the chunk widths bench_derivatives compares (stages/multibody_ad.h):
// a unit no stage links.
#include "stages/multibody_ad.h"

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Chunk4)
SHIMMY_MULTIBODY_RHS(, ad::Chunk8)
}  // namespace shimmy::assemble
