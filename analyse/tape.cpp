#include "analyse/tape.h"

#include <sys/mman.h>

#include <cstdint>

namespace shimmy::analyse::detail {

void* map_huge_pages(std::size_t bytes) {
  constexpr std::size_t huge = HugePageAllocator<char>::k_huge;
  // Map one huge page more than asked, then unmap what lies outside the 2 MiB-aligned block.
  void* raw = mmap(nullptr, bytes + huge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (start + huge - 1) / huge * huge;
  if (aligned > start) munmap(raw, aligned - start);
  if (const std::uintptr_t end = start + bytes + huge; end > aligned + bytes)
    munmap(reinterpret_cast<void*>(aligned + bytes), end - (aligned + bytes));
  void* p = reinterpret_cast<void*>(aligned);
  madvise(p, bytes, MADV_HUGEPAGE);  // a hint: without transparent huge pages, small pages
  return p;
}

void unmap_huge_pages(void* p, std::size_t bytes) noexcept { munmap(p, bytes); }

}  // namespace shimmy::analyse::detail
