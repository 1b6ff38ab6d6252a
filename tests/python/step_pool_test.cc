// The vector env's thread pool (python/src/step_pool.h): every chunk of every Start runs
// exactly once and is complete when Finish returns, with 0 to 3 pool threads, the caller
// helping or not, and pool threads that went to sleep between jobs. The ThreadSanitizer pass
// of scripts/test.sh runs it too (suite name *Concurrency*).
#include "step_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace asyncrl::python {
namespace {

TEST(StepPoolConcurrency, EveryChunkRunsOnceAndIsDoneWhenFinishReturns) {
  for (const int threads : {0, 1, 2, 3}) {
    constexpr int kChunks = 7;
    constexpr int kRounds = 3000;
    std::vector<long> data(kChunks, 0);  // written by whichever thread runs the chunk, no atomics
    std::atomic<int> runs{0};
    StepPool pool(threads, [&](int c) {
      data[static_cast<std::size_t>(c)] += c + 1;
      runs.fetch_add(1, std::memory_order_relaxed);
    });
    EXPECT_EQ(pool.threads(), threads);
    for (int round = 0; round < kRounds; ++round) {
      pool.Start(kChunks);
      pool.Finish(/*help=*/round % 3 != 0);
      for (int c = 0; c < kChunks; ++c) {
        ASSERT_EQ(data[static_cast<std::size_t>(c)], static_cast<long>(round + 1) * (c + 1))
            << "threads " << threads << " round " << round << " chunk " << c;
      }
      // now and then long enough for the pool threads to stop spinning and sleep
      if (round % 1000 == 999) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    EXPECT_EQ(runs.load(), kChunks * kRounds);
  }
}

TEST(StepPoolConcurrency, AnUnusedPoolIsDestroyedCleanly) {
  for (const int threads : {0, 1, 4}) {
    StepPool pool(threads, [](int) {});
  }
  StepPool pool(2, [](int) {});
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // both threads asleep
  pool.Start(1);
  pool.Finish();
}

}  // namespace
}  // namespace asyncrl::python
