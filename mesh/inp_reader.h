#pragma once
/// \file Reader for Abaqus / CalculiX input decks (`.inp`): *NODE, *ELEMENT (C3D4, C3D10,
/// C3D8, C3D20, C3D20R), *NSET (with GENERATE), *ELSET, *INCLUDE, and, for reference
/// checks, *MATERIAL / *ELASTIC / *DENSITY and *BOUNDARY. Other keywords (steps, output
/// requests) are skipped. Coordinates are taken as they are (the caller scales units).

#include "mesh/volume_mesh.h"

#include <filesystem>
#include <optional>
#include <string>

namespace shimmy::mesh {

/// A *BOUNDARY line: DOFs first..last (1-based, 1-3 translations) of a node or node set.
struct InpBoundary {
  std::vector<Index> nodes;  ///< 0-based node indices
  int first_dof = 1;
  int last_dof = 1;
};

struct InpDeck {
  VolumeMesh mesh;
  std::optional<double> youngs_modulus;
  std::optional<double> poisson_ratio;
  std::optional<double> density;
  std::vector<InpBoundary> boundaries;
  /// What the reader let through where the format's meaning is unambiguous, as CalculiX
  /// and Abaqus read it, with file and line (the stage prints them as warnings).
  std::vector<std::string> warnings;
};

/// Reads a deck. Unsupported element types, undefined node labels, malformed lines,
/// unreadable includes and constraints shimmy cannot express (*TIE, *EQUATION, *MPC,
/// *RIGID BODY, *COUPLING, contact) are InputErrors with file and line. Tolerated, with a
/// warning each: an empty or missing coordinate field (0), element lines that list more
/// labels than the type has (the first ones, as CalculiX does), GENERATE ranges over
/// labels that name no node, and lines before the first keyword.
[[nodiscard]] InpDeck read_inp(const std::filesystem::path& path);

}  // namespace shimmy::mesh
