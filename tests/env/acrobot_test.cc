#include "asyncrl/env/acrobot.h"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <numbers>

#include "asyncrl/env/registry.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

constexpr double kPi = std::numbers::pi;

// The acrobot of Sutton & Barto (1998), "book" variant, written out from the published
// equations independently of the env: augmented state (th1, th2, dth1, dth2, torque)
// with d(torque)/dt = 0, one classical RK4 step of 0.2 s, then angles wrapped into
// [-pi, pi] and velocities clipped to 4 pi and 9 pi.
using Aug = std::array<double, 5>;

Aug Deriv(const Aug& s) {
  const double m1 = 1, m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 0.5, inertia1 = 1, inertia2 = 1, g = 9.8;
  const double th1 = s[0], th2 = s[1], w1 = s[2], w2 = s[3], tau = s[4];
  const double d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * std::cos(th2)) + inertia1 + inertia2;
  const double d2 = m2 * (lc2 * lc2 + l1 * lc2 * std::cos(th2)) + inertia2;
  const double phi2 = m2 * lc2 * g * std::cos(th1 + th2 - kPi / 2);
  const double phi1 = -m2 * l1 * lc2 * w2 * w2 * std::sin(th2) - 2 * m2 * l1 * lc2 * w2 * w1 * std::sin(th2) +
                      (m1 * lc1 + m2 * l1) * g * std::cos(th1 - kPi / 2) + phi2;
  const double acc2 = (tau + d2 / d1 * phi1 - m2 * l1 * lc2 * w1 * w1 * std::sin(th2) - phi2) /
                      (m2 * lc2 * lc2 + inertia2 - d2 * d2 / d1);
  const double acc1 = -(d2 * acc2 + phi1) / d1;
  return {w1, w2, acc1, acc2, 0.0};
}

Aug Axpy(const Aug& y, double h, const Aug& k) {
  Aug out;
  for (int i = 0; i < 5; ++i) out[i] = y[i] + h * k[i];
  return out;
}

struct RefResult {
  std::array<double, 4> s;
  bool wrapped = false;
  bool clipped = false;
};

RefResult RefStep(const std::array<double, 4>& s, int action) {
  const double h = 0.2;
  const Aug y = {s[0], s[1], s[2], s[3], static_cast<double>(action - 1)};
  const Aug k1 = Deriv(y);
  const Aug k2 = Deriv(Axpy(y, h / 2, k1));
  const Aug k3 = Deriv(Axpy(y, h / 2, k2));
  const Aug k4 = Deriv(Axpy(y, h, k3));
  RefResult r;
  for (int i = 0; i < 4; ++i) r.s[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  for (int i = 0; i < 2; ++i) {
    if (std::abs(r.s[i]) > kPi) {
      r.s[i] = std::remainder(r.s[i], 2 * kPi);
      r.wrapped = true;
    }
  }
  const double limits[2] = {4 * kPi, 9 * kPi};
  for (int i = 0; i < 2; ++i) {
    if (std::abs(r.s[2 + i]) > limits[i]) {
      r.s[2 + i] = std::copysign(limits[i], r.s[2 + i]);
      r.clipped = true;
    }
  }
  return r;
}

bool RefTerminal(const std::array<double, 4>& s) { return -std::cos(s[0]) - std::cos(s[0] + s[1]) > 1.0; }

std::array<double, 4> StateOf(const Acrobot& env) {
  const Acrobot::State& s = env.state();
  return {s.theta1, s.theta2, s.dtheta1, s.dtheta2};
}

void ExpectObsOf(const std::array<double, 4>& s, std::span<const float> obs) {
  const double expected[6] = {std::cos(s[0]), std::sin(s[0]), std::cos(s[1]), std::sin(s[1]), s[2], s[3]};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(obs[i], expected[i], 1e-6 * std::max(1.0, std::abs(expected[i]))) << i;
}

TEST(Acrobot, SpecAndSpaces) {
  Acrobot env;
  EXPECT_EQ(env.spec().id, "Acrobot-v1");
  EXPECT_EQ(env.spec().max_episode_steps, 500);
  EXPECT_EQ(env.spec().reward_threshold, -100.0);
  EXPECT_EQ(env.action_space().ToString(), "Discrete(3)");
  const Space& obs = env.observation_space();
  ASSERT_EQ(obs.ToString(), "Box(6)");
  const float high[6] = {1, 1, 1, 1, static_cast<float>(4 * kPi), static_cast<float>(9 * kPi)};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(obs.high[i], high[i]);
    EXPECT_EQ(obs.low[i], -high[i]);
  }
}

// Runs the env and the reference side by side from `start` under `actions`; returns
// whether any step wrapped an angle and whether any clipped a velocity.
std::pair<bool, bool> CompareWithReference(const std::array<double, 4>& start, const std::vector<int>& actions) {
  Acrobot env;
  env.set_state({start[0], start[1], start[2], start[3]});
  std::array<double, 4> ref = start;
  std::vector<float> obs(6);
  bool wrapped = false, clipped = false;
  for (std::size_t t = 0; t < actions.size(); ++t) {
    SCOPED_TRACE(::testing::Message() << "step " << t + 1);
    const StepResult r = env.Step(testing::Act(actions[t]), obs);
    const RefResult next = RefStep(ref, actions[t]);
    ref = next.s;
    wrapped |= next.wrapped;
    clipped |= next.clipped;
    const std::array<double, 4> got = StateOf(env);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i], ref[i], 1e-6) << "component " << i;
    ExpectObsOf(got, obs);
    const bool terminal = RefTerminal(ref);
    EXPECT_EQ(r.terminated, terminal);
    EXPECT_EQ(r.reward, terminal ? 0.0 : -1.0);
    EXPECT_FALSE(r.truncated);
    if (terminal) break;
  }
  return {wrapped, clipped};
}

TEST(Acrobot, StepsMatchPublishedEquations) {
  const std::vector<int> actions = {0, 2, 2, 1, 0, 0, 2, 1, 1, 2, 0, 2, 2, 2, 0, 1, 0, 2, 1, 0};
  CompareWithReference({0.3, -0.2, 0.5, -1.0}, actions);
}

TEST(Acrobot, WrapsAnglesAndClipsVelocities) {
  // spinning fast: angles leave [-pi, pi] within a step and the velocity limits bind
  const std::vector<int> actions = {0, 2, 0, 2, 0, 2, 0, 2, 0, 2};
  const auto [wrapped, clipped] = CompareWithReference({0.0, 0.0, 4 * kPi, 9 * kPi}, actions);
  EXPECT_TRUE(wrapped);
  EXPECT_TRUE(clipped);
}

TEST(Acrobot, ResetIsFloatRoundedUniform) {
  const uint64_t seed = testing::TestSeed(11);
  Acrobot env;
  std::vector<float> obs(6);
  env.Reset(seed, obs);
  for (double v : StateOf(env)) {
    EXPECT_LE(std::abs(v), 0.1);
    // stored as float32, like Gymnasium: a normal float's double has 29 zero low mantissa
    // bits (checked on the bits, not by a cast round trip the compiler could fold)
    EXPECT_EQ(std::bit_cast<uint64_t>(v) & ((uint64_t{1} << 29) - 1), 0u) << v;
  }
}

TEST(Acrobot, SwingsUpAndTerminatesOnTheRightStep) {
  const uint64_t seed = testing::TestSeed(5);
  Acrobot env;
  std::vector<float> obs(6);
  env.Reset(seed, obs);
  std::array<double, 4> ref = StateOf(env);
  // pumping energy: torque in the direction the second link swings
  int t = 0;
  bool terminated = false;
  while (!terminated && t < 500) {
    ++t;
    const int a = ref[3] > 0 ? 2 : 0;
    ref = RefStep(ref, a).s;
    const StepResult r = env.Step(testing::Act(a), obs);
    terminated = r.terminated;
    ASSERT_EQ(r.terminated, RefTerminal(ref)) << "step " << t;
    ASSERT_EQ(r.reward, r.terminated ? 0.0 : -1.0) << "step " << t;
  }
  ASSERT_TRUE(terminated) << "the pumping controller reaches the goal within 500 steps";
  // the free end is above the goal line: -cos th1 - cos(th1 + th2) from the observation
  const double height = -obs[0] - (obs[0] * obs[2] - obs[1] * obs[3]);
  EXPECT_GT(height, 1.0 - 1e-5);
  EXPECT_THROW(env.Step(testing::Act(1), obs), InternalError);
}

TEST(Acrobot, TruncatedAt500WhenHanging) {
  std::unique_ptr<Env> env = Make("Acrobot-v1");
  std::vector<float> obs(6);
  const uint64_t seed = testing::TestSeed(3);
  env->Reset(seed, obs);
  double total = 0;
  for (int t = 1; t <= 500; ++t) {
    const StepResult r = env->Step(testing::Act(1), obs);  // no torque: it only sways
    total += r.reward;
    ASSERT_FALSE(r.terminated) << "step " << t;
    ASSERT_EQ(r.truncated, t == 500) << "step " << t;
  }
  EXPECT_EQ(total, -500.0);
  EXPECT_THROW(env->Step(testing::Act(1), obs), InternalError);
}

TEST(Acrobot, RestoreRejectsOutOfRangePhysics) {
  Acrobot env;
  std::vector<float> obs(6);
  env.Reset(1, obs);
  std::vector<uint8_t> bytes = env.SaveState();
  // the payload starts with th1 (f64) right after the header; make it 10 rad
  const std::size_t payload = bytes.size() - (4 * 8 + 4 * 8 + 1);
  ByteWriter w;
  w.WriteF64(10.0);
  std::copy(w.bytes().begin(), w.bytes().end(), bytes.begin() + static_cast<std::ptrdiff_t>(payload));
  EXPECT_THROW(env.RestoreState(bytes), InputError);
  EXPECT_THROW(env.set_state({10.0, 0, 0, 0}), InternalError);
}

TEST(Acrobot, RenderShowsLinksHangingAndRaised) {
  Acrobot env;
  env.set_state({0, 0, 0, 0});
  const cv::Mat down = env.Render();
  ASSERT_EQ(down.rows, 400);
  ASSERT_EQ(down.cols, 600);
  ASSERT_EQ(down.type(), CV_8UC3);
  const double scale = 400 / 4.4;
  // link colour (0, 204, 204) half a link below the pivot; nothing half a link above
  EXPECT_EQ(down.at<cv::Vec3b>(199 + static_cast<int>(std::lround(0.5 * scale)), 300), cv::Vec3b(0, 204, 204));
  EXPECT_EQ(down.at<cv::Vec3b>(199 - static_cast<int>(std::lround(0.5 * scale)), 300), cv::Vec3b(255, 255, 255));
  env.set_state({kPi, 0, 0, 0});
  const cv::Mat up = env.Render();
  EXPECT_EQ(up.at<cv::Vec3b>(199 - static_cast<int>(std::lround(0.5 * scale)), 300), cv::Vec3b(0, 204, 204));
}

}  // namespace
}  // namespace asyncrl::env
