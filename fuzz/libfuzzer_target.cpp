// One libFuzzer program per target (SHIMMY_FUZZ_TARGET names it): preset `fuzz`, and
// fuzz/run.sh for the runs.
#include "fuzz/harnesses.h"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)shimmy::fuzz::run_one(shimmy::fuzz::Target::SHIMMY_FUZZ_TARGET, {data, size});
  return 0;
}
