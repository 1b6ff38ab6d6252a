#include "asyncrl/util/affinity.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <thread>
#include <vector>

namespace asyncrl {
namespace {

// The mask as read, against one set with pthread_setaffinity_np: a thread restricted to
// one core reads exactly that core, and a thread it starts inherits it (what asyncrl scale's
// per-core baseline and runtime.pin rely on). Runs in a thread of its own so the test
// process keeps its mask.
TEST(ThreadCores, ReadsTheMaskAndThreadsInheritIt) {
  const std::vector<int> all = ThreadCores();
  ASSERT_FALSE(all.empty());
  EXPECT_TRUE(std::is_sorted(all.begin(), all.end()));
  EXPECT_LE(all.size(), static_cast<size_t>(CPU_SETSIZE));
  const int last = all.back();
  std::vector<int> pinned, inherited;
  std::thread t([&] {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(last, &one);
    ASSERT_EQ(pthread_setaffinity_np(pthread_self(), sizeof(one), &one), 0);
    pinned = ThreadCores();
    std::thread child([&] { inherited = ThreadCores(); });
    child.join();
  });
  t.join();
  EXPECT_EQ(pinned, std::vector<int>{last});
  EXPECT_EQ(inherited, std::vector<int>{last});
  EXPECT_EQ(ThreadCores(), all);  // this thread's mask is untouched
}

}  // namespace
}  // namespace asyncrl
