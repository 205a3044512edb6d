#pragma once
/// \file Command-line conventions shared by every stage: `--help` with examples,
/// `--version`, `-q/--quiet`, `-v/--verbose`, and exit codes 0 (success), 1 (failure:
/// bad input or a numerical failure, message on stderr), 2 (misuse of the command line).
///
/// The options are defined through `Command` and `Option`, which keep CLI11 inside
/// io/cli.cpp: CLI11 (header-only in Debian 12) costs about 13 s of compile time in every
/// unit that includes it, and the four stage programs would each pay it.

#include "io/error.h"

#include <fmt/format.h>

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace shimmy::io {

inline constexpr int k_exit_success = 0;
inline constexpr int k_exit_failure = 1;
inline constexpr int k_exit_usage = 2;

/// A command line that is wrong by itself, whatever the files (an option's value out of its
/// range, two options that contradict each other, --set without '='): exit code 2, as the
/// errors CLI11 finds while parsing. What is wrong only with the files' data (a parameter
/// the model does not have, a state it has no such name for) is an InputError: exit 1.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

/// Builds a UsageError from a fmt format string.
template <typename... Args>
[[nodiscard]] UsageError usage_error(fmt::format_string<Args...> format, Args&&... args) {
  return UsageError(fmt::format(format, std::forward<Args>(args)...));
}

struct CommonOptions {
  bool quiet = false;
  int verbose = 0;
};

/// Reads the number `text` spells in full (a leading '+' allowed, "inf" and "nan" read as
/// such) into `value` and returns an empty string; else returns what is wrong with the
/// text: "expected a number", or that it lies outside the range of a double (1e400 is not
/// infinity, nor 1e-400 zero: each is an error, not a silently different value).
/// Every number option of `Command` reads its text so, and `--set NAME=VALUE` too.
[[nodiscard]] std::string read_number(std::string_view text, double& value);

/// One defined option; its checks run at parsing, where a violation is a usage error
/// (exit code 2) naming the option.
class Option {
 public:
  Option& required();
  Option& positive();
  Option& non_negative();
  /// Inside [lo, hi].
  Option& in_range(double lo, double hi);
  Option& existing_file();
  /// One of `values`; with `ignore_case`, any spelling, stored as the listed one.
  Option& one_of(const std::vector<std::string>& values, bool ignore_case = false);
  Option& excludes(const Option& other);
  /// A list option given as one comma-separated value (V1,V2,...).
  Option& delimiter(char c);

 private:
  friend class Command;
  explicit Option(CLI::Option* option) : option_(option) {}
  CLI::Option* option_;
};

/// A program's or a subcommand's options.
class Command {
 public:
  Option option(const std::string& names, std::string& target, const std::string& help);
  Option option(const std::string& names, double& target, const std::string& help);
  Option option(const std::string& names, int& target, const std::string& help);
  Option option(const std::string& names, long& target, const std::string& help);
  Option option(const std::string& names, std::vector<std::string>& target, const std::string& help);
  Option option(const std::string& names, std::vector<double>& target, const std::string& help);
  Option flag(const std::string& names, bool& target, const std::string& help);
  /// A subcommand with its own options.
  Command subcommand(const std::string& name, const std::string& help);
  /// Whether this subcommand was given (after parsing).
  [[nodiscard]] bool chosen() const;

 protected:
  explicit Command(CLI::App* app) : app_(app) {}
  CLI::App* app_;
};

/// How `CommandLine::run` sets malloc up before parsing (io/memory.h).
enum class MallocSetup {
  /// Huge pages and no mmap, by re-executing once with glibc's tunables
  /// (`tune_malloc_for_large_arrays`): stages that hold arrays of hundreds of MB.
  large_arrays,
  /// No mmap and no trim, set in the process (`keep_freed_memory`): stages whose arrays
  /// are megabytes, allocated and freed many times a second, where the re-execution would
  /// be a sizeable part of a run.
  in_process,
};

/// A stage's command line: the common options, the examples of `--help`, and `run`.
class CommandLine : public Command {
 public:
  CommandLine(const std::string& description, const std::string& program, const std::string& examples,
              MallocSetup malloc_setup = MallocSetup::large_arrays);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  /// Exactly one subcommand; the common options may follow it.
  void require_subcommand();
  [[nodiscard]] const CommonOptions& common() const { return common_; }
  /// Parses argv and runs `body`; maps exceptions to exit codes and prints messages as
  /// "program: error: ...". Sets the log level and progress display from the common options.
  int run(int argc, char** argv, const std::function<void()>& body);

 private:
  std::unique_ptr<CLI::App> owned_;
  CommonOptions common_;
  MallocSetup malloc_setup_;
};

/// Starts every later log line with "prefix: " (the part a stage works on), so that the
/// lines of parts run side by side (`make -j2`) say whose they are.
void set_log_prefix(const std::string& prefix);

}  // namespace shimmy::io
