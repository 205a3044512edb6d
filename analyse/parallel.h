#pragma once
/// \file Independent jobs on a few threads: the Hopf and fold curves of one run (each
/// special point in each direction) share nothing but the read-only system, so they are
/// continued side by side. Results do not depend on the number of threads: every job
/// writes only its own slot, and the caller reports them in job order.

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

namespace shimmy::analyse {

/// Threads to use for `requested` (0: one per hardware thread) and `jobs` jobs.
[[nodiscard]] inline int thread_count(int requested, int jobs) {
  int t = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, std::min(t, jobs));
}

/// Calls job(i) once for every i in [0, count) on up to `threads` threads (the calling
/// thread among them). When jobs throw, the exception of the lowest index is rethrown
/// after all threads have finished; the other jobs still run to completion.
template <typename Job>
void parallel_for(int count, int threads, Job&& job) {
  if (count <= 0) return;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(count));
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int i = next++; i < count; i = next++) {
      try {
        job(i);
      } catch (...) {
        errors[static_cast<std::size_t>(i)] = std::current_exception();
      }
    }
  };
  const int t = std::max(1, std::min(threads, count));
  if (t > 1) Eigen::initParallel();  // Eigen's cache-size statics, before the threads
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(t - 1));
  for (int k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace shimmy::analyse
