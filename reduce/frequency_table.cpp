#include "reduce/frequency_table.h"

#include "io/atomic_output.h"
#include "io/error.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <vector>

namespace shimmy::reduce {

void write_frequency_table(const std::filesystem::path& path, const FrequencyTable& table) {
  io::write_text_file(path, [&](std::ostream& out) {
    out << "set,mode,frequency_hz\n";
    for (const auto& r : table) out << fmt::format("{},{},{:.12g}\n", r.set, r.mode, r.frequency_hz);
  });
}

FrequencyTable read_frequency_table(const std::filesystem::path& path) {
  if (const std::string why = io::not_an_input_file(path); !why.empty())
    throw input_error("{}: {} (expected a reference frequency table)", path.string(), why);
  io::note_input(path);  // an output on it is refused (--table on the --check file had replaced it)
  std::ifstream in(path);
  if (!in) throw input_error("{}: cannot open the reference frequency table", path.string());
  std::string line;
  std::size_t number = 0;
  FrequencyTable table;
  if (std::getline(in, line) && !line.empty() && line.back() == '\r') line.pop_back();
  if (line != "set,mode,frequency_hz") {
    throw input_error("{}:1: expected the header 'set,mode,frequency_hz'", path.string());
  }
  ++number;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    // Exactly three fields, each read in full: "1.9" was read as mode 1, "8590.5abc" and
    // extra columns were accepted.
    std::vector<std::string> f;
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      f.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (f.size() != 3)
      throw input_error("{}:{}: expected 'set,mode,frequency_hz' (3 fields), found {} in '{}'", path.string(), number,
                        f.size(), line);
    FrequencyRow row;
    row.set = f[0];
    const auto m = std::from_chars(f[1].data(), f[1].data() + f[1].size(), row.mode);
    const auto v = std::from_chars(f[2].data(), f[2].data() + f[2].size(), row.frequency_hz);
    if (m.ec != std::errc{} || m.ptr != f[1].data() + f[1].size() || v.ec != std::errc{} ||
        v.ptr != f[2].data() + f[2].size() || row.set.empty())
      throw input_error("{}:{}: expected a set name, an integer mode and a number frequency_hz, found '{}'",
                        path.string(), number, line);
    if (!std::isfinite(row.frequency_hz) || row.frequency_hz < 0.0 || row.mode < 1) {
      throw input_error("{}:{}: expected mode >= 1 and a finite frequency >= 0, found '{}'", path.string(), number,
                        line);
    }
    table.push_back(row);
  }
  if (table.empty()) throw input_error("{}: the table has no rows", path.string());
  return table;
}

std::vector<std::string> compare_frequency_tables(const FrequencyTable& actual, const FrequencyTable& reference,
                                                  double rtol) {
  std::vector<std::string> problems;
  for (const auto& ref : reference) {
    const FrequencyRow* found = nullptr;
    for (const auto& a : actual) {
      if (a.set == ref.set && a.mode == ref.mode) found = &a;
    }
    if (found == nullptr) {
      problems.push_back(fmt::format("{} mode {}: missing (reference {:.6g} Hz)", ref.set, ref.mode, ref.frequency_hz));
      continue;
    }
    const double diff = std::abs(found->frequency_hz - ref.frequency_hz);
    if (diff > rtol * std::abs(ref.frequency_hz)) {
      problems.push_back(fmt::format(
          "{} mode {}: {:.6g} Hz, reference {:.6g} Hz (relative change {:.2e} > rtol {:.1e})", ref.set, ref.mode,
          found->frequency_hz, ref.frequency_hz, diff / std::max(std::abs(ref.frequency_hz), 1e-300), rtol));
    }
  }
  return problems;
}

}  // namespace shimmy::reduce
