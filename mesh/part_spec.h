#pragma once
/// \file The part file (TOML): geometry and its length unit, material, mesh settings and
/// interfaces. Documented with an example in docs/part-file.md.

#include "mesh/assembly.h"
#include "mesh/interface.h"
#include "mesh/material.h"
#include "mesh/tet_mesher.h"

#include <filesystem>
#include <string>
#include <vector>

namespace shimmy::mesh {

enum class GeometryKind { surface, gmsh_volume, abaqus_volume };

struct PartSpec {
  std::filesystem::path file;      ///< the part file itself
  std::string name;                ///< part name (defaults to the file stem)
  std::filesystem::path geometry;  ///< resolved relative to the part file
  GeometryKind kind = GeometryKind::surface;
  std::string length_unit = "m";
  double length_scale = 1.0;  ///< file unit -> m
  Material material;
  ElementType element = ElementType::tet10;  ///< for surface geometry
  TetMeshOptions meshing;                    ///< sizes already in m
  AssemblyOptions assembly;
  std::vector<InterfaceSpec> interfaces;  ///< positions already in m
  std::string effective_options;          ///< every setting after defaults, as TOML (for provenance)
};

/// Reads and validates a part file. Unknown keys, wrong types, NaN or out-of-range values,
/// unknown units and missing geometry are InputErrors with file, line and key.
[[nodiscard]] PartSpec read_part_spec(const std::filesystem::path& path);

/// Metres per unit for "m", "mm", "cm", "in", "ft"; nullopt otherwise.
[[nodiscard]] std::optional<double> length_unit_scale(const std::string& unit);

}  // namespace shimmy::mesh
