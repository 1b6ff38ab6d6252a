// Step and Reset must not allocate (STYLE.md habit 2): counted by replacing the global
// operator new of this test binary with a counting one.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "asyncrl/env/registry.h"
#include "env/env_test_util.h"

namespace {
std::atomic<long> g_allocations{0};

void* CountedAlloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return CountedAlloc(n); }
void* operator new[](std::size_t n) { return CountedAlloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace asyncrl::env {
namespace {

TEST(StepAllocations, NoneInStepOrReset) {
  for (const std::string& id : RegisteredIds()) {
    SCOPED_TRACE(id);
    const std::unique_ptr<Env> env = Make(id);
    std::vector<float> obs = testing::ObsBuffer(*env);
    env->Reset(1, obs);
    Rng rng(testing::TestSeed(1));
    std::vector<float> values(static_cast<std::size_t>(env->action_space().Size()));
    const long before = g_allocations.load();
    for (int t = 0; t < 5000; ++t) {
      const Action a = testing::RandomAction(env->action_space(), rng, values);
      if (env->Step(a, obs).done()) env->Reset(std::nullopt, obs);
    }
    env->Reset(2, obs);
    EXPECT_EQ(g_allocations.load() - before, 0);
  }
}

TEST(StepAllocations, CounterWorks) {
  const long before = g_allocations.load();
  std::vector<int> v(3);
  EXPECT_EQ(g_allocations.load() - before, 1);
}

}  // namespace
}  // namespace asyncrl::env
