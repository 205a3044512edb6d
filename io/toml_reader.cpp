#include "io/toml_reader.h"

#include "io/atomic_output.h"
#include "io/error.h"
#include "io/spelling.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string_view>
#include <vector>

namespace shimmy::io {
namespace {

std::string line_of(const toml::node& node) {
  const auto& src = node.source();
  return src.begin.line > 0 ? std::to_string(src.begin.line) : "?";
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

/// A NUL (\u0000) in a key or string value is refused: the HDF5 files and the C strings of
/// the libraries the names pass through end there, and "cyl\u0000inder" would become a body
/// named "cyl" without a word. Other control characters stay (a note may hold a tab).
void refuse_nul(const toml::node& node, const std::string& file, const std::string& path) {
  auto fail = [&](const toml::source_region& at, const std::string& what) {
    throw input_error("{}:{}: {}: contains a NUL character (\\u0000); expected text without one", file,
                      at.begin.line > 0 ? std::to_string(at.begin.line) : "?", what);
  };
  if (const auto* t = node.as_table()) {
    for (const auto& [key, value] : *t) {
      const std::string name = path.empty() ? std::string(key.str()) : path + "." + std::string(key.str());
      if (key.str().find('\0') != std::string_view::npos)
        fail(key.source(), path.empty() ? std::string("a key at the top level") : fmt::format("a key in '{}'", path));
      refuse_nul(value, file, name);
    }
  } else if (const auto* a = node.as_array()) {
    for (std::size_t i = 0; i < a->size(); ++i) refuse_nul((*a)[i], file, fmt::format("{}[{}]", path, i));
  } else if (const auto* s = node.as_string()) {
    if (s->get().find('\0') != std::string::npos) fail(node.source(), fmt::format("key '{}'", path));
  }
}

}  // namespace

toml::table parse_toml_file(const std::filesystem::path& path) {
  if (const std::string why = not_an_input_file(path); !why.empty()) throw input_error("{}: {}", path.string(), why);
  note_input(path);
  // A binary file (an HDF5 output handed to a TOML stage) gets a word for what it is, not
  // a UTF-8 complaint.
  {
    std::ifstream in(path, std::ios::binary);
    char head[512] = {};
    in.read(head, sizeof head);
    const std::string_view got(head, static_cast<std::size_t>(in.gcount()));
    if (got.substr(0, 8) == std::string_view("\x89HDF\r\n\x1a\n", 8))
      throw input_error(
          "{}: an HDF5 file, where a TOML text file was expected (HDF5 files are the stages' outputs: "
          "give them to the next stage)",
          path.string());
    if (got.find('\0') != std::string_view::npos)
      throw input_error("{}: a binary file, where a TOML text file was expected", path.string());
  }
  toml::table root;
  try {
    root = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw input_error("{}:{}:{}: TOML syntax error: {}", path.string(), src.begin.line, src.begin.column,
                      e.description());
  }
  refuse_nul(root, path.string(), "");
  return root;
}

void check_name(const std::string& name, const std::string& where, const std::string& what) {
  const bool characters = std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.';
  });
  if (name.empty() || !characters || name.front() == '.')
    throw input_error("{}: {} '{}': expected a name of letters, digits, '_', '-' and '.' that does not start with '.'",
                      where, what, name);
}

toml::table parse_toml_text(std::string_view text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw input_error("{}:{}:{}: TOML syntax error: {}", source, src.begin.line, src.begin.column, e.description());
  }
  refuse_nul(root, source, "");
  return root;
}

TomlTable::TomlTable(const toml::table& table, std::string file, std::string context)
    : table_(&table), file_(std::move(file)), context_(std::move(context)) {}

std::string TomlTable::qualified(const std::string& key) const { return context_.empty() ? key : context_ + "." + key; }

std::string TomlTable::where(const std::string& key) const {
  const toml::node* node = table_->get(key);
  const std::string line = node != nullptr ? line_of(*node) : line_of(*table_);
  return fmt::format("{}:{}: key '{}'", file_, line, qualified(key));
}

std::string TomlTable::where() const {
  return fmt::format("{}:{}: [{}]", file_, line_of(*table_), context_.empty() ? "top level" : context_);
}

bool TomlTable::contains(const std::string& key) const { return table_->contains(key); }

bool TomlTable::has(const std::string& key) const {
  asked_.insert(key);
  return table_->contains(key);
}

bool TomlTable::is_string(const std::string& key) const {
  const toml::node* node = table_->get(key);
  return node != nullptr && node->is_string();
}

const toml::node* TomlTable::get(const std::string& key) {
  asked_.insert(key);
  return table_->get(key);
}

const toml::node& TomlTable::require(const std::string& key, const char* expected) {
  const toml::node* node = get(key);
  if (node == nullptr) {
    // A key the file has but nobody asked for, one or two letters from this one, is
    // the likelier mistake: say so.
    std::vector<std::string> present;
    for (const auto& [k, n] : *table_) present.emplace_back(k.str());
    if (const std::string typo = nearest_name(key, present); !typo.empty() && asked_.count(typo) == 0)
      throw input_error("{}:{}: unknown key '{}': did you mean '{}'? (missing key '{}', expected {})", file_,
                        line_of(*table_->get(typo)), qualified(typo), qualified(key), qualified(key), expected);
    throw input_error("{}: missing key '{}' (expected {})", where(), qualified(key), expected);
  }
  return *node;
}

double TomlTable::to_number(const toml::node& node, const std::string& key, double lo, double hi) const {
  double value = 0.0;
  if (const auto* f = node.as_floating_point()) {
    value = f->get();
  } else if (const auto* i = node.as_integer()) {
    value = static_cast<double>(i->get());
  } else {
    throw input_error("{}: expected a number, found {}", where(key), type_name(node));
  }
  if (!std::isfinite(value)) throw input_error("{}: expected a finite number, found {}", where(key), value);
  if (value < lo || value > hi) {
    const auto fmt_bound = [](double b) {
      return std::abs(b) >= std::numeric_limits<double>::max() ? std::string(b < 0 ? "-inf" : "inf")
                                                               : fmt::format("{:g}", b);
    };
    throw input_error("{}: value {} is out of range, expected {} .. {}", where(key), value, fmt_bound(lo),
                      fmt_bound(hi));
  }
  return value;
}

double TomlTable::number(const std::string& key, double lo, double hi) {
  return to_number(require(key, "a number"), key, lo, hi);
}

double TomlTable::number_or(const std::string& key, double fallback, double lo, double hi) {
  const toml::node* node = get(key);
  return node == nullptr ? fallback : to_number(*node, key, lo, hi);
}

std::int64_t TomlTable::integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
  const toml::node& node = require(key, "an integer");
  const auto* i = node.as_integer();
  if (i == nullptr) throw input_error("{}: expected an integer, found {}", where(key), type_name(node));
  if (i->get() < lo || i->get() > hi) {
    throw input_error("{}: value {} is out of range, expected {} .. {}", where(key), i->get(), lo, hi);
  }
  return i->get();
}

std::int64_t TomlTable::integer_or(const std::string& key, std::int64_t fallback, std::int64_t lo, std::int64_t hi) {
  if (!has(key)) {
    asked_.insert(key);
    return fallback;
  }
  return integer(key, lo, hi);
}

std::string TomlTable::string(const std::string& key) {
  const toml::node& node = require(key, "a string");
  const auto* s = node.as_string();
  if (s == nullptr) throw input_error("{}: expected a string, found {}", where(key), type_name(node));
  return s->get();
}

std::string TomlTable::string_or(const std::string& key, const std::string& fallback) {
  if (!has(key)) {
    asked_.insert(key);
    return fallback;
  }
  return string(key);
}

std::string TomlTable::choice(const std::string& key, const std::vector<std::string>& choices,
                              const std::optional<std::string>& fallback) {
  const std::string value = fallback ? string_or(key, *fallback) : string(key);
  for (const auto& c : choices) {
    if (value == c) return value;
  }
  throw input_error("{}: '{}' is not one of: {}", where(key), value, fmt::join(choices, ", "));
}

bool TomlTable::boolean_or(const std::string& key, bool fallback) {
  const toml::node* node = get(key);
  if (node == nullptr) return fallback;
  const auto* b = node->as_boolean();
  if (b == nullptr) throw input_error("{}: expected true or false, found {}", where(key), type_name(*node));
  return b->get();
}

std::vector<double> TomlTable::numbers(const std::string& key) {
  const toml::node& node = require(key, "an array of numbers");
  const auto* arr = node.as_array();
  if (arr == nullptr) throw input_error("{}: expected an array of numbers, found {}", where(key), type_name(node));
  std::vector<double> out;
  for (const auto& item : *arr) {
    out.push_back(to_number(item, key, -std::numeric_limits<double>::max(), std::numeric_limits<double>::max()));
  }
  return out;
}

std::vector<double> TomlTable::numbers_or_names(const std::string& key, std::vector<std::string>& names, double lo,
                                                double hi) {
  const toml::node& node = require(key, "an array of numbers or parameter names");
  const auto* arr = node.as_array();
  if (arr == nullptr)
    throw input_error("{}: expected an array of numbers or parameter names, found {}", where(key), type_name(node));
  std::vector<double> out;
  names.clear();
  for (const auto& item : *arr) {
    if (const auto* s = item.as_string()) {
      names.push_back(s->get());
      out.push_back(0.0);
    } else {
      names.emplace_back();
      out.push_back(to_number(item, key, lo, hi));
    }
  }
  return out;
}

std::vector<std::string> TomlTable::strings(const std::string& key) {
  const toml::node& node = require(key, "an array of strings");
  const auto* arr = node.as_array();
  if (arr == nullptr) throw input_error("{}: expected an array of strings, found {}", where(key), type_name(node));
  std::vector<std::string> out;
  for (const auto& item : *arr) {
    const auto* s = item.as_string();
    if (s == nullptr) throw input_error("{}: expected strings, found {}", where(key), type_name(item));
    out.push_back(s->get());
  }
  return out;
}

Vector3 TomlTable::vector3(const std::string& key) {
  const auto values = numbers(key);
  if (values.size() != 3) throw input_error("{}: expected 3 numbers [x, y, z], found {}", where(key), values.size());
  return {values[0], values[1], values[2]};
}

TomlTable TomlTable::table(const std::string& key) {
  const toml::node& node = require(key, "a table");
  const auto* t = node.as_table();
  if (t == nullptr) throw input_error("{}: expected a table, found {}", where(key), type_name(node));
  return TomlTable(*t, file_, qualified(key));
}

std::optional<TomlTable> TomlTable::optional_table(const std::string& key) {
  if (!has(key)) {
    asked_.insert(key);
    return std::nullopt;
  }
  return table(key);
}

std::vector<TomlTable> TomlTable::tables(const std::string& key) {
  const toml::node* node = get(key);
  std::vector<TomlTable> out;
  if (node == nullptr) return out;
  const auto* arr = node->as_array();
  if (arr == nullptr || !arr->is_array_of_tables()) {
    throw input_error("{}: expected an array of tables [[{}]], found {}", where(key), qualified(key), type_name(*node));
  }
  std::size_t i = 0;
  for (const auto& item : *arr) {
    out.emplace_back(*item.as_table(), file_, fmt::format("{}[{}]", qualified(key), i++));
  }
  return out;
}

std::vector<std::pair<std::string, TomlTable>> TomlTable::named_tables(const std::string& key) {
  std::vector<std::pair<std::string, TomlTable>> out;
  if (!has(key)) {
    asked_.insert(key);
    return out;
  }
  TomlTable parent = table(key);
  for (const auto& [name, node] : *parent.table_) {
    const auto* t = node.as_table();
    if (t == nullptr) {
      throw input_error("{}:{}: key '{}.{}' should be a table [{}.{}], found {}", file_, line_of(node), qualified(key),
                        name.str(), qualified(key), name.str(), type_name(node));
    }
    out.emplace_back(std::string(name.str()), TomlTable(*t, file_, parent.qualified(std::string(name.str()))));
  }
  // Ordered by position in the file so numbering is stable and matches what the user wrote.
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.second.table_->source().begin < b.second.table_->source().begin;
  });
  return out;
}

std::vector<std::string> TomlTable::unasked() const {
  std::vector<std::string> out;
  for (const auto& [key, node] : *table_)
    if (asked_.count(std::string(key.str())) == 0) out.emplace_back(key.str());
  return out;
}

void TomlTable::finish() const {
  for (const auto& [key, node] : *table_) {
    const std::string name(key.str());
    if (asked_.count(name) == 0) {
      const std::string hint = nearest_name(name, asked_);
      throw input_error("{}:{}: unknown key '{}'{}; expected one of: {}", file_, line_of(node), qualified(name),
                        hint.empty() ? std::string() : fmt::format(" (did you mean '{}'?)", qualified(hint)),
                        asked_.empty() ? std::string("(none)") : fmt::format("{}", fmt::join(asked_, ", ")));
    }
  }
}

}  // namespace shimmy::io
