// The multibody model in ad::Hessian (stages/multibody_ad.h), compiled here alone.
#include "stages/multibody_ad.h"

#include "analyse/system.h"

#include <tuple>

// The numbers AutoDiffSystem::second_derivatives evaluates the model in: this unit's.
static_assert(std::tuple_size_v<decltype(shimmy::assemble::ad::Hessian::d)> ==
                  shimmy::analyse::AutoDiffSystem<shimmy::assemble::Multibody>::k_hessian_lanes,
              "ad::Hessian's outer lanes must be AutoDiffSystem's k_hessian_lanes");

namespace shimmy::assemble {
SHIMMY_MULTIBODY_RHS(, ad::Hessian)
SHIMMY_MULTIBODY_MASS(, ad::Hessian)
}  // namespace shimmy::assemble
