#pragma once
/// \file Strict reading of TOML input files (toml++). Every value is fetched through a
/// `TomlTable`, which records the keys it was asked for; `finish()` then rejects any key
/// nobody asked for, with file, line and the keys that were expected. Numbers are checked
/// to be finite and in range, so NaN or out-of-range parameters never reach the numerics.

#include "io/eigen_types.h"

#include <toml++/toml.h>

#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace shimmy::io {

/// Parses a TOML file; a syntax error becomes an InputError with file:line:column.
[[nodiscard]] toml::table parse_toml_file(const std::filesystem::path& path);
/// Parses TOML text (e.g. a model embedded in an HDF5 file) named `source` in messages.
[[nodiscard]] toml::table parse_toml_text(std::string_view text, const std::string& source);

/// InputError "<where>: <what> '<name>': expected a name of letters, digits, '_', '-' and
/// '.' that does not start with '.'" unless `name` is one. Names become file names (a
/// part's default outputs), HDF5 group names and table keys: "../x" wrote outside its
/// folder, "a/b" failed only after meshing, "a:b" crashed an interface's lookup.
void check_name(const std::string& name, const std::string& where, const std::string& what);

/// A view of one TOML table with the file it came from and its dotted name.
class TomlTable {
 public:
  TomlTable(const toml::table& table, std::string file, std::string context);

  /// The keys of the table the reader has not asked for (finish() refuses them).
  [[nodiscard]] std::vector<std::string> unasked() const;
  /// The keys the reader has asked for so far (the ones finish() offers for a misspelt key).
  [[nodiscard]] const std::set<std::string>& asked() const { return asked_; }
  /// Whether the key is present. Asking makes it a key the reader knows: finish() offers
  /// it for a misspelt one (an optional key the file leaves out had been missing from
  /// "expected one of", and from "did you mean").
  [[nodiscard]] bool has(const std::string& key) const;
  /// Whether the key is present, without making it a key the reader knows: for a key that is
  /// refused or ignored where it stands (finish() then still names it).
  [[nodiscard]] bool contains(const std::string& key) const;
  /// True when the key is present and holds a string.
  [[nodiscard]] bool is_string(const std::string& key) const;

  /// Required finite number in [lo, hi] (integers accepted).
  [[nodiscard]] double number(const std::string& key, double lo = -std::numeric_limits<double>::max(),
                              double hi = std::numeric_limits<double>::max());
  /// Optional finite number in [lo, hi], `fallback` when absent.
  [[nodiscard]] double number_or(const std::string& key, double fallback,
                                 double lo = -std::numeric_limits<double>::max(),
                                 double hi = std::numeric_limits<double>::max());
  [[nodiscard]] std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  [[nodiscard]] std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t lo,
                                        std::int64_t hi);
  [[nodiscard]] std::string string(const std::string& key);
  [[nodiscard]] std::string string_or(const std::string& key, const std::string& fallback);
  /// A string that must be one of `choices`.
  [[nodiscard]] std::string choice(const std::string& key, const std::vector<std::string>& choices,
                                   const std::optional<std::string>& fallback = std::nullopt);
  [[nodiscard]] bool boolean_or(const std::string& key, bool fallback);
  /// Array of exactly three finite numbers.
  [[nodiscard]] Vector3 vector3(const std::string& key);
  [[nodiscard]] std::vector<double> numbers(const std::string& key);
  [[nodiscard]] std::vector<std::string> strings(const std::string& key);
  /// Array whose entries are numbers or strings (e.g. parameter names): numbers are
  /// checked finite and in [lo, hi]; strings are returned in `names` (empty where numeric).
  [[nodiscard]] std::vector<double> numbers_or_names(const std::string& key, std::vector<std::string>& names,
                                                     double lo = -std::numeric_limits<double>::max(),
                                                     double hi = std::numeric_limits<double>::max());

  [[nodiscard]] TomlTable table(const std::string& key);
  [[nodiscard]] std::optional<TomlTable> optional_table(const std::string& key);
  /// `[[key]]` array of tables (empty when absent).
  [[nodiscard]] std::vector<TomlTable> tables(const std::string& key);
  /// Sub-tables of a table, in file order, as (name, table) pairs: `[interfaces.hub]`.
  [[nodiscard]] std::vector<std::pair<std::string, TomlTable>> named_tables(const std::string& key);

  /// Throws InputError for the first key present in the file that no getter asked for.
  void finish() const;

  /// "file:line: key 'context.key'" for messages about a key's value.
  [[nodiscard]] std::string where(const std::string& key) const;
  /// "file:line: [context]" for messages about the whole table.
  [[nodiscard]] std::string where() const;
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] const std::string& context() const { return context_; }

 private:
  [[nodiscard]] const toml::node* get(const std::string& key);
  [[nodiscard]] const toml::node& require(const std::string& key, const char* expected);
  [[nodiscard]] double to_number(const toml::node& node, const std::string& key, double lo, double hi) const;
  [[nodiscard]] std::string qualified(const std::string& key) const;

  const toml::table* table_;
  std::string file_;
  std::string context_;
  mutable std::set<std::string> asked_;  // the keys the reader looked for (has() included)
};

}  // namespace shimmy::io
