#include "io/progress.h"

#include "io/memory.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <atomic>
#include <cstdio>

namespace shimmy::io {
namespace {
std::atomic<bool> g_progress_enabled{true};
std::string g_progress_prefix;  // the part a stage works on (set_progress_prefix), set before any thread
constexpr std::chrono::milliseconds k_delay{1500};
constexpr std::chrono::milliseconds k_tty_interval{100};
constexpr std::chrono::seconds k_log_interval{5};
}  // namespace

void Progress::set_enabled(bool enabled) { g_progress_enabled = enabled; }
void Progress::set_prefix(std::string prefix) { g_progress_prefix = std::move(prefix); }

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && g_progress_enabled.load()),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(Clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(std::uint64_t done) {
  done_ = done;
  if (!enabled_) return;
  const auto now = Clock::now();
  if (now - start_ < k_delay) return;
  const auto interval = tty_ ? std::chrono::duration_cast<Clock::duration>(k_tty_interval)
                             : std::chrono::duration_cast<Clock::duration>(k_log_interval);
  if (shown_ && now - last_draw_ < interval) return;
  last_draw_ = now;
  draw(done, false);
}

void Progress::draw(std::uint64_t done, bool final_line) {
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  std::string line;
  if (total_ > 0) {
    const double fraction = static_cast<double>(done) / static_cast<double>(total_);
    constexpr int k_width = 30;
    const int filled = static_cast<int>(fraction * k_width + 0.5);
    line = fmt::format(
        "{:<28} [{}{}] {:5.1f}% {}/{} {:.1f}s", label_, std::string(static_cast<std::size_t>(filled), '#'),
        std::string(static_cast<std::size_t>(k_width - filled), '.'), 100.0 * fraction, done, total_, elapsed);
  } else {
    // No known total: the time so far is what the reader can use (a bare count of
    // internal work units is not).
    line = fmt::format("{:<28} {} {:.1f} s", label_, final_line ? "done in" : "running,", elapsed);
  }
  if (!g_progress_prefix.empty()) line = g_progress_prefix + ": " + line;
  if (tty_) {
    std::fputs(("\r" + line + (final_line ? "\n" : "")).c_str(), stderr);
  } else {
    std::fputs((line + "\n").c_str(), stderr);
  }
  std::fflush(stderr);
  shown_ = true;
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (enabled_ && shown_) draw(total_ > 0 ? total_ : done_, true);
}

StepLog::StepLog(std::string prefix) : prefix_(std::move(prefix)), last_(std::chrono::steady_clock::now()) {}

void StepLog::restart() { last_ = std::chrono::steady_clock::now(); }

void StepLog::lap(std::string_view step) {
  const auto now = std::chrono::steady_clock::now();
  if (spdlog::should_log(spdlog::level::debug)) {
    const ResidentMemory memory = resident_memory();
    spdlog::debug("  {}: {:<36} {:7.3f} s {:7.0f} MiB (peak {:.0f} MiB)", prefix_, step,
                  std::chrono::duration<double>(now - last_).count(), memory.current_mib, memory.peak_mib);
  }
  last_ = std::chrono::steady_clock::now();
}

}  // namespace shimmy::io
