// The job pool of parallel.h: jobs submitted while the pool runs all run once, each writing
// its own slot; the first failure by index is rethrown after all have finished; a pool
// destroyed without finish drops the jobs not yet started.
#include "analyse/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

namespace shimmy::analyse {
namespace {

TEST(JobPool, EveryJobSubmittedWhileOthersRunRunsOnceWhateverTheThreads) {
  for (int threads : {1, 2, 3}) {
    SCOPED_TRACE(threads);
    std::vector<int> runs(40, 0);
    JobPool pool(threads);
    for (int i = 0; i < 40; ++i) {
      pool.submit([&runs, i] { runs[i] += i; }, i % 3);
      if (i % 10 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // workers busy meanwhile
    }
    pool.finish();
    for (int i = 0; i < 40; ++i) EXPECT_EQ(runs[i], i);
  }
}

TEST(JobPool, OnOneThreadTheLargestPriorityRunsFirst) {
  std::vector<int> order;
  JobPool pool(1);  // no workers: finish runs them all here, in priority order
  pool.submit([&] { order.push_back(0); }, 1.0);
  pool.submit([&] { order.push_back(1); }, 5.0);
  pool.submit([&] { order.push_back(2); }, 1.0);
  pool.finish();
  EXPECT_EQ(order, (std::vector<int>{1, 0, 2}));  // equals in submission order
}

TEST(JobPool, TheFailureOfTheLowestIndexIsRethrownAfterAllJobsRan) {
  std::atomic<int> ran{0};
  JobPool pool(2);
  for (int i = 0; i < 6; ++i)
    pool.submit([&ran, i] {
      ++ran;
      if (i == 2 || i == 4) throw std::runtime_error("job " + std::to_string(i));
    });
  try {
    pool.finish();
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 2");
  }
  EXPECT_EQ(ran.load(), 6);
}

TEST(JobPool, WithoutFinishTheJobsNotStartedAreDropped) {
  std::atomic<int> ran{0};
  {
    JobPool pool(1);  // no workers: nothing starts before finish
    for (int i = 0; i < 5; ++i) pool.submit([&ran] { ++ran; });
  }
  EXPECT_EQ(ran.load(), 0);
}

}  // namespace
}  // namespace shimmy::analyse
