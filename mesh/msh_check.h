#pragma once
/// \file The structure of a Gmsh `.msh` file, checked before Gmsh reads it. Gmsh's own
/// reader trusts the counts it is given: a `$Nodes` count one too small, or an element that
/// names a node that does not exist, crashes it inside the library, and an `$Elements`
/// count one too small drops the last element without a word. This scanner reads the ASCII
/// formats 2.2, 4.0 and 4.1 section by section and refuses, naming the file and line:
/// counts that disagree with the lines that follow, unknown or duplicated node tags,
/// elements with the wrong number of nodes for their type, non-finite coordinates, sections
/// that do not end, and binary files (which it cannot check: save them as ASCII).

#include <filesystem>

namespace shimmy::mesh {

/// Throws InputError if `path` is not a structurally sound ASCII `.msh` file.
void check_msh_structure(const std::filesystem::path& path);

}  // namespace shimmy::mesh
