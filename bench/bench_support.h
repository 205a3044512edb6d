#pragma once
// Shared by the benchmark programs: timing, memory and running CalculiX in a child process.

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace shimmy::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct ChildRun {
  double seconds = 0;
  double peak_mb = 0;  ///< the child's maximum resident set
  int status = -1;
};

/// Runs Debian's ccx on `job`.inp in `dir`, single thread, log to ccx.log.
inline ChildRun run_ccx(const std::filesystem::path& dir, const std::string& job) {
  const auto t0 = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(127);
    setenv("OMP_NUM_THREADS", "1", 1);
    setenv("CCX_NPROC_STIFFNESS", "1", 1);
    setenv("CCX_NPROC_EQUATION_SOLVER", "1", 1);
    if (std::freopen("ccx.log", "w", stdout) == nullptr) _exit(127);
    execlp("ccx", "ccx", "-i", job.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  return {seconds_since(t0), static_cast<double>(usage.ru_maxrss) / 1024.0,
          WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

}  // namespace shimmy::bench
