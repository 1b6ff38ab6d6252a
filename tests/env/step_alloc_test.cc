// Step and Reset must not allocate (STYLE.md habit 2): counted by replacing the global
// operator new of this test binary with a counting one. Box2D envs may allocate in Reset
// (see NewWorldPerReset). Box2D's own pool allocator takes memory with malloc, which this
// count does not see.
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

// Envs that build a new Box2D world on every Reset, as Gymnasium v3 does (a reused world
// keeps broad-phase and contact order from earlier episodes, so a seed's trajectory would
// depend on history). Their Reset allocates the world; their Step still must not.
bool NewWorldPerReset(const std::string& id) {
  return id == "LunarLander-v3" || id == "LunarLanderContinuous-v3" || id == "CarRacing-v3" ||
         id == "CarRacingDiscrete-v3";
}

TEST(StepAllocations, NoneInStepOrReset) {
  for (const std::string& id : RegisteredIds()) {
    SCOPED_TRACE(id);
    const std::unique_ptr<Env> env = Make(id);
    std::vector<float> obs = testing::ObsBuffer(*env);
    env->Reset(1, obs);
    Rng rng(testing::TestSeed(1));
    std::vector<float> values(static_cast<std::size_t>(env->action_space().Size()));
    long in_step = 0, in_reset = 0, resets = 0;
    for (int t = 0; t < 5000; ++t) {
      const Action a = testing::RandomAction(env->action_space(), rng, values);
      const long before_step = g_allocations.load();
      const bool done = env->Step(a, obs).done();
      in_step += g_allocations.load() - before_step;
      if (done) {
        const long before_reset = g_allocations.load();
        env->Reset(std::nullopt, obs);
        in_reset += g_allocations.load() - before_reset;
        ++resets;
      }
    }
    const long before_reset = g_allocations.load();
    env->Reset(2, obs);
    in_reset += g_allocations.load() - before_reset;
    EXPECT_EQ(in_step, 0);
    if (NewWorldPerReset(id)) {
      EXPECT_LE(in_reset, resets + 1) << "one allocation (the world) per Reset";
    } else if (id.starts_with("ALE/")) {
      // the ALE's reset_game builds its starting-action list (a std::vector) inside the emulator
      EXPECT_LE(in_reset, 4 * (resets + 1)) << "a few allocations inside the ALE per Reset";
    } else {
      EXPECT_EQ(in_reset, 0);
    }
  }
}

TEST(StepAllocations, CounterWorks) {
  const long before = g_allocations.load();
  std::vector<int> v(3);
  EXPECT_EQ(g_allocations.load() - before, 1);
}

}  // namespace
}  // namespace asyncrl::env
