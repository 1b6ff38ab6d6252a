// env.rescale_obs (RescaleObservation): x' = 2 (x - low) / (high - low) - 1 on the elements
// with finite declared bounds, checked against the published bounds of MountainCar-v0
// (position [-1.2, 0.6], velocity [-0.07, 0.07]) and CartPole-v1 (x +-4.8, angle +-0.418 rad
// (24 degrees), the two velocities unbounded), stepping a plain env of the same seed beside it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/env/rescale_obs.h"

namespace asyncrl::env {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(RescaleObservation, MountainCarPositionAndVelocityMapOntoMinusOneToOne) {
  RescaleObservation env(Make("MountainCar-v0"));
  const auto plain = Make("MountainCar-v0");
  EXPECT_EQ(env.observation_space().low, (std::vector<float>{-1.0f, -1.0f}));
  EXPECT_EQ(env.observation_space().high, (std::vector<float>{1.0f, 1.0f}));
  std::vector<float> x(2), y(2);
  env.Reset(7, x);
  plain->Reset(7, y);
  EXPECT_EQ(y[1], 0.0f);  // the car starts at rest: the middle of the velocity's bounds, exactly 0
  EXPECT_EQ(x[1], 0.0f);
  double max_velocity = 0.0;
  for (int t = 0; t < 200; ++t) {
    SCOPED_TRACE(t);
    EXPECT_NEAR(x[0], (y[0] + 1.2) / 0.9 - 1.0, 1e-6);
    EXPECT_NEAR(x[1], y[1] / 0.07, 1e-5);
    EXPECT_TRUE(env.observation_space().Contains(x));
    max_velocity = std::max(max_velocity, std::abs(static_cast<double>(x[1])));
    Action a;
    a.index = (t / 20) % 2 == 0 ? 0 : 2;  // push left, then right: a swing
    const StepResult r = env.Step(a, x);
    const StepResult s = plain->Step(a, y);
    EXPECT_EQ(r.reward, s.reward);
    EXPECT_EQ(r.terminated, s.terminated);
    EXPECT_EQ(r.truncated, s.truncated);
    if (r.done()) break;
  }
  // the raw velocity stays below 0.07: rescaled, the swing reaches a sizeable fraction of 1
  EXPECT_GT(max_velocity, 0.1);
}

TEST(RescaleObservation, UnboundedElementsPassUnchanged) {
  RescaleObservation env(Make("CartPole-v1"));
  const auto plain = Make("CartPole-v1");
  const Space& s = env.observation_space();
  EXPECT_EQ(s.low[0], -1.0f);
  EXPECT_EQ(s.high[2], 1.0f);
  EXPECT_EQ(s.low[1], -kInf);
  EXPECT_EQ(s.high[3], kInf);
  std::vector<float> x(4), y(4);
  env.Reset(3, x);
  plain->Reset(3, y);
  for (int t = 0; t < 20; ++t) {
    const double theta_max = 2.0 * 12.0 * 2.0 * M_PI / 360.0;  // 0.418879 rad, CartPole's bound
    EXPECT_NEAR(x[0], y[0] / 4.8, 1e-6);
    EXPECT_EQ(x[1], y[1]);
    EXPECT_NEAR(x[2], y[2] / theta_max, 1e-5);
    EXPECT_EQ(x[3], y[3]);
    Action a;
    a.index = t % 2;
    if (env.Step(a, x).done() | plain->Step(a, y).done()) break;
  }
}

// Stateless: the inner env's bytes as they are, so a wrapped env's state continues in a
// plain one (and a checkpoint of a run without the option restores into one with it).
TEST(RescaleObservation, SavedStateContinuesInAPlainEnv) {
  RescaleObservation env(Make("MountainCar-v0"));
  std::vector<float> x(2), y(2);
  env.Reset(11, x);
  Action a;
  a.index = 2;
  for (int t = 0; t < 30; ++t) env.Step(a, x);
  const auto plain = Make("MountainCar-v0");
  plain->RestoreState(env.SaveState());
  for (int t = 0; t < 30; ++t) {
    env.Step(a, x);
    plain->Step(a, y);
    EXPECT_NEAR(x[1], y[1] / 0.07, 1e-5);
  }
}

}  // namespace
}  // namespace asyncrl::env
