#include "io/cli.h"

#include "io/check.h"
#include "io/error.h"
#include "io/memory.h"
#include "io/progress.h"
#include "shimmy_version.h"

#include <fmt/format.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <mutex>

namespace shimmy::io {
namespace {

/// Results (info) to stdout, diagnostics (debug detail, warnings, errors) to stderr:
/// `> results.txt` keeps what the run found, `2> log.txt` what it had to say about it.
class ResultsAndDiagnosticsSink final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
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

}  // namespace

void add_common_options(CLI::App& app, CommonOptions& options, const std::string& program,
                        const std::string& examples) {
  app.set_version_flag("--version", fmt::format("{} {} (git {})", program, k_version, k_git_revision));
  app.add_flag("-q,--quiet", options.quiet, "Print errors only; no progress display");
  app.add_flag("-v,--verbose", options.verbose, "More detail (repeat for debug output)");
  app.footer("Examples:\n" + examples);
}

void set_log_prefix(const std::string& prefix) {
  std::string escaped;
  for (char c : prefix) escaped += c == '%' ? std::string("%%") : std::string(1, c);
  spdlog::set_pattern(escaped + ": %v");
  Progress::set_prefix(prefix);
}

int run_stage(CLI::App& app, CommonOptions& options, int argc, char** argv, const std::function<void()>& body) {
  tune_malloc_for_large_arrays(argv);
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
