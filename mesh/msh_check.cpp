#include "mesh/msh_check.h"

#include "io/error.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

namespace shimmy::mesh {
namespace {

/// Nodes per Gmsh element type (the `elementType` numbers of the MSH format); 0: unknown.
int nodes_of_type(std::int64_t type) {
  static constexpr int k_nodes[] = {0, 2,  3,  4,  4, 8,  6,  5,  3,  6,  9, 10, 27, 18, 14, 1,
                                    8, 20, 15, 13, 9, 10, 12, 15, 15, 21, 4, 5,  6,  20, 35, 56};
  if (type >= 0 && type < static_cast<std::int64_t>(std::size(k_nodes))) return k_nodes[type];
  if (type == 92) return 64;
  if (type == 93) return 125;
  return 0;
}

/// Lines of one file with their numbers, split into numbers on demand.
class Lines {
 public:
  explicit Lines(const std::filesystem::path& path) : path_(path), in_(path) {
    if (!in_) throw input_error("{}: cannot open the volume mesh file", path.string());
  }

  /// The next line (without a trailing CR); false at the end of the file.
  bool next() {
    if (!std::getline(in_, line_)) return false;
    ++number_;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    return true;
  }

  /// The next line, which must exist: `what` names what was expected there.
  const std::string& require(std::string_view what) {
    if (!next()) throw input_error("{}: ends after line {}, expected {} (truncated?)", path_.string(), number_, what);
    return line_;
  }

  [[nodiscard]] const std::string& line() const { return line_; }

  /// The line's whitespace-separated fields as numbers of type T; refuses text and, for
  /// doubles, non-finite values.
  template <typename T>
  std::vector<T> numbers(std::string_view what) {
    std::vector<T> out;
    const char* p = line_.data();
    const char* end = p + line_.size();
    while (true) {
      while (p < end && (*p == ' ' || *p == '\t')) ++p;
      if (p == end) break;
      const char* q = p;
      while (q < end && *q != ' ' && *q != '\t') ++q;
      T value{};
      const auto [ptr, ec] = std::from_chars(p, q, value);
      if (ec != std::errc() || ptr != q) fail("{}: field '{}' is not a number", what, std::string_view(p, q - p));
      if constexpr (std::is_floating_point_v<T>) {
        if (!std::isfinite(value)) fail("{}: field '{}' is not finite", what, std::string_view(p, q - p));
      }
      out.push_back(value);
      p = q;
    }
    return out;
  }

  template <typename... Args>
  [[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) const {
    throw input_error("{}:{}: {}", path_.string(), number_, fmt::format(format, std::forward<Args>(args)...));
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  std::string line_;
  long number_ = 0;
};

/// Counts must be non-negative and of a size a file can hold.
std::int64_t count(Lines& lines, std::int64_t n, std::string_view what) {
  if (n < 0 || n > 2'000'000'000) lines.fail("{} {} is not a count", what, n);
  return n;
}

/// Fields of the current line, expecting exactly `n` of them.
std::vector<std::int64_t> header(Lines& lines, std::size_t n, std::string_view what) {
  auto f = lines.numbers<std::int64_t>(what);
  if (f.size() != n) lines.fail("{}: expected {} integers, found {}", what, n, f.size());
  return f;
}

void expect_end(Lines& lines, std::string_view section, std::int64_t declared) {
  const std::string& l = lines.require(fmt::format("$End{}", section));
  if (l != fmt::format("$End{}", section)) {
    lines.fail("expected $End{} after the {} entries its header declares; found '{}' (a count too small?)", section,
               declared, l.substr(0, 40));
  }
}

/// The line after the last counted entry must not be another entry, and an entry line must
/// not be the section's end (a count too large).
void entry(Lines& lines, std::string_view section, std::int64_t declared) {
  const std::string& l = lines.require(fmt::format("an entry of ${}", section));
  if (!l.empty() && l[0] == '$') {
    lines.fail("${} ends before the {} entries its header declares (a count too large?)", section, declared);
  }
}

/// A node tag read among the coordinates (formats 2.2 and 4.0): a positive integer, and
/// one a double holds exactly (converting a larger value to an integer is undefined).
std::int64_t node_tag(Lines& lines, double value) {
  if (!(value >= 1 && value <= 9007199254740992.0) || value != std::floor(value)) {
    lines.fail("node tag {} is not a positive integer", value);
  }
  return static_cast<std::int64_t>(value);
}

/// A format-4 section header: (entity blocks, entries); 4.1 adds the minimum and maximum tag.
std::pair<std::int64_t, std::int64_t> v4_header(Lines& lines, int minor, std::string_view section) {
  const auto h = lines.numbers<std::int64_t>(fmt::format("${} header", section));
  const std::size_t fields = minor == 0 ? 2 : 4;
  if (h.size() != fields) lines.fail("${} header: expected {} integers", section, fields);
  return {count(lines, h[0], "entity block count"), count(lines, h[1], "entry count")};
}

struct Nodes {
  std::vector<std::int64_t> tags;
};

void coordinates(Lines& lines, std::size_t first, std::size_t n_values, std::string_view what) {
  const auto c = lines.numbers<double>(what);
  if (c.size() != first + n_values) lines.fail("{}: expected {} numbers, found {}", what, first + n_values, c.size());
}

Nodes read_nodes(Lines& lines, int major, int minor) {
  Nodes nodes;
  lines.require("the $Nodes header");
  if (major == 2) {
    const std::int64_t n = count(lines, header(lines, 1, "$Nodes header")[0], "node count");
    for (std::int64_t k = 0; k < n; ++k) {
      entry(lines, "Nodes", n);
      const auto f = lines.numbers<double>("node line (tag x y z)");
      if (f.size() != 4) lines.fail("node line: expected tag x y z, found {} fields", f.size());
      nodes.tags.push_back(node_tag(lines, f[0]));
    }
    expect_end(lines, "Nodes", n);
    return nodes;
  }
  const auto [n_blocks, n_total] = v4_header(lines, minor, "Nodes");
  std::int64_t seen = 0;
  for (std::int64_t b = 0; b < n_blocks; ++b) {
    entry(lines, "Nodes", n_total);
    const auto bh = header(lines, 4, "node block header");
    // 4.1: entityDim entityTag parametric n; 4.0: entityTag entityDim parametric n.
    const std::int64_t dim = minor == 0 ? bh[1] : bh[0];
    const bool parametric = bh[2] != 0;
    const std::int64_t n = count(lines, bh[3], "nodes in block");
    if (seen + n > n_total) lines.fail("node blocks hold more than the {} nodes the $Nodes header declares", n_total);
    // Parametric coordinates: u, u v (and in 4.1 u v w) on entities of dimension 1, 2 (3).
    const std::size_t n_param =
        parametric ? static_cast<std::size_t>(std::clamp<std::int64_t>(dim, 0, minor == 0 ? 2 : 3)) : 0;
    if (minor == 0) {
      for (std::int64_t k = 0; k < n; ++k) {
        entry(lines, "Nodes", n_total);
        const auto f = lines.numbers<double>("node line (tag x y z)");
        if (f.size() != 4 + n_param) lines.fail("node line: expected {} fields, found {}", 4 + n_param, f.size());
        nodes.tags.push_back(node_tag(lines, f[0]));
      }
    } else {
      for (std::int64_t k = 0; k < n; ++k) {
        entry(lines, "Nodes", n_total);
        nodes.tags.push_back(header(lines, 1, "node tag")[0]);
      }
      for (std::int64_t k = 0; k < n; ++k) {
        entry(lines, "Nodes", n_total);
        coordinates(lines, 0, 3 + n_param, "node coordinates");
      }
    }
    seen += n;
  }
  if (seen != n_total) lines.fail("the node blocks hold {} nodes; the $Nodes header declares {}", seen, n_total);
  expect_end(lines, "Nodes", n_total);
  return nodes;
}

void check_element(Lines& lines, std::int64_t type, const std::vector<std::int64_t>& f, std::size_t first,
                   const std::vector<std::int64_t>& node_tags) {
  const int n_nodes = nodes_of_type(type);
  if (n_nodes == 0) lines.fail("element type {} is not a Gmsh element type shimmy knows", type);
  if (f.size() != first + static_cast<std::size_t>(n_nodes)) {
    lines.fail("an element of type {} has {} nodes; expected {}", type, static_cast<std::int64_t>(f.size() - first),
               n_nodes);
  }
  for (std::size_t k = first; k < f.size(); ++k) {
    if (!std::binary_search(node_tags.begin(), node_tags.end(), f[k])) {
      lines.fail("element {} names node {}, which the $Nodes section does not define", f[0], f[k]);
    }
  }
}

std::int64_t read_elements(Lines& lines, int major, int minor, const std::vector<std::int64_t>& node_tags) {
  lines.require("the $Elements header");
  // Gmsh keeps one of two elements with the same tag, without a word (the mass changed).
  std::unordered_set<std::int64_t> tags;
  auto once = [&](std::int64_t tag) {
    if (!tags.insert(tag).second) lines.fail("element {} is defined twice in $Elements", tag);
  };
  if (major == 2) {
    const std::int64_t n = count(lines, header(lines, 1, "$Elements header")[0], "element count");
    for (std::int64_t k = 0; k < n; ++k) {
      entry(lines, "Elements", n);
      const auto f = lines.numbers<std::int64_t>("element line");
      if (f.size() < 3) lines.fail("element line: expected tag type n_tags ..., found {} fields", f.size());
      const std::int64_t n_tags = count(lines, f[2], "tag count");
      check_element(lines, f[1], f, 3 + static_cast<std::size_t>(n_tags), node_tags);
      once(f[0]);
    }
    expect_end(lines, "Elements", n);
    return n;
  }
  const auto [n_blocks, n_total] = v4_header(lines, minor, "Elements");
  std::int64_t seen = 0;
  for (std::int64_t b = 0; b < n_blocks; ++b) {
    entry(lines, "Elements", n_total);
    const auto bh = header(lines, 4, "element block header");
    const std::int64_t type = bh[2];
    const std::int64_t n = count(lines, bh[3], "elements in block");
    if (seen + n > n_total) lines.fail("element blocks hold more than the {} elements the header declares", n_total);
    for (std::int64_t k = 0; k < n; ++k) {
      entry(lines, "Elements", n_total);
      const auto f = lines.numbers<std::int64_t>("element line");
      check_element(lines, type, f, 1, node_tags);
      once(f[0]);
    }
    seen += n;
  }
  if (seen != n_total)
    lines.fail("the element blocks hold {} elements; the $Elements header declares {}", seen, n_total);
  expect_end(lines, "Elements", n_total);
  return n_total;
}

}  // namespace

void check_msh_structure(const std::filesystem::path& path) {
  Lines lines(path);
  if (!lines.next() || lines.line() != "$MeshFormat") {
    throw input_error("{}:1: not a Gmsh .msh file: expected $MeshFormat on the first line", path.string());
  }
  const std::string format = lines.require("the format line (version file-type data-size)");
  int major = 0, minor = 0, file_type = -1;
  char version[16] = {};
  if (std::sscanf(format.c_str(), "%15s %d", version, &file_type) == 2) {
    // "2.2", "4.1", and "4" (Gmsh writes 4.0 so)
    if (std::sscanf(version, "%d.%d", &major, &minor) < 1) major = 0;
  }
  if (!((major == 2 && minor == 2) || (major == 4 && (minor == 0 || minor == 1)))) {
    lines.fail("MSH format '{}': expected version 2.2, 4.0 or 4.1", format.substr(0, 40));
  }
  if (file_type != 0) {
    lines.fail(
        "a binary .msh file, which shimmy cannot check before Gmsh reads it: save it as ASCII "
        "(Gmsh: File > Export, or -format msh41 with Mesh.Binary = 0)");
  }
  if (lines.require("$EndMeshFormat") != "$EndMeshFormat") lines.fail("expected $EndMeshFormat");
  std::vector<std::int64_t> node_tags;
  bool have_nodes = false, have_elements = false;
  while (lines.next()) {
    const std::string name = lines.line();
    if (name.empty()) continue;
    if (name[0] != '$' || name.rfind("$End", 0) == 0)
      lines.fail("expected a section ($Name), found '{}'", name.substr(0, 40));
    if (name == "$Nodes") {
      if (have_nodes) lines.fail("a second $Nodes section");
      node_tags = read_nodes(lines, major, minor).tags;
      std::sort(node_tags.begin(), node_tags.end());
      const auto dup = std::adjacent_find(node_tags.begin(), node_tags.end());
      if (dup != node_tags.end()) lines.fail("node {} is defined twice in $Nodes", *dup);
      have_nodes = true;
    } else if (name == "$Elements") {
      if (!have_nodes) lines.fail("$Elements before $Nodes");
      if (have_elements) lines.fail("a second $Elements section");
      read_elements(lines, major, minor, node_tags);
      have_elements = true;
    } else {
      const std::string end = "$End" + name.substr(1);
      bool closed = false;
      while (lines.next()) {
        if (lines.line() == end) {
          closed = true;
          break;
        }
      }
      if (!closed) lines.fail("section {} does not end (no {}; truncated?)", name, end);
    }
  }
  if (!have_nodes || !have_elements) {
    throw input_error("{}: no {} section: not a mesh", path.string(), have_nodes ? "$Elements" : "$Nodes");
  }
}

}  // namespace shimmy::mesh
