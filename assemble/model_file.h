#pragma once
/// \file Reading model.toml (docs/model-file.md): strict, with file:line for every unknown
/// key, wrong type, out-of-range number, unit mismatch and dangling name.

#include "assemble/model.h"

#include <filesystem>
#include <functional>
#include <memory>
#include <string_view>
#include <vector>

namespace shimmy::assemble {

/// Supplies a flexible body's modal data: (body name, `modes` value of the model file) ->
/// all modes of the set; the reader then keeps the ones the model asks for.
using ModesLoader = std::function<std::shared_ptr<FlexibleData>(const std::string& body, const std::string& modes)>;

/// Reads modes.h5 files (reduce/modes_file.h), relative paths against `base`.
[[nodiscard]] ModesLoader file_modes_loader(const std::filesystem::path& base);

[[nodiscard]] Model read_model_file(const std::filesystem::path& path);

/// The bodies (indices) that no joint, force element or tire acts on: they fly freely (a
/// model may hold such a body, but it has no equilibrium under gravity).
[[nodiscard]] std::vector<int> unheld_bodies(const Model& model);
/// The same from text (a model embedded in model.h5); `source` names it in messages.
/// Flexible bodies need a `loader` (an InputError otherwise).
[[nodiscard]] Model read_model_text(std::string_view text, const std::string& source, const ModesLoader& loader = {});

}  // namespace shimmy::assemble
