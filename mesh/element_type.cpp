#include "mesh/element_type.h"

#include <algorithm>
#include <array>
#include <cctype>

namespace shimmy::mesh {
namespace {
constexpr std::array<std::pair<std::string_view, ElementType>, 5> k_names{{
    {"tet4", ElementType::tet4},
    {"tet10", ElementType::tet10},
    {"hex8", ElementType::hex8},
    {"hex20", ElementType::hex20},
    {"hex20r", ElementType::hex20r},
}};
}  // namespace

std::string_view element_name(ElementType type) {
  for (const auto& [name, t] : k_names) {
    if (t == type) return name;
  }
  return "unknown";
}

std::optional<ElementType> element_type_from_name(std::string_view name) {
  for (const auto& [n, t] : k_names) {
    if (n == name) return t;
  }
  return std::nullopt;
}

std::optional<ElementType> element_type_from_abaqus(std::string_view keyword) {
  std::string upper(keyword);
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return std::toupper(c); });
  if (upper == "C3D4") return ElementType::tet4;
  if (upper == "C3D10") return ElementType::tet10;
  if (upper == "C3D8") return ElementType::hex8;
  if (upper == "C3D20") return ElementType::hex20;
  if (upper == "C3D20R") return ElementType::hex20r;
  return std::nullopt;
}

}  // namespace shimmy::mesh
