#pragma once
/// \file One entry point per reader that takes a file from outside, for fuzzing: the bytes
/// are written to a scratch file and handed to the reader the stages use, followed by what
/// the stage does next with a file that was accepted (a volume mesh is assembled, a model
/// is built). A refusal (InputError, NumericalError) is the expected answer to damaged
/// input; anything else that escapes, and any crash, is a finding.
///
/// Used by the libFuzzer programs (fuzz/libfuzzer_target.cpp, preset `fuzz`, clang) for long
/// runs, and by the test suite's smoke run (tests/fuzz) on the seeds and their mutations.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

namespace shimmy::fuzz {

enum class Target { part_file, model_file, inp, msh, fe_h5, modes_h5, model_h5 };

struct TargetInfo {
  Target target;
  std::string_view name;       ///< fuzz_<name>, fuzz/regressions/<name>/
  std::string_view extension;  ///< of the scratch file the reader is given
};

[[nodiscard]] const std::vector<TargetInfo>& targets();

/// Reads `bytes` as `target`'s file kind. True if accepted, false if refused.
bool run_one(Target target, std::span<const std::uint8_t> bytes);

/// The folder the inputs are written to (relative paths in them resolve here): holds
/// `part.stl` for part files, and whatever mode sets a caller puts there for model files.
[[nodiscard]] const std::filesystem::path& scratch_directory();

}  // namespace shimmy::fuzz
