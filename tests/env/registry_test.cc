#include "asyncrl/env/registry.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "asyncrl/env/cartpole.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env {
namespace {

// The built-in ids in registration order: the classic ones, then MinAtar's two per game of
// this build (minatar::Games()).
std::vector<std::string> BuiltinIds() {
  std::vector<std::string> ids = {
      "CartPole-v1",  "Acrobot-v1",          "MountainCar-v0", "LunarLander-v3", "LunarLanderContinuous-v3",
      "CarRacing-v3", "CarRacingDiscrete-v3"};
  for (const minatar::GameEntry& g : minatar::Games()) {
    for (const char* v : {"-v0", "-v1"}) ids.push_back(std::string("MinAtar/") + g.name + v);
  }
  return ids;
}

// Other tests of this binary (the ALE adapter's, the plugins') register ids of their own at
// run time, after the built-in ones. So these tests hold whether they run alone (ctest runs one
// per process) or after those in one process (running the test binary by hand).
std::vector<std::string> BuiltinRegisteredIds() {
  std::vector<std::string> ids;
  for (const Registration& r : Registrations()) {
    if (r.origin == kBuiltinOrigin) ids.push_back(r.spec.id);
  }
  return ids;
}

std::string RegisteredList() {
  std::string list;
  for (const std::string& id : RegisteredIds()) list += (list.empty() ? "" : ", ") + id;
  return list;
}

TEST(Registry, ListsTheRegisteredEnvs) {
  EXPECT_EQ(BuiltinRegisteredIds(), BuiltinIds());
  // the built-in ones come first, in registration order
  const std::vector<std::string> all = RegisteredIds();
  ASSERT_GE(all.size(), BuiltinIds().size());
  EXPECT_EQ(std::vector<std::string>(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(BuiltinIds().size())),
            BuiltinIds());
  EXPECT_GE(minatar::Games().size(), 3u);
}

TEST(Registry, SpecOfGivesLimitsAndThresholds) {
  const EnvSpec cp = SpecOf("CartPole-v1");
  EXPECT_EQ(cp.max_episode_steps, 500);
  EXPECT_EQ(cp.reward_threshold, 475.0);
  EXPECT_TRUE(cp.has_reward_threshold);
  EXPECT_EQ(SpecOf("Acrobot-v1").max_episode_steps, 500);
  EXPECT_EQ(SpecOf("Acrobot-v1").reward_threshold, -100.0);
  EXPECT_EQ(SpecOf("MountainCar-v0").max_episode_steps, 200);
  EXPECT_EQ(SpecOf("MountainCar-v0").reward_threshold, -110.0);
  for (const char* id : {"LunarLander-v3", "LunarLanderContinuous-v3"}) {
    EXPECT_EQ(SpecOf(id).max_episode_steps, 1000) << id;
    EXPECT_EQ(SpecOf(id).reward_threshold, 200.0) << id;
  }
  for (const char* id : {"CarRacing-v3", "CarRacingDiscrete-v3"}) {
    EXPECT_EQ(SpecOf(id).max_episode_steps, 1000) << id;
    EXPECT_EQ(SpecOf(id).reward_threshold, 900.0) << id;
  }
}

TEST(Registry, MakeWrapsInTimeLimit) {
  std::unique_ptr<Env> env = Make("CartPole-v1");
  const auto* limited = dynamic_cast<const TimeLimit*>(env.get());
  ASSERT_NE(limited, nullptr);
  EXPECT_EQ(limited->max_episode_steps(), 500);
  EXPECT_EQ(env->spec().max_episode_steps, 500);

  std::unique_ptr<Env> shorter = Make("CartPole-v1", 50);
  EXPECT_EQ(shorter->spec().max_episode_steps, 50);
  EXPECT_EQ(dynamic_cast<const TimeLimit&>(*shorter).max_episode_steps(), 50);
  EXPECT_THROW(Make("CartPole-v1", -1), InputError);

  EXPECT_EQ(dynamic_cast<const TimeLimit*>(MakeUnwrapped("CartPole-v1").get()), nullptr);
}

TEST(Registry, UnknownIdNamesTheNearestAndAll) {
  try {
    Make("CartPol-v1");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown env id 'CartPol-v1' (did you mean CartPole-v1?); registered: " + RegisteredList());
  }
  try {
    SpecOf("Pong-v5");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "unknown env id 'Pong-v5'; registered: " + RegisteredList());
  }
  EXPECT_THROW(MakeUnwrapped("acrobot"), InputError);
}

// What was switched on the id string lives in the spec: the no-op, the render rate and size.
TEST(Registry, SpecsCarryTheNoopTheRenderRateAndTheNominalBounds) {
  EXPECT_FALSE(SpecOf("CartPole-v1").has_noop);
  EXPECT_EQ(SpecOf("CartPole-v1").render_fps, 50.0);
  EXPECT_EQ(SpecOf("Acrobot-v1").render_fps, 15.0);
  EXPECT_EQ(SpecOf("MountainCar-v0").render_fps, 30.0);
  for (const char* id : {"Acrobot-v1", "MountainCar-v0"}) {
    EXPECT_TRUE(SpecOf(id).has_noop) << id;
    EXPECT_EQ(NoopActionOf(id)->index, 1) << id;
  }
  EXPECT_EQ(NoopActionOf("LunarLander-v3")->index, 0);
  EXPECT_EQ(std::vector<float>(NoopActionOf("LunarLanderContinuous-v3")->values.begin(),
                               NoopActionOf("LunarLanderContinuous-v3")->values.end()),
            (std::vector<float>{0.0f, 0.0f}));
  EXPECT_EQ(NoopActionOf("CarRacing-v3")->values.size(), 3u);
  EXPECT_FALSE(NoopActionOf("CartPole-v1").has_value());
  EXPECT_EQ(SpecOf("LunarLander-v3").nominal_bound_elements, std::vector<int>{4});
  std::size_t builtin = 0;
  for (const Registration& r : Registrations()) {
    if (r.origin != kBuiltinOrigin) continue;
    ++builtin;
    // MinAtar draws its 10x10 grid at 16 pixels a cell
    const int height = r.spec.id.starts_with("MinAtar/") ? 160 : 400;
    const int width = r.spec.id.starts_with("MinAtar/") ? 160 : 600;
    EXPECT_EQ(r.spec.render_height, height) << r.spec.id;
    EXPECT_EQ(r.spec.render_width, width) << r.spec.id;
  }
  EXPECT_EQ(builtin, BuiltinIds().size());
  EXPECT_TRUE(SpecOf("MinAtar/Breakout-v1").has_noop);
  EXPECT_EQ(NoopActionOf("MinAtar/Breakout-v1")->index, 0);
}

TEST(Registry, RegisteringAnIdTwiceOrABadSpecIsAnInputErrorNamingIt) {
  const std::size_t before = RegisteredIds().size();
  const auto make = [] { return std::make_unique<CartPole>(); };
  try {
    Register(CartPole::Spec(), make);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "env id 'CartPole-v1' is already registered (built-in)");
  }
  const auto fails = [&](EnvSpec spec, const std::string& expected, EnvFactory factory = nullptr) {
    try {
      Register(std::move(spec), factory ? factory : EnvFactory(make));
      ADD_FAILURE() << "no InputError for " << expected;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  fails({.id = ""}, "empty id");
  fails({.id = "my env"}, "'my env': it holds a space");
  fails({.id = std::string(129, 'x')}, "longer than 128");
  fails({.id = "x/Neg-v0", .max_episode_steps = -1}, "'x/Neg-v0': max_episode_steps must be >= 0, got -1");
  fails({.id = "x/Fps-v0", .render_fps = 0.0}, "render_fps must be finite and > 0");
  fails({.id = "x/Size-v0", .render_height = 0}, "the render size must be positive");
  EnvSpec no_factory{.id = "x/NoFactory-v0"};
  try {
    Register(no_factory, EnvFactory());
    ADD_FAILURE() << "no InputError for an empty factory";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the factory is empty"), std::string::npos) << e.what();
  }
  // none of them was registered
  EXPECT_EQ(RegisteredIds().size(), before);
}

// In a child process (a death test), so that the ids stay out of this process's registry:
// threads registering at once each get their id in, every lookup sees a whole table, and
// of two registering the same id exactly one wins.
TEST(Registry, ConcurrentRegistrationIsSafe) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::size_t before = RegisteredIds().size();
  const auto run = [before] {
    constexpr int kThreads = 8, kEach = 50;
    std::atomic<int> duplicates{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([t, &duplicates] {
        for (int i = 0; i < kEach; ++i) {
          Register({.id = Format("t", t, "/Env-", i)}, [] { return std::make_unique<CartPole>(); });
          SpecOf("CartPole-v1");
          try {
            Register({.id = Format("shared/Env-", i)}, [] { return std::make_unique<CartPole>(); });
          } catch (const InputError&) {
            ++duplicates;
          }
        }
      });
    }
    for (std::thread& th : threads) th.join();
    const std::size_t n = RegisteredIds().size();
    std::fprintf(stderr, "ids %zu duplicates %d\n", n, duplicates.load());
    std::exit(n == before + kThreads * kEach + kEach && duplicates == (kThreads - 1) * kEach ? 0 : 1);
  };
  EXPECT_EXIT(run(), ::testing::ExitedWithCode(0), "ids [0-9]+ duplicates 350");
}

}  // namespace
}  // namespace asyncrl::env
