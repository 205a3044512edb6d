#pragma once
/// \file A meshed part ready for reduction: mesh, material, K and M, interface couplings,
/// mass properties and element quality; and its `fe.h5` file (schema in docs/schema.md).

#include "io/provenance.h"
#include "mesh/assembly.h"
#include "mesh/interface.h"
#include "mesh/mass_properties.h"
#include "mesh/part_spec.h"

#include <filesystem>

namespace shimmy::mesh {

inline constexpr const char* k_fe_schema = "shimmy.fe";
inline constexpr std::int64_t k_fe_schema_version = 1;

struct FeModel {
  std::string part_name;
  VolumeMesh mesh;
  Material material;
  FeMatrices matrices;
  std::vector<Interface> interfaces;
  CouplingTransform coupling;
  MassProperties mass;
  ElementQuality quality;
};

/// Loads or meshes the geometry, assembles K and M, builds interfaces and couplings.
[[nodiscard]] FeModel build_fe_model(const PartSpec& spec, bool verbose = false);

/// Loads the volume mesh a part file names (read or tetrahedralised), scaled to metres.
[[nodiscard]] VolumeMesh load_part_mesh(const PartSpec& spec, bool verbose = false);

/// Writes `fe.h5` atomically (temporary file renamed into place). The file's schema and
/// version are stamped here; the caller's provenance gives the program, inputs and options.
void write_fe_file(const std::filesystem::path& path, const FeModel& model, io::Provenance provenance);

/// Which of the FE matrices read_fe_file loads.
enum class FeFileMatrices {
  stiffness_and_mass,
  stiffness,  ///< M left out (read_fe_mass_matrix reads it when it is needed)
};

/// Reads `fe.h5`; refuses other schemas, newer versions and truncated files.
[[nodiscard]] FeModel read_fe_file(const std::filesystem::path& path,
                                   FeFileMatrices matrices = FeFileMatrices::stiffness_and_mass);

/// Reads only the consistent mass matrix M of `fe.h5` (schema checked, and n_dofs x n_dofs):
/// for a stage that keeps M out of a memory peak.
[[nodiscard]] SparseMatrix read_fe_mass_matrix(const std::filesystem::path& path, Index n_dofs);

/// A one-screen summary: nodes, elements, DOFs, mass properties, quality, interfaces.
[[nodiscard]] std::string summary(const FeModel& model);

}  // namespace shimmy::mesh
