#pragma once
/// \file Memory hints for large arrays.
///
/// On the virtual machines shimmy is measured on, a 4 KiB page fault costs about 10 us: the
/// first touch of 2 GB of fresh memory takes 5.5 s, of which 2.9 s in the kernel, and 0.2 s
/// with 2 MiB transparent huge pages (measured, docs/performance.md). A sparse factor of a
/// 300k-DOF part is 1.7 GB, so huge pages are worth a fifth of its factorisation time.

#include <cstddef>

namespace shimmy::io {

/// Asks the kernel to back [data, data + bytes) with transparent huge pages (Linux
/// madvise MADV_HUGEPAGE). Call before first touching freshly allocated memory: large
/// sparse matrices then fault in 2 MiB pages instead of 4 KiB ones. A no-op where
/// unsupported.
void advise_huge_pages(void* data, std::size_t bytes);

/// Makes every large allocation of this process eligible for transparent huge pages, when
/// the kernel gives them only on request (`/sys/kernel/mm/transparent_hugepage/enabled` is
/// "madvise"): the program re-executes itself once with glibc's `glibc.malloc.hugetlb=1`
/// tunable, which glibc reads only at start-up. Call first in main, before any thread
/// starts. Returns normally (and does nothing) when the tunable is already set, when the
/// kernel mode is "always" or "never", when SHIMMY_HUGE_PAGES=0, or when the re-execution
/// fails.
void use_huge_pages_for_malloc(char** argv);

/// Resident memory of this process now and at its peak (Linux VmRSS and VmHWM) [MiB];
/// zeros where unavailable.
struct ResidentMemory {
  double current_mib = 0.0;
  double peak_mib = 0.0;
};
[[nodiscard]] ResidentMemory resident_memory();

}  // namespace shimmy::io
