#pragma once
/// \file Reading model.toml (docs/model-file.md): strict, with file:line for every unknown
/// key, wrong type, out-of-range number, unit mismatch and dangling name.

#include "assemble/model.h"

#include <filesystem>
#include <string_view>

namespace shimmy::assemble {

[[nodiscard]] Model read_model_file(const std::filesystem::path& path);
/// The same from text (a model embedded in model.h5); `source` names it in messages.
[[nodiscard]] Model read_model_text(std::string_view text, const std::string& source);

}  // namespace shimmy::assemble
