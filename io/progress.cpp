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
    : m_label(std::move(label)),
      m_total(total),
      m_enabled(enabled && g_progress_enabled.load()),
      m_tty(::isatty(STDERR_FILENO) != 0),
      m_start(Clock::now()),
      m_last_draw(m_start) {}

Progress::~Progress() { finish(); }

void Progress::update(std::uint64_t done) {
  m_done = done;
  if (!m_enabled) return;
  const auto now = Clock::now();
  if (now - m_start < k_delay) return;
  const auto interval = m_tty ? std::chrono::duration_cast<Clock::duration>(k_tty_interval)
                              : std::chrono::duration_cast<Clock::duration>(k_log_interval);
  if (m_shown && now - m_last_draw < interval) return;
  m_last_draw = now;
  draw(done, false);
}

void Progress::draw(std::uint64_t done, bool final_line) {
  const double elapsed = std::chrono::duration<double>(Clock::now() - m_start).count();
  std::string line;
  if (m_total > 0) {
    const double fraction = static_cast<double>(done) / static_cast<double>(m_total);
    constexpr int k_width = 30;
    const int filled = static_cast<int>(fraction * k_width + 0.5);
    line = fmt::format("{:<28} [{}{}] {:5.1f}% {}/{} {:.1f}s", m_label, std::string(static_cast<std::size_t>(filled), '#'),
                       std::string(static_cast<std::size_t>(k_width - filled), '.'), 100.0 * fraction, done, m_total,
                       elapsed);
  } else {
    // No known total: the time so far is what the reader can use (a bare count of
    // internal work units is not).
    line = fmt::format("{:<28} {} {:.1f} s", m_label, final_line ? "done in" : "running,", elapsed);
  }
  if (!g_progress_prefix.empty()) line = g_progress_prefix + ": " + line;
  if (m_tty) {
    std::fputs(("\r" + line + (final_line ? "\n" : "")).c_str(), stderr);
  } else {
    std::fputs((line + "\n").c_str(), stderr);
  }
  std::fflush(stderr);
  m_shown = true;
}

void Progress::finish() {
  if (m_finished) return;
  m_finished = true;
  if (m_enabled && m_shown) draw(m_total > 0 ? m_total : m_done, true);
}

StepLog::StepLog(std::string prefix) : m_prefix(std::move(prefix)), m_last(std::chrono::steady_clock::now()) {}

void StepLog::restart() { m_last = std::chrono::steady_clock::now(); }

void StepLog::lap(std::string_view step) {
  const auto now = std::chrono::steady_clock::now();
  if (spdlog::should_log(spdlog::level::debug)) {
    const ResidentMemory memory = resident_memory();
    spdlog::debug("  {}: {:<36} {:7.3f} s {:7.0f} MiB (peak {:.0f} MiB)", m_prefix, step,
                  std::chrono::duration<double>(now - m_last).count(), memory.current_mib, memory.peak_mib);
  }
  m_last = std::chrono::steady_clock::now();
}

}  // namespace shimmy::io
