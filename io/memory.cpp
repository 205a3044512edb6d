#include "io/memory.h"

#include <sys/mman.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <new>
#include <string>
#include <system_error>
#include <utility>

namespace shimmy::io {
namespace {
/// SHIMMY_MALLOC_TUNING=0 turns every malloc setting of this file off.
bool tuning_opted_out() {
  const char* opt_out = std::getenv("SHIMMY_MALLOC_TUNING");
  return opt_out != nullptr && std::string(opt_out) == "0";
}
/// The kernel's transparent huge page setting, the mode in force in brackets ("always
/// [madvise] never"); empty where the file is missing.
std::string huge_page_mode() {
  std::string mode;
  std::getline(std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled"), mode);
  return mode;
}
}  // namespace

void advise_huge_pages(void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::size_t k_huge = k_huge_page_bytes;
  if (bytes < k_huge) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + k_huge - 1) & ~(k_huge - 1);
  const std::uintptr_t last = (begin + bytes) & ~(k_huge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

void* map_huge_pages(std::size_t bytes) {
  constexpr std::size_t k_huge = k_huge_page_bytes;
  // One huge page more than asked, then what lies outside the 2 MiB-aligned block unmapped.
  void* raw = mmap(nullptr, bytes + k_huge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (start + k_huge - 1) / k_huge * k_huge;
  if (aligned > start) munmap(raw, aligned - start);
  if (const std::uintptr_t end = start + bytes + k_huge; end > aligned + bytes)
    munmap(reinterpret_cast<void*>(aligned + bytes), end - (aligned + bytes));
  void* data = reinterpret_cast<void*>(aligned);
  advise_huge_pages(data, bytes);
  return data;
}

void unmap_huge_pages(void* data, std::size_t bytes) noexcept { munmap(data, bytes); }

void tune_malloc_for_large_arrays(char** argv) {
#ifdef __linux__
  if (tuning_opted_out()) return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string current = tunables != nullptr ? tunables : "";
  if (current.find("glibc.malloc.mmap_max") != std::string::npos) return;  // set already (or by us)
  std::string ours = "glibc.malloc.mmap_max=0";
  if (huge_page_mode().find("[madvise]") != std::string::npos &&
      current.find("glibc.malloc.hugetlb") == std::string::npos) {
    ours = "glibc.malloc.hugetlb=1:" + ours;
  }
  const std::string value = current.empty() ? ours : current + ":" + ours;
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);  // returns only on failure: carry on without
#else
  (void)argv;
#endif
}

void release_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

void keep_freed_memory() {
#if defined(__GLIBC__)
  if (tuning_opted_out()) return;
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

namespace {
/// The pad of `reserve_heap_in_huge_pages` on this thread, freed when the thread ends.
struct HeapPad {
  void* block = nullptr;
  HeapPad() = default;
  HeapPad(const HeapPad&) = delete;
  HeapPad& operator=(const HeapPad&) = delete;
  ~HeapPad() { std::free(block); }
};
}  // namespace

namespace {
/// The block of `reserve_heap_in_huge_pages`: allocated behind its pad, advised into huge
/// pages and freed again (it stays at the top of the heap); the 2 MiB-aligned range of it
/// to fault in, empty where nothing was done.
std::pair<std::uintptr_t, std::uintptr_t> huge_heap_block(std::size_t bytes) {
#if defined(__GLIBC__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t k_huge = k_huge_page_bytes;
  if (tuning_opted_out() || bytes < 2 * k_huge) return {0, 0};
  static const bool available = [] {
    const std::string mode = huge_page_mode();
    return mode.find("[madvise]") != std::string::npos || mode.find("[always]") != std::string::npos;
  }();
  if (!available) return {0, 0};
  // The block comes from the top of the heap, which begins inside a 2 MiB region whose
  // first pages are in use already (a fresh thread's arena header, or the main heap's
  // earlier blocks): a region the kernel can only map in small pages, and the one the next
  // allocations would fill. A pad from the top up to the next 2 MiB boundary, kept
  // allocated and never touched, starts the block on a boundary instead.
  thread_local HeapPad pad;
  void* block = std::malloc(bytes);
  if (block == nullptr) return {0, 0};
  auto begin = reinterpret_cast<std::uintptr_t>(block);
  if (pad.block == nullptr && begin % k_huge != 0) {
    const std::uintptr_t gap = ((begin + k_huge - 1) & ~(k_huge - 1)) - begin;
    constexpr std::uintptr_t header = 2 * sizeof(std::size_t);  // before each block malloc returns
    std::free(block);
    if (gap > 2 * header) pad.block = std::malloc(gap - header);
    block = std::malloc(bytes);
    if (block == nullptr) return {0, 0};
    begin = reinterpret_cast<std::uintptr_t>(block);
  }
  const std::uintptr_t first = (begin + k_huge - 1) & ~(k_huge - 1);
  const std::uintptr_t last = (begin + bytes) & ~(k_huge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  std::free(block);
  return {first, std::max(first, last)};
#else
  (void)bytes;
  return {0, 0};
#endif
}
}  // namespace

bool reserve_heap_in_huge_pages(std::size_t bytes) {
  const auto [first, last] = huge_heap_block(bytes);
  if (first == 0) return false;
  // One write per huge page faults the whole 2 MiB in (or one small page, where the kernel
  // has no huge page to give: then no worse than the allocations' own touches). The block
  // is free again but nothing else of this thread has run since.
  for (std::uintptr_t a = first; a < last; a += k_huge_page_bytes) *reinterpret_cast<volatile char*>(a) = 0;
  return true;
}

HeapReservation::HeapReservation(std::size_t bytes) {
#if defined(MADV_POPULATE_WRITE)
  const auto [first, last] = huge_heap_block(bytes);
  if (first == 0 || last == first) return;
  // The block is free, and this thread's allocations may use it at once: the pages are
  // faulted in without a write (a zero byte written by the other thread could land on this
  // one's data). Where the kernel lacks MADV_POPULATE_WRITE (before Linux 5.14), this
  // thread's own first touches fault them in, still in huge pages.
  range_ = {first, last};
  try {
    thread_ = std::thread([this, first, last] {
      faulted_ = madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE) == 0;
    });
  } catch (const std::system_error&) {
    range_ = {0, 0};  // no thread to spare: the allocations fault the pages in themselves
  }
#else
  (void)bytes;
#endif
}

bool HeapReservation::finish() {
  if (thread_.joinable()) thread_.join();
  return faulted_;
}

HeapReservation::~HeapReservation() { finish(); }

ResidentMemory resident_memory() {
  ResidentMemory out;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    // "VmRSS:    123456 kB"
    const bool rss = line.rfind("VmRSS:", 0) == 0;
    const bool hwm = line.rfind("VmHWM:", 0) == 0;
    if (!rss && !hwm) continue;
    const double mib = std::strtod(line.c_str() + 6, nullptr) / 1024.0;
    (rss ? out.current_mib : out.peak_mib) = mib;
  }
  return out;
}

}  // namespace shimmy::io
