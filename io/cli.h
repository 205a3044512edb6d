#pragma once
/// \file Command-line conventions shared by every stage: `--help` with examples,
/// `--version`, `-q/--quiet`, `-v/--verbose`, and exit codes 0 (success), 1 (failure:
/// bad input or a numerical failure, message on stderr), 2 (misuse of the command line).

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace shimmy::io {

inline constexpr int k_exit_success = 0;
inline constexpr int k_exit_failure = 1;
inline constexpr int k_exit_usage = 2;

struct CommonOptions {
  bool quiet = false;
  int verbose = 0;
};

/// Adds --version, -q/--quiet and -v/--verbose to `app`, and sets the footer to `examples`.
void add_common_options(CLI::App& app, CommonOptions& options, const std::string& program, const std::string& examples);

/// Starts every later log line with "prefix: " (the part a stage works on), so that the
/// lines of parts run side by side (`make -j2`) say whose they are.
void set_log_prefix(const std::string& prefix);

/// Parses argv and runs `body`; maps exceptions to exit codes and prints messages as
/// "program: error: ...". Sets the log level and progress display from `options`.
int run_stage(CLI::App& app, CommonOptions& options, int argc, char** argv, const std::function<void()>& body);

}  // namespace shimmy::io
