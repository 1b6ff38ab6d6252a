#include "asyncrl/env/time_limit.h"

#include <gtest/gtest.h>

#include "asyncrl/env/cartpole.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

TEST(TimeLimit, TruncatesExactlyAtTheLimit) {
  // MountainCar never terminates within 10 noop steps from its reset range
  TimeLimit env(MakeUnwrapped("MountainCar-v0"), 10);
  std::vector<float> obs(2);
  for (int episode = 0; episode < 3; ++episode) {
    env.Reset(episode == 0 ? std::optional<uint64_t>(1) : std::nullopt, obs);
    EXPECT_EQ(env.elapsed_steps(), 0);
    for (int t = 1; t <= 10; ++t) {
      const StepResult r = env.Step(testing::Act(1), obs);
      EXPECT_EQ(env.elapsed_steps(), t);
      EXPECT_FALSE(r.terminated);
      EXPECT_EQ(r.truncated, t == 10);
    }
    EXPECT_THROW(env.Step(testing::Act(1), obs), InternalError);
  }
}

TEST(TimeLimit, SpecCarriesTheLimit) {
  TimeLimit env(std::make_unique<CartPole>(), 77);
  EXPECT_EQ(env.spec().id, "CartPole-v1");
  EXPECT_EQ(env.spec().max_episode_steps, 77);
  EXPECT_EQ(env.spec().reward_threshold, 475.0);
  EXPECT_EQ(env.max_episode_steps(), 77);
  EXPECT_EQ(&env.observation_space(), &env.inner().observation_space());
  EXPECT_THROW(TimeLimit(std::make_unique<CartPole>(), 0), InputError);
}

TEST(TimeLimit, StepBeforeResetThrows) {
  TimeLimit env(std::make_unique<CartPole>(), 5);
  std::vector<float> obs(4);
  EXPECT_THROW(env.Step(testing::Act(0), obs), InternalError);
}

TEST(TimeLimit, BadActionDoesNotCountAStep) {
  TimeLimit env(std::make_unique<CartPole>(), 5);
  std::vector<float> obs(4);
  env.Reset(1, obs);
  EXPECT_THROW(env.Step(testing::Act(7), obs), InputError);
  EXPECT_EQ(env.elapsed_steps(), 0);
}

TEST(TimeLimit, StateCarriesTheCounter) {
  auto make = [] { return TimeLimit(MakeUnwrapped("MountainCar-v0"), 10); };
  TimeLimit a = make();
  std::vector<float> obs(2);
  a.Reset(3, obs);
  for (int t = 0; t < 6; ++t) a.Step(testing::Act(1), obs);
  TimeLimit b = make();
  b.RestoreState(a.SaveState());
  EXPECT_EQ(b.elapsed_steps(), 6);
  for (int t = 7; t <= 10; ++t) EXPECT_EQ(b.Step(testing::Act(1), obs).truncated, t == 10);
  EXPECT_THROW(b.Step(testing::Act(1), obs), InternalError);
  // the ended episode is part of the state too
  TimeLimit c = make();
  c.RestoreState(b.SaveState());
  EXPECT_THROW(c.Step(testing::Act(1), obs), InternalError);
}

TEST(TimeLimit, RestoreRejectsAnotherLimit) {
  TimeLimit a(MakeUnwrapped("MountainCar-v0"), 10);
  TimeLimit b(MakeUnwrapped("MountainCar-v0"), 20);
  std::vector<float> obs(2);
  a.Reset(1, obs);
  try {
    b.RestoreState(a.SaveState());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("time limit of 10"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace asyncrl::env
