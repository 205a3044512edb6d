#pragma once
/// \file Memory hints for the large arrays of assembly.

#include <cstddef>

namespace shimmy::io {

/// Asks the kernel to back [data, data + bytes) with transparent huge pages (Linux
/// madvise MADV_HUGEPAGE). Call before first touching freshly allocated memory: large
/// sparse matrices then fault in 2 MiB pages instead of 4 KiB ones, which is several times
/// faster on virtual machines. A no-op where unsupported.
void advise_huge_pages(void* data, std::size_t bytes);

}  // namespace shimmy::io
