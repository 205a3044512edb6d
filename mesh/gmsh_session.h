#pragma once
/// \file RAII use of the Gmsh library, which keeps global state: one session at a time,
/// opened quietly, finalized on scope exit even when an exception unwinds.

#include "mesh/volume_mesh.h"

#include <string>

namespace shimmy::mesh {

class GmshSession {
 public:
  /// `verbose` lets Gmsh print its own log to the terminal.
  explicit GmshSession(bool verbose = false);
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
  ~GmshSession();
};

/// Gmsh's last error message (empty when none).
[[nodiscard]] std::string gmsh_last_error();

/// Copies the current Gmsh model's 3-D elements (tet4, tet10, hex8, hex20) into a
/// VolumeMesh, permuting nodes into Abaqus order; physical groups become node sets.
/// Throws InputError (naming `source`) for unsupported 3-D element types or no 3-D elements.
[[nodiscard]] VolumeMesh volume_mesh_from_gmsh_model(const std::string& source);

}  // namespace shimmy::mesh
