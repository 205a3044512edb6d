#include "mesh/inp_reader.h"

#include "io/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <unordered_map>

namespace shimmy::mesh {
namespace {

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
  return s;
}

std::string trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> split_commas(std::string_view line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= line.size()) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    out.push_back(trim(line.substr(start, end - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

/// One logical line of the deck with where it came from.
struct Line {
  std::string text;
  std::string file;
  std::size_t number;
};

/// Whether `inner` lies in the folder `root` (both made absolute and normal, symbolic links
/// resolved where they exist).
bool inside(const std::filesystem::path& root, const std::filesystem::path& inner) {
  std::error_code ec;
  const auto r = std::filesystem::weakly_canonical(root, ec);
  const auto i = std::filesystem::weakly_canonical(inner, ec);
  const auto rel = i.lexically_relative(r);
  return !rel.empty() && *rel.begin() != "..";
}

/// Reads all lines, expanding *INCLUDE, dropping comments (**) and blank lines. Included
/// files must lie in the top deck's folder or below it (`root`): a deck cannot make the
/// reader open, or echo, a file elsewhere. A line with control characters is not a deck's:
/// refused without echoing it.
void read_lines(const std::filesystem::path& path, std::vector<Line>& out, int depth,
                const std::filesystem::path& root) {
  if (depth > 10) throw input_error("{}: *INCLUDE nested more than 10 deep", path.string());
  std::ifstream in(path);
  if (!in) throw input_error("{}: cannot open Abaqus/CalculiX input file", path.string());
  std::string raw;
  std::size_t number = 0;
  while (std::getline(in, raw)) {
    ++number;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    for (char c : raw)
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
        throw input_error("{}:{}: not a text line of an Abaqus/CalculiX deck (control characters)", path.string(),
                          number);
    if (raw.rfind("**", 0) == 0) continue;
    std::string text = trim(raw);
    if (text.empty()) continue;
    if (text[0] == '*' && upper(text).rfind("*INCLUDE", 0) == 0) {
      const auto pos = upper(text).find("INPUT=");
      if (pos == std::string::npos) throw input_error("{}:{}: *INCLUDE without INPUT=", path.string(), number);
      std::filesystem::path inc = trim(text.substr(pos + 6));
      if (inc.is_relative()) inc = path.parent_path() / inc;
      if (!inside(root, inc))
        throw input_error(
            "{}:{}: *INCLUDE, INPUT={}: outside the deck's folder {} (included files must lie beside "
            "the deck or below it)",
            path.string(), number, trim(text.substr(pos + 6)), root.string());
      read_lines(inc, out, depth + 1, root);
      continue;
    }
    out.push_back({std::move(text), path.string(), number});
  }
}

/// Keyword line: "*ELEMENT, TYPE=C3D10, ELSET=E" -> keyword "*ELEMENT", params {TYPE: C3D10, ...}.
struct Keyword {
  std::string name;
  std::unordered_map<std::string, std::string> params;
};

Keyword parse_keyword(const std::string& text) {
  Keyword k;
  auto parts = split_commas(text);
  k.name = upper(parts[0]);
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const auto eq = parts[i].find('=');
    if (eq == std::string::npos) {
      k.params[upper(parts[i])] = "";
    } else {
      k.params[upper(trim(parts[i].substr(0, eq)))] = trim(parts[i].substr(eq + 1));
    }
  }
  return k;
}

double parse_double(const std::string& s, const Line& line) {
  // Fortran-style exponents (1.0D+03) are accepted.
  std::string t = s;
  std::replace(t.begin(), t.end(), 'D', 'E');
  std::replace(t.begin(), t.end(), 'd', 'e');
  try {
    std::size_t used = 0;
    const double v = std::stod(t, &used);
    if (used != t.size()) throw std::invalid_argument(t);
    return v;
  } catch (const std::exception&) {
    throw input_error("{}:{}: expected a number, found '{}'", line.file, line.number, s);
  }
}

Index parse_index(const std::string& s, const Line& line) {
  Index v = 0;
  const auto* end = s.data() + s.size();
  const auto result = std::from_chars(s.data(), end, v);
  if (result.ec != std::errc() || result.ptr != end) {
    throw input_error("{}:{}: expected an integer label, found '{}'", line.file, line.number, s);
  }
  return v;
}

}  // namespace

InpDeck read_inp(const std::filesystem::path& path) {
  std::vector<Line> lines;
  read_lines(path, lines, 0, path.has_parent_path() ? path.parent_path() : std::filesystem::path("."));

  InpDeck deck;
  deck.mesh.source = path.string();
  std::unordered_map<Index, Index> node_index;          // label -> position
  std::unordered_map<Index, std::size_t> element_line;  // element label -> line that defined it
  std::vector<Vector3> coords;
  struct PendingElements {
    ElementType type;
    std::vector<Index> labels;  // node labels, n per element
    std::vector<Index> ids;
    std::vector<const Line*> where;
  };
  std::vector<PendingElements> pending;
  std::unordered_map<std::string, std::vector<Index>> node_sets_by_label;  // upper-case name -> labels
  std::unordered_map<std::string, std::string> set_display_name;
  std::unordered_map<std::string, std::vector<Index>> element_sets;  // upper-case name -> element ids
  struct PendingBoundary {
    std::string target;
    int first;
    int last;
    const Line* where;
  };
  std::vector<PendingBoundary> boundaries;

  std::size_t i = 0;
  auto data_lines = [&](auto&& handle) {
    while (i < lines.size() && lines[i].text[0] != '*') {
      handle(lines[i]);
      ++i;
    }
  };

  // Lines before the first keyword belong to no block: CalculiX ignores them.
  if (i < lines.size() && lines[i].text[0] != '*') {
    const Line& first = lines[i];
    std::size_t skipped = 0;
    while (i < lines.size() && lines[i].text[0] != '*') ++i, ++skipped;
    deck.warnings.push_back(fmt::format("{}:{}: {} line{} before the first keyword ignored", first.file, first.number,
                                        skipped, skipped == 1 ? "" : "s"));
  }
  // Empty or missing coordinates, read as 0: counted, reported once with the first place.
  std::size_t zero_coordinates = 0;
  const Line* first_zero = nullptr;
  auto coordinate = [&](const std::vector<std::string>& f, std::size_t k, const Line& l) {
    if (k < f.size() && !f[k].empty()) return parse_double(f[k], l);
    if (zero_coordinates++ == 0) first_zero = &l;
    return 0.0;
  };
  std::size_t truncated_elements = 0;
  const Line* first_truncated = nullptr;
  std::unordered_map<std::string, bool> generated;  // node sets with GENERATE data

  while (i < lines.size()) {
    const Line& kline = lines[i];
    if (kline.text[0] != '*') {
      throw input_error("{}:{}: data line outside any keyword block: '{}'", kline.file, kline.number, kline.text);
    }
    const Keyword key = parse_keyword(kline.text);
    ++i;
    if (key.name == "*NODE") {
      std::vector<Index> labels;
      data_lines([&](const Line& l) {
        const auto f = split_commas(l.text);
        if (f.size() < 2 || f[0].empty())
          throw input_error("{}:{}: *NODE line needs 'label, x[, y[, z]]'", l.file, l.number);
        const Index label = parse_index(f[0], l);
        if (node_index.count(label) != 0) throw input_error("{}:{}: node {} defined twice", l.file, l.number, label);
        node_index[label] = static_cast<Index>(coords.size());
        coords.emplace_back(coordinate(f, 1, l), coordinate(f, 2, l), coordinate(f, 3, l));
        labels.push_back(label);
      });
      if (auto it = key.params.find("NSET"); it != key.params.end()) {
        auto& set = node_sets_by_label[upper(it->second)];
        set_display_name[upper(it->second)] = it->second;
        set.insert(set.end(), labels.begin(), labels.end());
      }
    } else if (key.name == "*ELEMENT") {
      const auto it = key.params.find("TYPE");
      if (it == key.params.end()) throw input_error("{}:{}: *ELEMENT without TYPE=", kline.file, kline.number);
      const auto type = element_type_from_abaqus(it->second);
      if (!type) {
        throw input_error("{}:{}: element type '{}' is not supported (expected C3D4, C3D10, C3D8, C3D20 or C3D20R)",
                          kline.file, kline.number, it->second);
      }
      PendingElements block{*type, {}, {}, {}};
      const int n = n_element_nodes(*type);
      std::vector<Index> current;
      const Line* start = nullptr;
      data_lines([&](const Line& l) {
        auto f = split_commas(l.text);
        if (!f.empty() && f.back().empty()) f.pop_back();  // trailing comma: continuation
        const bool fresh = current.empty();
        if (fresh) start = &l;
        for (const auto& s : f) current.push_back(parse_index(s, l));
        if (fresh && static_cast<int>(current.size()) > n + 1) {
          // All on one line, more labels than the type has (a C3D8 line written with the
          // 20 labels of a C3D20): the first ones, as CalculiX reads it.
          current.resize(static_cast<std::size_t>(n + 1));
          if (truncated_elements++ == 0) first_truncated = &l;
        }
        if (static_cast<int>(current.size()) > n + 1) {
          throw input_error("{}:{}: element {} of type {} has more than {} nodes", l.file, l.number, current[0],
                            it->second, n);
        }
        if (static_cast<int>(current.size()) == n + 1) {
          // A label given twice would count the element twice (its mass and stiffness).
          if (const auto [first, fresh_label] = element_line.emplace(current[0], start->number); !fresh_label) {
            throw input_error("{}:{}: element {} defined twice (first on line {})", start->file, start->number,
                              current[0], first->second);
          }
          block.ids.push_back(current[0]);
          block.labels.insert(block.labels.end(), current.begin() + 1, current.end());
          block.where.push_back(start);
          current.clear();
        }
      });
      if (!current.empty()) {
        throw input_error("{}:{}: element {} of type {} lists {} nodes, expected {}", start->file, start->number,
                          current[0], it->second, current.size() - 1, n);
      }
      if (auto es = key.params.find("ELSET"); es != key.params.end()) {
        auto& set = element_sets[upper(es->second)];
        set.insert(set.end(), block.ids.begin(), block.ids.end());
      }
      pending.push_back(std::move(block));
    } else if (key.name == "*NSET" || key.name == "*ELSET") {
      const bool is_node_set = key.name == "*NSET";
      const auto it = key.params.find(is_node_set ? "NSET" : "ELSET");
      if (it == key.params.end()) {
        throw input_error("{}:{}: {} without {}=", kline.file, kline.number, key.name, is_node_set ? "NSET" : "ELSET");
      }
      const std::string name = upper(it->second);
      if (is_node_set) set_display_name[name] = it->second;
      auto& set = is_node_set ? node_sets_by_label[name] : element_sets[name];
      const bool generate = key.params.count("GENERATE") != 0;
      if (generate && is_node_set) generated[name] = true;
      data_lines([&](const Line& l) {
        auto f = split_commas(l.text);
        if (!f.empty() && f.back().empty()) f.pop_back();
        if (generate) {
          if (f.size() < 2 || f.size() > 3)
            throw input_error("{}:{}: GENERATE needs 'first, last[, step]'", l.file, l.number);
          const Index a = parse_index(f[0], l);
          const Index b = parse_index(f[1], l);
          const Index step = f.size() == 3 ? parse_index(f[2], l) : 1;
          if (step <= 0 || b < a) throw input_error("{}:{}: bad GENERATE range", l.file, l.number);
          for (Index v = a; v <= b; v += step) set.push_back(v);
        } else {
          for (const auto& s : f) {
            if (!s.empty() && std::isdigit(static_cast<unsigned char>(s[0]))) {
              set.push_back(parse_index(s, l));
            } else {
              // A set name: include its members.
              auto& source = is_node_set ? node_sets_by_label : element_sets;
              const auto found = source.find(upper(s));
              if (found == source.end()) throw input_error("{}:{}: unknown set '{}'", l.file, l.number, s);
              set.insert(set.end(), found->second.begin(), found->second.end());
            }
          }
        }
      });
    } else if (key.name == "*ELASTIC") {
      const auto t = key.params.find("TYPE");
      if (t != key.params.end() && upper(t->second) != "ISO") {
        throw input_error("{}:{}: only isotropic *ELASTIC is supported", kline.file, kline.number);
      }
      data_lines([&](const Line& l) {
        const auto f = split_commas(l.text);
        if (f.size() < 2) throw input_error("{}:{}: *ELASTIC needs 'E, nu'", l.file, l.number);
        if (!deck.youngs_modulus) {
          deck.youngs_modulus = parse_double(f[0], l);
          deck.poisson_ratio = parse_double(f[1], l);
        }
      });
    } else if (key.name == "*DENSITY") {
      data_lines([&](const Line& l) {
        const auto f = split_commas(l.text);
        if (!deck.density) deck.density = parse_double(f[0], l);
      });
    } else if (key.name == "*BOUNDARY") {
      data_lines([&](const Line& l) {
        auto f = split_commas(l.text);
        if (f.size() < 2)
          throw input_error("{}:{}: *BOUNDARY needs 'node or set, first dof[, last dof]'", l.file, l.number);
        const int first = static_cast<int>(parse_index(f[1], l));
        const int last = f.size() >= 3 && !f[2].empty() ? static_cast<int>(parse_index(f[2], l)) : first;
        boundaries.push_back({f[0], first, last, &l});
      });
    } else if (key.name == "*TIE" || key.name == "*EQUATION" || key.name == "*MPC" || key.name == "*RIGID BODY" ||
               key.name == "*COUPLING" || key.name == "*KINEMATIC COUPLING" || key.name == "*DISTRIBUTING COUPLING" ||
               key.name == "*CONTACT PAIR" || key.name == "*SURFACE INTERACTION") {
      // Dropping these would change the part's physics without a word.
      throw input_error(
          "{}:{}: {} ties degrees of freedom together, which shimmy's parts cannot express: remove it "
          "from the deck (and model the interface in the part file's [interfaces]) or mesh the parts "
          "as one",
          kline.file, kline.number, key.name);
    } else {
      data_lines([](const Line&) {});  // keyword not needed for the FE model: skipped
    }
  }
  if (zero_coordinates > 0)
    deck.warnings.push_back(fmt::format("{}:{}: {} empty or missing node coordinate{} read as 0 (as CalculiX does)",
                                        first_zero->file, first_zero->number, zero_coordinates,
                                        zero_coordinates == 1 ? "" : "s"));
  if (truncated_elements > 0)
    deck.warnings.push_back(fmt::format(
        "{}:{}: {} element line{} listed more node labels than the element type has: "
        "the first ones used (as CalculiX does)",
        first_truncated->file, first_truncated->number, truncated_elements, truncated_elements == 1 ? "" : "s"));

  // Nodes.
  VolumeMesh& mesh = deck.mesh;
  mesh.nodes.resize(3, static_cast<Index>(coords.size()));
  mesh.node_ids.resize(coords.size());
  for (const auto& [label, pos] : node_index) mesh.node_ids[static_cast<std::size_t>(pos)] = label;
  for (std::size_t k = 0; k < coords.size(); ++k) mesh.nodes.col(static_cast<Index>(k)) = coords[k];

  auto node_of = [&](Index label, const Line& l) {
    const auto it = node_index.find(label);
    if (it == node_index.end())
      throw input_error("{}:{}: node {} is not defined by any *NODE", l.file, l.number, label);
    return it->second;
  };

  // Element blocks, merged by type in file order.
  for (const auto& p : pending) {
    const int n = n_element_nodes(p.type);
    auto block_it =
        std::find_if(mesh.blocks.begin(), mesh.blocks.end(), [&](const auto& b) { return b.type == p.type; });
    if (block_it == mesh.blocks.end()) {
      mesh.blocks.push_back(ElementBlock{p.type, {}, {}});
      block_it = mesh.blocks.end() - 1;
    }
    auto& block = *block_it;
    const Index old = block.size();
    const Index added = static_cast<Index>(p.ids.size());
    block.connectivity.conservativeResize(n, old + added);
    for (Index e = 0; e < added; ++e) {
      for (int a = 0; a < n; ++a) {
        block.connectivity(a, old + e) = node_of(p.labels[static_cast<std::size_t>(e * n + a)], *p.where[e]);
      }
      block.ids.push_back(p.ids[static_cast<std::size_t>(e)]);
    }
  }
  if (mesh.blocks.empty()) {
    throw input_error("{}: no supported solid elements (*ELEMENT, TYPE=C3D4/C3D10/C3D8/C3D20/C3D20R)", path.string());
  }

  // Node sets, 0-based and without duplicates.
  for (auto& [name, labels] : node_sets_by_label) {
    std::vector<Index> nodes;
    nodes.reserve(labels.size());
    std::size_t missing = 0;
    for (Index label : labels) {
      const auto it = node_index.find(label);
      if (it == node_index.end()) {
        // A GENERATE range may run over gaps in the labels (CalculiX skips them).
        if (generated.count(name) != 0) {
          ++missing;
          continue;
        }
        throw input_error("{}: node set '{}' names undefined node {}", path.string(), name, label);
      }
      nodes.push_back(it->second);
    }
    if (missing > 0)
      deck.warnings.push_back(fmt::format("{}: node set '{}': {} label{} of its GENERATE ranges name no node (skipped)",
                                          path.string(), set_display_name.count(name) ? set_display_name[name] : name,
                                          missing, missing == 1 ? "" : "s"));
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    mesh.node_sets[set_display_name.count(name) ? set_display_name[name] : name] = std::move(nodes);
  }

  for (const auto& b : boundaries) {
    InpBoundary out;
    out.first_dof = b.first;
    out.last_dof = b.last;
    if (!b.target.empty() && std::isdigit(static_cast<unsigned char>(b.target[0]))) {
      out.nodes.push_back(node_of(parse_index(b.target, *b.where), *b.where));
    } else {
      const auto it = node_sets_by_label.find(upper(b.target));
      if (it == node_sets_by_label.end()) {
        throw input_error("{}:{}: *BOUNDARY names unknown node set '{}'", b.where->file, b.where->number, b.target);
      }
      for (Index label : it->second) out.nodes.push_back(node_of(label, *b.where));
    }
    deck.boundaries.push_back(std::move(out));
  }
  return deck;
}

}  // namespace shimmy::mesh
