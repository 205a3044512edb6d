#pragma once
/// \file Root attributes every shimmy output carries (DESIGN.md, "Stage contracts"):
/// `schema`, `schema_version`, `created_by`, `inputs` (path and SHA-256 of each input),
/// `options` (the effective settings, as TOML text) and `units`.

#include "io/hdf5.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace shimmy::io {

/// One input file and the SHA-256 of its bytes when the stage read it.
struct InputFile {
  std::filesystem::path path;
  std::string sha256;
};

/// Hashes `path` (InputError if unreadable).
[[nodiscard]] InputFile hashed_input(const std::filesystem::path& path);

struct Provenance {
  std::string schema;  ///< e.g. "shimmy.fe"
  std::int64_t schema_version = 1;
  std::string program;  ///< e.g. "shimmy-mesh"
  std::vector<InputFile> inputs;
  std::string options;  ///< effective settings, TOML text
  std::string units = "SI: m, kg, s, N, Pa, rad";
};

/// "shimmy-mesh 0.1.0 (git abc123)".
[[nodiscard]] std::string created_by(std::string_view program);

/// Writes the provenance attributes on the root group. `inputs` is stored as strings in
/// sha256sum form: "<64 hex digits>  <path>".
void write_provenance(h5::Group& root, const Provenance& provenance);

/// Refuses a file that is not of `expected_schema` or is newer than `supported_version`,
/// naming the file, both schemas or both versions. Returns the file's version.
std::int64_t check_schema(const h5::Group& root, std::string_view expected_schema, std::int64_t supported_version);

/// Reads back the `inputs` attribute.
[[nodiscard]] std::vector<InputFile> read_inputs(const h5::Group& root);

}  // namespace shimmy::io
