#pragma once
/// \file Memory hints for large arrays.
///
/// Page faults on first touch are a sizeable part of the time of a large reduction (a
/// 300k-DOF part's factor is gigabytes); 2 MiB transparent huge pages take most of that
/// away. The measurements are in docs/performance.md, "Memory".

#include <cstddef>
#include <cstdint>
#include <thread>
#include <utility>

namespace shimmy::io {

/// The size of a transparent huge page on x86-64 Linux [bytes].
inline constexpr std::size_t k_huge_page_bytes = std::size_t{2} << 20;

/// Asks the kernel to back [data, data + bytes) with transparent huge pages (Linux
/// madvise MADV_HUGEPAGE). Call before first touching freshly allocated memory: large
/// sparse matrices then fault in 2 MiB pages instead of 4 KiB ones. A no-op where
/// unsupported.
void advise_huge_pages(void* data, std::size_t bytes);

/// Maps `bytes` (a multiple of 2 MiB) of fresh memory aligned to 2 MiB, advised for
/// transparent huge pages: a block of its own, whose first touch faults a few huge pages in
/// instead of thousands of small ones (for buffers that a thread fills once and reuses, such
/// as the AD tape's). Throws std::bad_alloc when the kernel refuses the mapping.
[[nodiscard]] void* map_huge_pages(std::size_t bytes);
/// Unmaps a block of `map_huge_pages` (the same `bytes`).
void unmap_huge_pages(void* data, std::size_t bytes) noexcept;

/// Sets glibc's malloc up for programs that allocate, free and allocate again arrays of
/// hundreds of MB, where every first touch of fresh memory costs (docs/performance.md):
///  - huge pages: when the kernel gives transparent huge pages only on request
///    (`/sys/kernel/mm/transparent_hugepage/enabled` is "madvise"), `glibc.malloc.hugetlb=1`
///    makes every large allocation eligible;
///  - no mmap: with `glibc.malloc.mmap_max=0` large blocks come from the heap too, so memory
///    freed by one step is reused by the next instead of being unmapped and faulted in
///    anew (measured in docs/performance.md, "Memory").
/// glibc reads its tunables only at start-up, so the program re-executes itself once with
/// them in GLIBC_TUNABLES. Call first in main, before any thread starts. Returns normally
/// (and does nothing) when the tunables are set already, when SHIMMY_MALLOC_TUNING=0, or
/// when the re-execution fails.
void tune_malloc_for_large_arrays(char** argv);

/// Gives the pages of freed heap blocks back to the kernel (glibc's malloc_trim). With
/// mmap_max=0 a freed block stays resident until malloc reuses it, which it cannot for a
/// larger allocation: call after releasing large arrays and before allocating one larger
/// than any of them (docs/performance.md, "Memory"). A no-op without glibc.
void release_free_memory();

/// Keeps freed memory in the process, set from inside it (glibc's mallopt; no
/// re-execution): for programs that free and allocate the same megabytes many times a
/// second on several threads (shimmy-analyse's curves, each Newton step's dense factors and
/// AD buffers), where every block handed back to the kernel is faulted in again at the next
/// allocation.
///  - M_MMAP_MAX = 0: blocks of more than 128 KiB (a 206-state complex dense matrix is
///    680 KB) come from the heap instead of a fresh mapping each time. On the nose gear's
///    map, two threads: 1.6 -> 0.78 s, kernel time 0.65 -> 0.05 s.
///  - M_TRIM_THRESHOLD = 1 GiB: the top of the heap is not trimmed either. On the same
///    map: 1.65 -> 1.50 s, kernel time 0.22 -> 0.08 s. Not for the reduction, whose peak it
///    raised by 3 %.
/// The same as the tunable glibc.malloc.mmap_max=0 that `tune_malloc_for_large_arrays`
/// sets, without its huge pages and without the re-execution (0.04 s per process).
/// Call first in main, before any thread starts. Does nothing when SHIMMY_MALLOC_TUNING=0,
/// or without glibc.
void keep_freed_memory();

/// Grows the calling thread's malloc heap (its arena) by `bytes` in transparent huge pages,
/// faulted in, and frees them again: with `keep_freed_memory` the block stays in the heap,
/// and the thread's next allocations up to that size touch no fresh page. The block starts
/// on a 2 MiB boundary behind a pad (less than 2 MiB, allocated until the thread ends and
/// never touched). For threads that allocate megabytes of dense matrices in their first
/// milliseconds (shimmy-analyse's), where each 4 KiB first touch costs about 10 us (on a
/// virtual machine). False (nothing done) without glibc, without transparent huge pages on
/// request, or when SHIMMY_MALLOC_TUNING=0.
bool reserve_heap_in_huge_pages(std::size_t bytes);

/// `reserve_heap_in_huge_pages` for the calling thread, with the faulting done meanwhile by
/// a thread of its own (madvise MADV_POPULATE_WRITE, which fills the page tables without
/// writing a byte), joined when the object goes: the caller goes on at once, and its
/// allocations may use the block while it is faulted in. shimmy-analyse's main thread
/// reads its model meanwhile (the 16 MiB took 1.2 ms of its set-up, and now and then
/// 20 ms, where the machine's host backs the pages anew). Nothing is faulted in ahead on a
/// kernel without MADV_POPULATE_WRITE (Linux before 5.14) or without a thread to spare.
class HeapReservation {
 public:
  explicit HeapReservation(std::size_t bytes);
  HeapReservation(const HeapReservation&) = delete;
  HeapReservation& operator=(const HeapReservation&) = delete;
  ~HeapReservation();
  /// The block's 2 MiB-aligned range [first, last) handed to the other thread; empty where
  /// none was.
  [[nodiscard]] std::pair<std::uintptr_t, std::uintptr_t> range() const { return range_; }
  /// Waits for the other thread; whether it faulted the range in (false where none was, and
  /// where the kernel refused MADV_POPULATE_WRITE).
  bool finish();

 private:
  std::pair<std::uintptr_t, std::uintptr_t> range_{0, 0};
  bool faulted_ = false;  // written by the thread, read after it is joined
  std::thread thread_;
};

/// Resident memory of this process now and at its peak (Linux VmRSS and VmHWM) [MiB];
/// zeros where unavailable.
struct ResidentMemory {
  double current_mib = 0.0;
  double peak_mib = 0.0;
};
[[nodiscard]] ResidentMemory resident_memory();

}  // namespace shimmy::io
