#pragma once
/// \file Eigenfrequency tables as CSV (`set,mode,frequency_hz`), written with --table and
/// compared against a reference with --check/--rtol: what CI runs to catch drift.

#include <filesystem>
#include <string>
#include <vector>

namespace shimmy::reduce {

struct FrequencyRow {
  std::string set;  ///< fixed_interface, reduced_free_free, full_free_free
  int mode = 0;     ///< 1-based within its set
  double frequency_hz = 0.0;
};

using FrequencyTable = std::vector<FrequencyRow>;

/// Writes the table as CSV to `path` (a checked write; the caller makes it atomic).
void write_frequency_table(const std::filesystem::path& path, const FrequencyTable& table);
/// Throws InputError with file and line for malformed rows.
[[nodiscard]] FrequencyTable read_frequency_table(const std::filesystem::path& path);

/// Every reference row must exist in `actual` and agree to |f - f_ref| <= rtol |f_ref|.
/// Returns one line per drifted or missing mode (empty when the table holds).
[[nodiscard]] std::vector<std::string> compare_frequency_tables(const FrequencyTable& actual,
                                                                const FrequencyTable& reference, double rtol);

}  // namespace shimmy::reduce
