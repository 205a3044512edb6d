#include "io/memory.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>

namespace shimmy::io {

void advise_huge_pages(void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::size_t k_huge = std::size_t{2} << 20;
  if (bytes < 2 * k_huge) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + k_huge - 1) & ~(k_huge - 1);
  const std::uintptr_t last = (begin + bytes) & ~(k_huge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace shimmy::io
