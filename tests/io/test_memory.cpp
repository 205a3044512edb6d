#include "io/memory.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <utility>
#include <vector>

namespace {

using shimmy::io::reserve_heap_in_huge_pages;  // NOLINT(misc-unused-using-decls)

/// Minor page faults of the calling thread so far (Linux RUSAGE_THREAD).
long thread_faults() {
  rusage r{};
  getrusage(RUSAGE_THREAD, &r);
  return r.ru_minflt;
}

/// Faults of the calling thread while it allocates and writes `bytes` in blocks of a dense
/// complex 206 x 206 matrix (what a thread of shimmy-analyse allocates on the nose gear).
long faults_of_first_allocations(std::size_t bytes) {
  constexpr std::size_t block = 206 * 206 * 16;
  std::vector<void*> blocks;
  const long before = thread_faults();
  for (std::size_t done = 0; done + block <= bytes; done += block) {
    void* p = std::malloc(block);
    std::memset(p, 1, block);
    blocks.push_back(p);
  }
  const long faults = thread_faults() - before;
  for (void* p : blocks) std::free(p);
  return faults;
}

}  // namespace

TEST(Memory, AReservedHeapServesAThreadsFirstAllocationsWithoutSmallPageFaults) {
  constexpr std::size_t mb = std::size_t{1} << 20;
  shimmy::io::keep_freed_memory();  // as shimmy-analyse runs: freed blocks stay in the heap
  // Each in a fresh thread: its own malloc arena, nothing of it touched yet.
  long plain = 0, reserved = 0;
  bool available = false;
  std::thread([&] { plain = faults_of_first_allocations(8 * mb); }).join();
  std::thread([&] {
    available = reserve_heap_in_huge_pages(16 * mb);
    reserved = faults_of_first_allocations(8 * mb);
  }).join();
  if (!available) GTEST_SKIP() << "no transparent huge pages on request here (or SHIMMY_MALLOC_TUNING=0)";
  // 8 MB in 4 KiB pages is 2,000 faults; from the reserved block, the few small pages
  // outside its 2 MiB-aligned part, or none (and about as many again where the kernel has
  // no huge page free).
  EXPECT_GT(plain, 1500);
  EXPECT_LT(reserved, plain / 4) << "plain " << plain;
  // Too small to hold a huge page inside: nothing done.
  EXPECT_FALSE(reserve_heap_in_huge_pages(3 * mb / 2));
}

TEST(Memory, AHeapReservedInTheBackgroundFaultsTheBlockInAndLeavesTheCallersDataAlone) {
  constexpr std::size_t mb = std::size_t{1} << 20;
  constexpr std::size_t block = 206 * 206 * 16;
  shimmy::io::keep_freed_memory();
  std::size_t changed = 0, pages = 0, resident = 0;
  bool reserved = false, faulted = false;
  // Faulted in by another thread while this one allocates and writes in the same block: the
  // other's faults must not write a byte of it (a zero written per huge page would land on
  // this thread's data). Afterwards every page of the block is resident.
  std::thread([&] {
    std::vector<unsigned char*> blocks;
    std::pair<std::uintptr_t, std::uintptr_t> range{0, 0};
    {
      shimmy::io::HeapReservation heap(16 * mb);
      range = heap.range();
      for (std::size_t done = 0; done + block <= 8 * mb; done += block) {
        auto* p = static_cast<unsigned char*>(std::malloc(block));
        std::memset(p, 0xa5, block);
        blocks.push_back(p);
      }
      faulted = heap.finish();
    }
    for (unsigned char* p : blocks)
      for (std::size_t i = 0; i < block; ++i) changed += p[i] != 0xa5;
    reserved = range.second > range.first;
    if (reserved) {
      const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
      pages = (range.second - range.first) / page;
      std::vector<unsigned char> in(pages);
      if (mincore(reinterpret_cast<void*>(range.first), range.second - range.first, in.data()) == 0)
        for (unsigned char c : in) resident += c & 1;
    }
    for (unsigned char* p : blocks) std::free(p);
  }).join();
  EXPECT_EQ(changed, 0u) << "bytes of the caller's blocks changed while the heap was faulted in";
  if (!reserved) GTEST_SKIP() << "no transparent huge pages on request here (or SHIMMY_MALLOC_TUNING=0)";
  if (!faulted) GTEST_SKIP() << "the kernel has no MADV_POPULATE_WRITE (Linux before 5.14)";
  EXPECT_EQ(pages, 4096u);  // 16 MiB in 4 KiB pages, the block's 2 MiB-aligned part
  EXPECT_EQ(resident, pages) << "pages of the reserved block not faulted in";
}
