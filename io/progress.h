#pragma once
/// \file Progress display for long steps. Nothing is shown for steps that end within
/// `delay` (1.5 s by default), so quick runs stay quiet; on a terminal the line redraws in
/// place, elsewhere (CI logs) a line is printed at most every few seconds.

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

namespace shimmy::io {

class Progress {
 public:
  /// `total` is the number of work units (0 when unknown).
  Progress(std::string label, std::uint64_t total, bool enabled = true);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress();

  /// Reports `done` units finished. Cheap enough to call per work unit.
  void update(std::uint64_t done);
  /// Ends the display (prints the final elapsed time if anything was shown).
  void finish();

  /// Globally enables or disables progress (the stages' --quiet).
  static void set_enabled(bool enabled);
  /// Starts every progress line with "prefix: " (io::set_log_prefix sets both).
  static void set_prefix(std::string prefix);

 private:
  void draw(std::uint64_t done, bool final_line);
  using Clock = std::chrono::steady_clock;
  std::string label_;
  std::uint64_t total_;
  bool enabled_;
  bool tty_;
  bool shown_ = false;
  bool finished_ = false;
  std::uint64_t done_ = 0;
  Clock::time_point start_;
  Clock::time_point last_draw_;
};

/// Timing of the steps of a long computation, logged at debug level (-vv) as
///   "  <prefix>: <step>   <seconds> s  <resident> MiB (peak <peak> MiB)".
/// Each lap measures the time since the previous one (or since construction / restart).
class StepLog {
 public:
  explicit StepLog(std::string prefix);
  void lap(std::string_view step);
  void restart();  ///< the next lap starts now (time spent outside the steps is not counted)

 private:
  std::string prefix_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace shimmy::io
