#include "asyncrl/env/registry.h"

#include <gtest/gtest.h>

#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env {
namespace {

TEST(Registry, ListsTheRegisteredEnvs) {
  EXPECT_EQ(RegisteredIds(),
            (std::vector<std::string>{"CartPole-v1", "Acrobot-v1", "MountainCar-v0", "LunarLander-v3",
                                      "LunarLanderContinuous-v3", "CarRacing-v3", "CarRacingDiscrete-v3"}));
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
    EXPECT_STREQ(
        e.what(),
        "unknown env id 'CartPol-v1' (did you mean CartPole-v1?); registered: CartPole-v1, "
        "Acrobot-v1, MountainCar-v0, LunarLander-v3, LunarLanderContinuous-v3, CarRacing-v3, CarRacingDiscrete-v3");
  }
  try {
    SpecOf("Pong-v5");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "unknown env id 'Pong-v5'; registered: CartPole-v1, Acrobot-v1, MountainCar-v0, LunarLander-v3, "
                 "LunarLanderContinuous-v3, CarRacing-v3, CarRacingDiscrete-v3");
  }
  EXPECT_THROW(MakeUnwrapped("acrobot"), InputError);
}

}  // namespace
}  // namespace asyncrl::env
