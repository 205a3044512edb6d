#pragma once
/// \file Independent jobs on a few threads: the Hopf and fold curves of one run (each
/// special point in each direction) share nothing but the read-only system, so they are
/// continued side by side. Results do not depend on the number of threads: every job
/// writes only its own slot, and the caller reports them in job order.

#include "io/memory.h"

#include <Eigen/Core>

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

namespace shimmy::analyse {

/// Threads to use for `requested` (0: one per hardware thread) and `jobs` jobs.
[[nodiscard]] inline int thread_count(int requested, int jobs) {
  int t = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, std::min(t, jobs));
}

/// Jobs that arrive while the calling thread is busy with something else (the curves of
/// each special point as the branch locates it): `threads - 1` workers start at once and
/// take the submitted jobs, the one of largest priority first (the first submitted among
/// equals); `finish` makes the calling thread a worker too until every job has run. Job i
/// (in the order of submission) writes only its own results, so they do not depend on the
/// number of threads. When jobs throw, `finish` rethrows the exception of the lowest index.
class JobPool {
 public:
  /// `threads` - 1 workers besides the caller's thread; each first grows its malloc heap by
  /// `worker_heap_bytes` in huge pages (io::reserve_heap_in_huge_pages), while it waits for
  /// its first job.
  explicit JobPool(int threads, std::size_t worker_heap_bytes = 0) {
    if (threads > 1) Eigen::initParallel();
    for (int k = 1; k < threads; ++k)
      workers_.emplace_back([this, worker_heap_bytes] {
        if (worker_heap_bytes > 0) io::reserve_heap_in_huge_pages(worker_heap_bytes);
        work(false);
      });
  }
  JobPool(const JobPool&) = delete;
  JobPool& operator=(const JobPool&) = delete;
  /// Without `finish` (the submitting work failed): the jobs not yet started are dropped,
  /// the running ones finish.
  ~JobPool() {
    {
      const std::scoped_lock lock(mutex_);
      closed_ = true;
      dropped_ = true;
    }
    ready_.notify_all();
    for (auto& t : workers_)
      if (t.joinable()) t.join();
  }
  /// Queues job number `size()` (the next index).
  void submit(std::function<void()> job, double priority = 0.0) {
    {
      const std::scoped_lock lock(mutex_);
      jobs_.push_back({std::move(job), priority, false});
      errors_.emplace_back();
    }
    ready_.notify_one();
  }
  /// Runs here the queued jobs of infinite priority (work that others wait for, such as a
  /// branch's deferred spectra and locations), first submitted first, then returns: a long
  /// job calls it between its own steps, so that such work does not wait for it to end.
  void run_urgent() {
    for (;;) {
      std::size_t i = 0;
      std::function<void()> run;
      {
        const std::scoped_lock lock(mutex_);
        if (dropped_) return;
        auto it = std::find_if(jobs_.begin(), jobs_.end(), [](const Job& j) {
          return !j.taken && j.priority == std::numeric_limits<double>::infinity();
        });
        if (it == jobs_.end()) return;
        i = static_cast<std::size_t>(it - jobs_.begin());
        it->taken = true;
        run = std::move(it->run);
      }
      try {
        run();
      } catch (...) {
        const std::scoped_lock lock(mutex_);
        errors_[i] = std::current_exception();
      }
    }
  }
  /// Runs the remaining jobs here as well, waits for all of them, and rethrows the first
  /// failure (by index).
  void finish() {
    {
      const std::scoped_lock lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
    work(true);
    for (auto& t : workers_) t.join();
    workers_.clear();
    for (const auto& e : errors_)
      if (e) std::rethrow_exception(e);
  }

 private:
  struct Job {
    std::function<void()> run;
    double priority;
    bool taken;
  };
  void work(bool caller) {
    for (;;) {
      std::size_t i = 0;
      std::function<void()> run;
      {
        std::unique_lock lock(mutex_);
        auto pick = [&] {
          if (dropped_) return false;
          bool found = false;
          for (std::size_t k = 0; k < jobs_.size(); ++k)
            if (!jobs_[k].taken && (!found || jobs_[k].priority > jobs_[i].priority)) {
              i = k;
              found = true;
            }
          return found;
        };
        if (caller) {
          if (!pick()) return;
        } else {
          ready_.wait(lock, [&] { return closed_ || pick(); });
          if (!pick()) return;  // closed and nothing left
        }
        jobs_[i].taken = true;
        run = std::move(jobs_[i].run);
      }
      try {
        run();
      } catch (...) {
        const std::scoped_lock lock(mutex_);
        errors_[i] = std::current_exception();
      }
    }
  }
  std::mutex mutex_;
  std::condition_variable ready_;
  bool closed_ = false, dropped_ = false;
  std::vector<Job> jobs_;
  std::vector<std::exception_ptr> errors_;
  std::vector<std::thread> workers_;
};

/// Calls job(i) once for every i in [0, count) on up to `threads` threads (the calling
/// thread among them): a JobPool of all the jobs at once. When jobs throw, the exception of
/// the lowest index is rethrown after all threads have finished; the other jobs still run
/// to completion.
template <typename Job>
void parallel_for(int count, int threads, Job&& job) {
  if (count <= 0) return;
  JobPool pool(std::max(1, std::min(threads, count)));
  for (int i = 0; i < count; ++i) pool.submit([&job, i] { job(i); });
  pool.finish();
}

}  // namespace shimmy::analyse
