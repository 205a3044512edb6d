#pragma once
/// \file Export of a volume mesh as an Abaqus / CalculiX input deck, for side-by-side runs
/// with CalculiX (tests, benchmarks) and for users who want to check a part elsewhere.

#include "mesh/volume_mesh.h"

#include <filesystem>
#include <string_view>

namespace shimmy::mesh {

/// Writes *NODE (NSET=NALL), one *ELEMENT block per element block (ELSET=EALL; C3D4,
/// C3D10, C3D8, C3D20, C3D20R), a *NSET per named node set, then `tail` verbatim
/// (material, section, boundary conditions and steps). Labels are 1-based positions.
void write_inp(const VolumeMesh& mesh, const std::filesystem::path& path, std::string_view tail);

}  // namespace shimmy::mesh
