#include "asyncrl/env/mountain_car.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

// Moore (1990) as in Gymnasium, written from the published update rule:
// v' = clip(v + 0.001 (a - 1) - 0.0025 cos(3p), +-0.07); p' = clip(p + v', [-1.2, 0.6]);
// v' = 0 when the car hits the left wall moving left.
struct Ref {
  double p, v;
};

Ref RefStep(const Ref& s, int a) {
  double v = s.v + 0.001 * (a - 1) - 0.0025 * std::cos(3 * s.p);
  v = std::max(-0.07, std::min(0.07, v));
  double p = std::max(-1.2, std::min(0.6, s.p + v));
  if (p <= -1.2 && v < 0) v = 0;
  return {p, v};
}

bool RefTerminal(const Ref& s) { return s.p >= 0.5 && s.v >= 0.0; }

TEST(MountainCar, SpecAndSpaces) {
  MountainCar env;
  EXPECT_EQ(env.spec().id, "MountainCar-v0");
  EXPECT_EQ(env.spec().max_episode_steps, 200);
  EXPECT_EQ(env.spec().reward_threshold, -110.0);
  EXPECT_EQ(env.action_space().ToString(), "Discrete(3)");
  const Space& obs = env.observation_space();
  EXPECT_EQ(obs.ToString(), "Box(2)");
  EXPECT_EQ(obs.low, (std::vector<float>{-1.2f, -0.07f}));
  EXPECT_EQ(obs.high, (std::vector<float>{0.6f, 0.07f}));
}

TEST(MountainCar, StepsMatchPublishedEquations) {
  MountainCar env;
  Ref ref{-0.5, 0.01};
  env.set_state({ref.p, ref.v});
  std::vector<float> obs(2);
  const int actions[] = {2, 2, 0, 1, 2, 0, 0, 1, 2, 2, 2, 0};
  for (int a : actions) {
    const StepResult r = env.Step(testing::Act(a), obs);
    ref = RefStep(ref, a);
    EXPECT_NEAR(env.state().position, ref.p, 1e-12);
    EXPECT_NEAR(env.state().velocity, ref.v, 1e-12);
    EXPECT_EQ(obs[0], static_cast<float>(env.state().position));
    EXPECT_EQ(obs[1], static_cast<float>(env.state().velocity));
    EXPECT_EQ(r.reward, -1.0);
    EXPECT_FALSE(r.terminated);
  }
}

TEST(MountainCar, LeftWallStopsTheCar) {
  MountainCar env;
  env.set_state({-1.19, -0.05});
  std::vector<float> obs(2);
  env.Step(testing::Act(0), obs);
  EXPECT_EQ(env.state().position, -1.2);
  EXPECT_EQ(env.state().velocity, 0.0);
}

TEST(MountainCar, ReachesTheFlagOnTheRightStep) {
  const uint64_t seed = testing::TestSeed(9);
  MountainCar env;
  std::vector<float> obs(2);
  env.Reset(seed, obs);
  EXPECT_GE(env.state().position, -0.6);
  EXPECT_LT(env.state().position, -0.4);
  EXPECT_EQ(env.state().velocity, 0.0);
  Ref ref{env.state().position, env.state().velocity};
  // push along the velocity to pump energy
  bool terminated = false;
  int t = 0;
  while (!terminated && t < 1000) {
    ++t;
    const int a = ref.v >= 0 ? 2 : 0;
    ref = RefStep(ref, a);
    const StepResult r = env.Step(testing::Act(a), obs);
    terminated = r.terminated;
    ASSERT_EQ(r.terminated, RefTerminal(ref)) << "step " << t;
    ASSERT_EQ(r.reward, -1.0) << "step " << t;  // -1 on the terminal step too
  }
  ASSERT_TRUE(terminated);
  EXPECT_LT(t, 200);
  EXPECT_THROW(env.Step(testing::Act(1), obs), InternalError);
}

TEST(MountainCar, TruncatedAt200) {
  std::unique_ptr<Env> env = Make("MountainCar-v0");
  std::vector<float> obs(2);
  env->Reset(testing::TestSeed(4), obs);
  for (int t = 1; t <= 200; ++t) {
    const StepResult r = env->Step(testing::Act(1), obs);
    ASSERT_FALSE(r.terminated);
    ASSERT_EQ(r.truncated, t == 200) << "step " << t;
  }
}

TEST(MountainCar, RenderDrawsTheHillAndTheCar) {
  MountainCar env;
  env.set_state({-0.5, 0});
  const cv::Mat a = env.Render();
  ASSERT_EQ(a.rows, 400);
  ASSERT_EQ(a.cols, 600);
  ASSERT_EQ(a.type(), CV_8UC3);
  // the car body (black) sits 10-30 px above the curve at the car's x
  const double scale = 600 / 1.8;
  const int x = static_cast<int>(std::lround((-0.5 + 1.2) * scale));
  const double ground = std::sin(3 * -0.5) * 0.45 + 0.55;
  const int row = 399 - static_cast<int>(std::lround(ground * scale + 25));
  EXPECT_EQ(a.at<cv::Vec3b>(row, x), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(a.at<cv::Vec3b>(5, 5), cv::Vec3b(255, 255, 255));
}

}  // namespace
}  // namespace asyncrl::env
