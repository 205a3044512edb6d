#include "io/atomic_output.h"

#include "io/error.h"

#include <fmt/format.h>
#include <unistd.h>

#include <system_error>

namespace shimmy::io {

void check_output_path(const std::filesystem::path& path, std::string_view option) {
  const std::string named = option.empty() ? path.string() : fmt::format("{} {}", option, path.string());
  if (path.empty()) throw input_error("{}: empty output path", option.empty() ? "output" : std::string(option));
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw input_error("{}: the output directory '{}' does not exist (create it first)", named, dir.string());
  if (std::filesystem::is_directory(path, ec))
    throw input_error("{}: is a directory, expected an output file path", named);
}

AtomicOutput::AtomicOutput(std::filesystem::path final_path) : m_final(std::move(final_path)) {
  check_output_path(m_final, "");
  const auto dir = m_final.has_parent_path() ? m_final.parent_path() : std::filesystem::path(".");
  // fmt rather than "." + string: GCC 12's -Wrestrict misfires on that at -O3 (PR 105329).
  m_temp = dir / fmt::format(".{}.tmp-{}", m_final.filename().string(), ::getpid());
}

AtomicOutput::~AtomicOutput() {
  if (!m_committed) {
    std::error_code ec;
    std::filesystem::remove(m_temp, ec);  // best effort: never throw from a destructor
  }
}

void AtomicOutput::commit() {
  std::error_code ec;
  std::filesystem::rename(m_temp, m_final, ec);
  if (ec) {
    throw input_error("{}: cannot move the finished output into place: {}", m_final.string(), ec.message());
  }
  m_committed = true;
}

}  // namespace shimmy::io
