#pragma once
/// \file The solid element types shimmy assembles. Node order follows Abaqus/CalculiX
/// (C3D4, C3D10, C3D8, C3D20): corners first, then mid-edge nodes; readers of other
/// formats (Gmsh) permute into this order.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace shimmy::mesh {

enum class ElementType : std::uint8_t {
  tet4,    ///< linear tetrahedron (C3D4)
  tet10,   ///< quadratic tetrahedron (C3D10), the default
  hex8,    ///< trilinear hexahedron, full 2x2x2 integration (C3D8)
  hex20,   ///< serendipity hexahedron, full 3x3x3 integration (C3D20)
  hex20r,  ///< serendipity hexahedron, reduced 2x2x2 stiffness integration (C3D20R)
};

/// Nodes per element.
[[nodiscard]] constexpr int n_element_nodes(ElementType type) {
  switch (type) {
    case ElementType::tet4:
      return 4;
    case ElementType::tet10:
      return 10;
    case ElementType::hex8:
      return 8;
    case ElementType::hex20:
    case ElementType::hex20r:
      return 20;
  }
  return 0;
}

/// Corner nodes per element (4 or 8).
[[nodiscard]] constexpr int n_corner_nodes(ElementType type) {
  return (type == ElementType::tet4 || type == ElementType::tet10) ? 4 : 8;
}

[[nodiscard]] constexpr bool is_tetrahedron(ElementType type) {
  return type == ElementType::tet4 || type == ElementType::tet10;
}

/// "tet10", "hex20r", ...: the name used in files and messages.
[[nodiscard]] std::string_view element_name(ElementType type);
/// Inverse of element_name.
[[nodiscard]] std::optional<ElementType> element_type_from_name(std::string_view name);
/// Abaqus/CalculiX element keyword (C3D10, ...) to type; nullopt if unsupported.
[[nodiscard]] std::optional<ElementType> element_type_from_abaqus(std::string_view keyword);

}  // namespace shimmy::mesh
