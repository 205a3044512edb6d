#pragma once
/// \file model.h5 (schema shimmy.model v1): the checked model, self-contained. It embeds the
/// model.toml text (re-read by shimmy-analyse with the same strict reader), the parameter
/// table, the state names, the initial state and the DOF budget; provenance records the
/// SHA-256 of every source file.

#include "assemble/budget.h"
#include "io/provenance.h"

#include <filesystem>

namespace shimmy::assemble {

void write_model_h5(const std::filesystem::path& path, const Multibody& mb, const std::string& model_text,
                    const Budget& budget, io::Provenance provenance);

/// Reads model.h5 back into a model (InputError for a foreign, truncated or newer file).
[[nodiscard]] Model read_model_h5(const std::filesystem::path& path);

}  // namespace shimmy::assemble
