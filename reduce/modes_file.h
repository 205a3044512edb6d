#pragma once
/// \file The `modes.h5` file of a reduced part (schema in docs/schema.md) and its ParaView
/// view (`<part>.modes.vtkhdf` beside it: the mesh with one vector field per mode).

#include "io/atomic_output.h"
#include "io/provenance.h"
#include "mesh/fe_model.h"
#include "reduce/craig_bampton.h"
#include "reduce/frequency_table.h"
#include "reduce/invariants.h"

#include <filesystem>

namespace shimmy::reduce {

inline constexpr const char* k_modes_schema = "shimmy.modes";
inline constexpr std::int64_t k_modes_schema_version = 1;

/// Nodal masses for the invariants: the HRZ-lumped mass of each node.
[[nodiscard]] Vector node_masses(const mesh::FeModel& model);

/// The frequency tables of a mode set: fixed_interface, reduced_free_free, full_free_free.
[[nodiscard]] FrequencyTable frequency_table(const ModeSet& modes);

/// The VTKHDF view beside a modes file: `<stem>.vtkhdf`.
[[nodiscard]] std::filesystem::path view_path(const std::filesystem::path& modes_path);

/// Writes modes.h5 and, with `view`, the VTKHDF view `<stem>.vtkhdf` next to it, as one
/// set: both appear, or neither.
void write_modes_file(const std::filesystem::path& path, const mesh::FeModel& model, const ModeSet& modes,
                      const Invariants& invariants, const io::Provenance& provenance, bool view);
/// The same, into a set the caller commits with its other outputs (shimmy-reduce's table).
void write_modes_file(io::OutputSet& outputs, const std::filesystem::path& path, const mesh::FeModel& model,
                      const ModeSet& modes, const Invariants& invariants, const io::Provenance& provenance, bool view);

/// What the multibody stage reads back.
struct ModesFile {
  std::string part_name;
  Points nodes;
  Vector node_mass;
  std::vector<std::string> interface_names;
  Points master_positions;  ///< 3 x n_interfaces
  Matrix psi_masters;       ///< (6 n_interfaces) x n_m
  Vector omega2;
  Vector modal_damping;  ///< n_m damping ratios (shimmy-reduce --damping), each in [0, 1]
  Invariants invariants;
  FrequencyTable table;
};
[[nodiscard]] ModesFile read_modes_file(const std::filesystem::path& path);

}  // namespace shimmy::reduce
