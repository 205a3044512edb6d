// The job pool of parallel.h: jobs submitted while the pool runs all run once, each writing
// its own slot; a long job runs the urgent jobs queued meanwhile when it asks; the first
// failure by index is rethrown after all have finished; a pool destroyed without finish
// drops the jobs not yet started.
#include "analyse/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <limits>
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

TEST(JobPool, ALongJobRunsTheUrgentJobsQueuedMeanwhileAndNoOther) {
  // On one thread: the first job (a curve) submits an urgent job (infinite priority, a
  // branch's spectrum) and an ordinary one, then calls run_urgent between its steps. The
  // urgent job runs there, inside the first; the ordinary one after it, and nothing twice.
  std::vector<std::string> order;
  JobPool pool(1);
  pool.submit([&] {
    order.push_back("long starts");
    pool.submit([&] { order.push_back("ordinary"); }, 1.0);
    pool.submit([&] { order.push_back("urgent"); }, std::numeric_limits<double>::infinity());
    pool.run_urgent();
    order.push_back("long ends");
  });
  pool.finish();
  EXPECT_EQ(order, (std::vector<std::string>{"long starts", "urgent", "long ends", "ordinary"}));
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
