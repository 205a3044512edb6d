#include "io/provenance.h"

#include "io/atomic_output.h"
#include "io/error.h"
#include "io/sha256.h"
#include "shimmy_version.h"

#include <fmt/format.h>

namespace shimmy::io {

InputFile hashed_input(const std::filesystem::path& path) {
  note_input(path);
  return {path, sha256_file(path)};
}

std::string created_by(std::string_view program) {
  return fmt::format("{} {} (git {})", program, k_version, k_git_revision);
}

void write_provenance(h5::Group& root, const Provenance& provenance) {
  root.set_attribute("schema", std::string_view(provenance.schema));
  root.set_attribute("schema_version", provenance.schema_version);
  root.set_attribute("created_by", std::string_view(created_by(provenance.program)));
  std::vector<std::string> inputs;
  inputs.reserve(provenance.inputs.size());
  for (const auto& in : provenance.inputs) inputs.push_back(fmt::format("{}  {}", in.sha256, in.path.string()));
  root.set_attribute("inputs", inputs);
  root.set_attribute("options", std::string_view(provenance.options));
  root.set_attribute("units", std::string_view(provenance.units));
}

std::int64_t check_schema(const h5::Group& root, std::string_view expected_schema, std::int64_t supported_version) {
  if (!root.has_attribute("schema")) {
    throw input_error("{}: not a shimmy file (no 'schema' attribute); expected schema '{}'", root.file_name(),
                      expected_schema);
  }
  const std::string schema = root.string_attribute("schema");
  if (schema != expected_schema) {
    throw input_error("{}: has schema '{}', expected '{}'", root.file_name(), schema, expected_schema);
  }
  if (!root.has_attribute("schema_version")) {
    throw input_error("{}: has no 'schema_version' attribute", root.file_name());
  }
  const std::int64_t version = root.int_attribute("schema_version");
  if (version > supported_version) {
    throw input_error("{}: schema '{}' version {} is newer than this program reads (version {}); update shimmy",
                      root.file_name(), schema, version, supported_version);
  }
  if (version < 1) throw input_error("{}: invalid schema_version {}", root.file_name(), version);
  return version;
}

std::vector<InputFile> read_inputs(const h5::Group& root) {
  std::vector<InputFile> out;
  for (const auto& line : root.strings_attribute("inputs")) {
    const auto sep = line.find("  ");
    if (sep == std::string::npos) throw input_error("{}: malformed 'inputs' entry '{}'", root.file_name(), line);
    out.push_back({line.substr(sep + 2), line.substr(0, sep)});
  }
  return out;
}

}  // namespace shimmy::io
