#include "io/cli.h"

#include "io/blas.h"

#include "io/check.h"
#include "io/error.h"
#include "io/memory.h"
#include "io/progress.h"
#include "io/spelling.h"
#include "shimmy_version.h"

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string_view>

namespace shimmy::io {
namespace {

/// Results (info) to stdout, diagnostics (debug detail, warnings, errors) to stderr:
/// `> results.txt` keeps what the run found, `2> log.txt` what it had to say about it.
class ResultsAndDiagnosticsSink final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    if (msg.level == spdlog::level::warn) {
      // Marked as what it is, after the program's or part's prefix: a warning had read like
      // any other line ("body 'ball' is attached to nothing ...").
      const std::string text = "warning: " + std::string(msg.payload.data(), msg.payload.size());
      spdlog::details::log_msg marked = msg;
      marked.payload = text;
      formatter_->format(marked, line);
    } else {
      formatter_->format(msg, line);
    }
    std::FILE* to = msg.level == spdlog::level::info ? stdout : stderr;
    if (to == stderr) std::fflush(stdout);  // keep the two streams in order on a terminal
    std::fwrite(line.data(), 1, line.size(), to);
    if (to == stderr) std::fflush(stderr);
  }
  void flush_() override {
    std::fflush(stdout);
    std::fflush(stderr);
  }
};

/// A number check whose message says what is expected ("--max-step: 0: expected a finite
/// number > 0"), where CLI11's PositiveNumber and Range print their range's bounds, up to
/// the largest double in full, and let NaN through (shimmy-reduce --damping nan wrote NaN
/// damping into a mode set). `help` is what --help shows beside the option.
CLI::Validator number_check(std::function<bool(double)> ok, const std::string& expected, const std::string& help) {
  return CLI::Validator(
      [ok = std::move(ok), expected](std::string& text) -> std::string {
        double value = 0.0;
        if (std::string problem = read_number(text, value); !problem.empty()) return problem;
        return ok(value) ? std::string() : fmt::format("{}: expected {}", text, expected);
      },
      help);
}

/// The check every number option takes first: its text is a number a double holds.
const CLI::Validator& representable_number() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        double value = 0.0;
        return read_number(text, value);
      },
      "");
  return check;
}

/// The check of every text option: a value given is not empty (`-o ""` had written the
/// default file, as if no -o were given).
const CLI::Validator& non_empty_text() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string { return text.empty() ? "an empty value: expected a non-empty one" : ""; },
      "");
  return check;
}

}  // namespace

std::string read_number(std::string_view text, double& value) {
  std::string_view digits = text;
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-' && digits[1] != '+') digits.remove_prefix(1);
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, value);
  if (ec == std::errc::result_out_of_range)
    return fmt::format("{}: outside the range of a double (magnitudes from {:.3g} to {:.3g}, or 0)", text,
                       std::numeric_limits<double>::min(), std::numeric_limits<double>::max());
  if (digits.empty()) return "an empty value: expected a number";
  if (ec != std::errc{} || ptr != end) return fmt::format("{}: expected a number", text);
  return {};
}

Option& Option::required() {
  option_->required();
  return *this;
}
Option& Option::positive() {
  option_->check(number_check([](double v) { return std::isfinite(v) && v > 0.0; }, "a finite number > 0", "POSITIVE"));
  return *this;
}
Option& Option::non_negative() {
  option_->check(
      number_check([](double v) { return std::isfinite(v) && v >= 0.0; }, "a finite number >= 0", "NONNEGATIVE"));
  return *this;
}
Option& Option::in_range(double lo, double hi) {
  option_->check(number_check([lo, hi](double v) { return v >= lo && v <= hi; },
                              fmt::format("a number from {} to {}", lo, hi), fmt::format("in [{} - {}]", lo, hi)));
  return *this;
}
Option& Option::existing_file() {
  option_->check(CLI::ExistingFile);
  return *this;
}
Option& Option::one_of(const std::vector<std::string>& values, bool ignore_case) {
  if (ignore_case)
    option_->transform(CLI::IsMember(values, CLI::ignore_case));
  else
    option_->check(CLI::IsMember(values));
  return *this;
}
Option& Option::excludes(const Option& other) {
  option_->excludes(other.option_);
  return *this;
}
Option& Option::delimiter(char c) {
  option_->delimiter(c);
  return *this;
}

Option Command::option(const std::string& names, std::string& target, const std::string& help) {
  return Option(app_->add_option(names, target, help)->check(non_empty_text()));
}
Option Command::option(const std::string& names, double& target, const std::string& help) {
  return Option(app_->add_option(names, target, help)->check(representable_number()));
}
Option Command::option(const std::string& names, int& target, const std::string& help) {
  return Option(app_->add_option(names, target, help));
}
Option Command::option(const std::string& names, long& target, const std::string& help) {
  return Option(app_->add_option(names, target, help));
}
Option Command::option(const std::string& names, std::vector<std::string>& target, const std::string& help) {
  return Option(app_->add_option(names, target, help)->check(non_empty_text()));
}
Option Command::option(const std::string& names, std::vector<double>& target, const std::string& help) {
  return Option(app_->add_option(names, target, help)->check(representable_number()));
}
Option Command::flag(const std::string& names, bool& target, const std::string& help) {
  return Option(app_->add_flag(names, target, help));
}
Command Command::subcommand(const std::string& name, const std::string& help) {
  return Command(app_->add_subcommand(name, help));
}
bool Command::chosen() const { return app_->parsed(); }

CommandLine::CommandLine(const std::string& description, const std::string& program, const std::string& examples,
                         MallocSetup malloc_setup)
    : Command(nullptr), owned_(std::make_unique<CLI::App>(description, program)), malloc_setup_(malloc_setup) {
  app_ = owned_.get();
  app_->set_version_flag("--version", fmt::format("{} {} (git {})", program, k_version, k_git_revision));
  app_->add_flag("-q,--quiet", common_.quiet, "Print errors only; no progress display");
  app_->add_flag("-v,--verbose", common_.verbose, "More detail (repeat for debug output)");
  app_->footer("Examples:\n" + examples);
}

CommandLine::~CommandLine() = default;

void CommandLine::require_subcommand() {
  app_->require_subcommand(1);
  app_->fallthrough();  // -q, -v after the subcommand too
}

void set_log_prefix(const std::string& prefix) {
  std::string escaped;
  for (char c : prefix) escaped += c == '%' ? std::string("%%") : std::string(1, c);
  spdlog::set_pattern(escaped + ": %v");
  Progress::set_prefix(prefix);
}

namespace {

/// What is unknown among the command line's words, with the nearest known name: a
/// subcommand (CLI11 said "A subcommand is required" of `equilibria`) or a long option of the
/// chosen command (it said "--parameter is required" of `--paramter`, the word the user
/// typed not named); empty when every word is known. Option values are not looked at: the
/// subcommand is the first word that is not an option (the program's own options before it
/// are flags).
std::string unknown_word(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> known;
  std::vector<std::string> with_value;  // the options that take the next word as their value
  auto add_options = [&](const CLI::App& a) {
    for (const CLI::Option* o : a.get_options()) {
      const bool takes = o->get_type_size_max() > 0;
      for (const std::string& name : o->get_lnames()) {
        known.push_back("--" + name);
        if (takes) with_value.push_back("--" + name);
      }
      for (const std::string& name : o->get_snames())
        if (takes) with_value.push_back("-" + name);
    }
  };
  for (int i = 1; i < argc; ++i)  // help names what exists: CLI11's own
    if (std::string_view(argv[i]) == "--help" || std::string_view(argv[i]) == "-h") return "";
  add_options(app);
  const std::vector<CLI::App*> subcommands = app.get_subcommands([](CLI::App*) { return true; });
  bool chosen = subcommands.empty();
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;
    // The value of an option given as the next word ("-o --out") is not an option.
    if (i > 1 && std::find(with_value.begin(), with_value.end(), std::string(argv[i - 1])) != with_value.end())
      continue;
    if (word.rfind("--", 0) == 0) {
      const std::string name = word.substr(0, word.find('='));
      if (std::find(known.begin(), known.end(), name) != known.end()) continue;
      const std::string hint = nearest_name(name, known);
      return fmt::format("unknown option '{}'{}", name,
                         hint.empty() ? std::string() : fmt::format(" (did you mean '{}'?)", hint));
    }
    if (chosen || word.empty() || word[0] == '-') continue;
    std::vector<std::string> names;
    for (const CLI::App* sub : subcommands) names.push_back(sub->get_name());
    const auto it = std::find(names.begin(), names.end(), word);
    if (it == names.end()) {
      const std::string hint = nearest_name(word, names);
      return fmt::format("unknown subcommand '{}'{}; expected one of: {}", word,
                         hint.empty() ? std::string() : fmt::format(" (did you mean '{}'?)", hint),
                         fmt::join(names, ", "));
    }
    add_options(*subcommands[static_cast<std::size_t>(it - names.begin())]);
    chosen = true;
  }
  return "";
}

}  // namespace

int CommandLine::run(int argc, char** argv, const std::function<void()>& body) {
  CLI::App& app = *app_;
  const CommonOptions& options = common_;
  if (malloc_setup_ == MallocSetup::large_arrays) {
    restore_blas_environment();  // the re-executed image sets it again, and then unsets it
    tune_malloc_for_large_arrays(argv);
  } else
    keep_freed_memory();
  single_threaded_blas();
  if (const std::string unknown = unknown_word(app, argc, argv); !unknown.empty()) {
    std::fprintf(stderr, "%s: error: %s\nRun with --help for more information.\n", app.get_name().c_str(),
                 unknown.c_str());
    return k_exit_usage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return k_exit_usage;
  }

  auto logger = std::make_shared<spdlog::logger>(app.get_name(), std::make_shared<ResultsAndDiagnosticsSink>());
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%v");
  spdlog::set_level(options.quiet
                        ? spdlog::level::err
                        : (options.verbose >= 2 ? spdlog::level::debug
                                                : (options.verbose == 1 ? spdlog::level::info : spdlog::level::info)));
  Progress::set_enabled(!options.quiet);

  const std::string name = app.get_name();
  try {
    body();
    return k_exit_success;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: error: %s\nRun with --help for more information.\n", name.c_str(), e.what());
    return k_exit_usage;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
  } catch (const NumericalError& e) {
    std::fprintf(stderr, "%s: numerical failure: %s\n", name.c_str(), e.what());
  } catch (const OutputError& e) {
    std::fprintf(stderr, "%s: error writing output: %s\n", name.c_str(), e.what());
  } catch (const InternalError& e) {
    std::fprintf(stderr, "%s: internal error (a bug in shimmy; please report it with this line): %s\n", name.c_str(),
                 e.what());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", name.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", name.c_str(), e.what());
  }
  return k_exit_failure;
}

}  // namespace shimmy::io
