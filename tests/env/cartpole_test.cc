#include "asyncrl/env/cartpole.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

// The published equations (Florian 2007, eqs. 23-24 without friction, as used by
// Barto, Sutton & Anderson 1983), written independently of the env's code in a
// different algebraic arrangement, with Gymnasium's constants and explicit Euler.
struct Ref {
  double x, x_dot, theta, theta_dot;
};

Ref RefStep(const Ref& s, int action) {
  const double g = 9.8, m_cart = 1.0, m_pole = 0.1, half_len = 0.5, tau = 0.02;
  const double f = action == 1 ? 10.0 : -10.0;
  const double m = m_cart + m_pole;
  const double st = std::sin(s.theta), ct = std::cos(s.theta);
  const double theta_acc = (g * st + ct * ((-f - m_pole * half_len * s.theta_dot * s.theta_dot * st) / m)) /
                           (half_len * (4.0 / 3.0 - m_pole * ct * ct / m));
  const double x_acc = (f + m_pole * half_len * (s.theta_dot * s.theta_dot * st - theta_acc * ct)) / m;
  return {s.x + tau * s.x_dot, s.x_dot + tau * x_acc, s.theta + tau * s.theta_dot, s.theta_dot + tau * theta_acc};
}

bool RefTerminal(const Ref& s) {
  const double theta_threshold = 12.0 * std::numbers::pi / 180.0;
  return std::abs(s.x) > 2.4 || std::abs(s.theta) > theta_threshold;
}

void ExpectMatches(const CartPole& env, const Ref& ref, std::span<const float> obs) {
  EXPECT_NEAR(env.state().x, ref.x, 1e-9);
  EXPECT_NEAR(env.state().x_dot, ref.x_dot, 1e-9);
  EXPECT_NEAR(env.state().theta, ref.theta, 1e-9);
  EXPECT_NEAR(env.state().theta_dot, ref.theta_dot, 1e-9);
  // the observation is the float cast of the double state
  EXPECT_EQ(obs[0], static_cast<float>(env.state().x));
  EXPECT_EQ(obs[1], static_cast<float>(env.state().x_dot));
  EXPECT_EQ(obs[2], static_cast<float>(env.state().theta));
  EXPECT_EQ(obs[3], static_cast<float>(env.state().theta_dot));
}

TEST(CartPole, SpecAndSpaces) {
  CartPole env;
  EXPECT_EQ(env.spec().id, "CartPole-v1");
  EXPECT_EQ(env.spec().max_episode_steps, 500);
  EXPECT_EQ(env.spec().reward_threshold, 475.0);
  EXPECT_TRUE(env.spec().has_reward_threshold);
  EXPECT_EQ(env.action_space().ToString(), "Discrete(2)");
  const Space& obs = env.observation_space();
  ASSERT_EQ(obs.ToString(), "Box(4)");
  EXPECT_FLOAT_EQ(obs.high[0], 4.8f);
  EXPECT_FLOAT_EQ(obs.high[2], 0.41887902f);
  EXPECT_TRUE(std::isinf(obs.high[1]) && std::isinf(obs.high[3]));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(obs.low[i], -obs.high[i]);
}

TEST(CartPole, StepsMatchPublishedEquations) {
  CartPole env;
  std::vector<float> obs(4);
  Ref ref{0.1, -0.3, 0.05, 0.4};
  env.set_state({ref.x, ref.x_dot, ref.theta, ref.theta_dot});
  const int actions[] = {1, 0, 0, 1, 1, 1, 0, 1, 0, 0, 1, 0, 1, 1, 0};
  for (int a : actions) {
    const StepResult r = env.Step(testing::Act(a), obs);
    ref = RefStep(ref, a);
    ExpectMatches(env, ref, obs);
    EXPECT_EQ(r.reward, 1.0);
    EXPECT_EQ(r.terminated, RefTerminal(ref));
    EXPECT_FALSE(r.truncated);
    ASSERT_FALSE(r.terminated) << "the sequence was chosen to stay balanced";
  }
}

TEST(CartPole, FirstStepFromRestByHand) {
  // from rest the pole equation reduces to theta_acc = -F / (M l (4/3 - m/M)); positions do
  // not move on the first Euler step because the old velocities are zero
  CartPole env;
  env.set_state({0, 0, 0, 0});
  std::vector<float> obs(4);
  env.Step(testing::Act(1), obs);
  const double m = 1.1;
  const double theta_acc = -10.0 / m / (0.5 * (4.0 / 3.0 - 0.1 / m));
  const double x_acc = 10.0 / m - 0.05 * theta_acc / m;
  EXPECT_EQ(env.state().x, 0.0);
  EXPECT_EQ(env.state().theta, 0.0);
  EXPECT_NEAR(env.state().x_dot, 0.02 * x_acc, 1e-12);
  EXPECT_NEAR(env.state().theta_dot, 0.02 * theta_acc, 1e-12);
}

TEST(CartPole, TerminatesWhenThePoleFalls) {
  // pushing right from rest tips the pole left past 12 degrees; find the step by reference
  Ref ref{0, 0, 0, 0};
  int expected = 0;
  while (!RefTerminal(ref)) {
    ref = RefStep(ref, 1);
    ++expected;
  }
  ASSERT_GT(expected, 3);
  ASSERT_LT(expected, 50);

  CartPole env;
  env.set_state({0, 0, 0, 0});
  std::vector<float> obs(4);
  for (int t = 1; t <= expected; ++t) {
    const StepResult r = env.Step(testing::Act(1), obs);
    EXPECT_EQ(r.reward, 1.0) << "step " << t;  // the terminating step is rewarded too
    EXPECT_FALSE(r.truncated);
    EXPECT_EQ(r.terminated, t == expected) << "step " << t;
  }
  EXPECT_LT(env.state().theta, -CartPole::kThetaThreshold);
  EXPECT_THROW(env.Step(testing::Act(0), obs), InternalError);
}

TEST(CartPole, TerminatesAtTheTrackEdge) {
  CartPole env;
  std::vector<float> obs(4);
  env.set_state({2.39, 1.0, 0.0, 0.0});  // x = 2.41 after one step
  EXPECT_TRUE(env.Step(testing::Act(1), obs).terminated);
  env.set_state({-2.3, -1.0, 0.0, 0.0});  // x = -2.32: still inside
  EXPECT_FALSE(env.Step(testing::Act(0), obs).terminated);
}

TEST(CartPole, ResetIsUniformWithinBounds) {
  const uint64_t seed = testing::TestSeed(7);
  CartPole env;
  std::vector<float> obs(4);
  double lo = 1, hi = -1;
  for (int i = 0; i < 500; ++i) {
    env.Reset(i == 0 ? std::optional<uint64_t>(seed) : std::nullopt, obs);
    for (float v : obs) {
      ASSERT_GE(v, -0.05f);
      ASSERT_LE(v, 0.05f);
      lo = std::min(lo, static_cast<double>(v));
      hi = std::max(hi, static_cast<double>(v));
    }
  }
  EXPECT_LT(lo, -0.049);  // the whole range is used
  EXPECT_GT(hi, 0.049);
}

TEST(CartPole, BalancedEpisodeIsTruncatedAtStep500) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    TimeLimit env(std::make_unique<CartPole>(), 500);
    std::vector<float> obs(4);
    env.Reset(seed, obs);
    double total = 0;
    for (int t = 1; t <= 500; ++t) {
      // a linear state-feedback controller that keeps the pole up and the cart near 0
      const double u = 0.1 * obs[0] + 0.5 * obs[1] + 10 * obs[2] + 2 * obs[3];
      const StepResult r = env.Step(testing::Act(u > 0 ? 1 : 0), obs);
      total += r.reward;
      ASSERT_FALSE(r.terminated) << "step " << t;
      ASSERT_EQ(r.truncated, t == 500) << "step " << t;
    }
    EXPECT_EQ(total, 500.0);
    EXPECT_THROW(env.Step(testing::Act(0), obs), InternalError);
    env.Reset(std::nullopt, obs);
    EXPECT_NO_THROW(env.Step(testing::Act(0), obs));
  }
}

TEST(CartPole, TerminatedAndTruncatedOnTheSameStep) {
  // a limit equal to the step the pole falls on: Gymnasium reports both flags
  Ref ref{0, 0, 0, 0};
  int fall = 0;
  while (!RefTerminal(ref)) {
    ref = RefStep(ref, 1);
    ++fall;
  }
  for (int limit : {fall, fall + 1}) {
    auto inner = std::make_unique<CartPole>();
    CartPole* cartpole = inner.get();
    TimeLimit env(std::move(inner), limit);
    std::vector<float> obs(4);
    env.Reset(0, obs);
    cartpole->set_state({0, 0, 0, 0});
    StepResult r;
    for (int t = 1; t <= fall; ++t) r = env.Step(testing::Act(1), obs);
    EXPECT_TRUE(r.terminated);
    EXPECT_EQ(r.truncated, limit == fall);
  }
}

TEST(CartPole, BadActionAndBufferAreReported) {
  CartPole env;
  std::vector<float> obs(4);
  env.Reset(1, obs);
  try {
    env.Step(testing::Act(2), obs);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("action 2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("Discrete(2)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("CartPole-v1"), std::string::npos) << msg;
  }
  EXPECT_THROW(env.Step(testing::Act(-1), obs), InputError);
  std::vector<float> small(3);
  EXPECT_THROW(env.Step(testing::Act(0), small), InternalError);
  EXPECT_NO_THROW(env.Step(testing::Act(0), obs));  // nothing changed by the failed calls
}

TEST(CartPole, StepBeforeResetThrows) {
  CartPole env;
  std::vector<float> obs(4);
  EXPECT_THROW(env.Step(testing::Act(0), obs), InternalError);
}

TEST(CartPole, RenderDrawsCartAndPole) {
  CartPole env;
  env.set_state({0, 0, 0, 0});
  const cv::Mat img = env.Render();
  ASSERT_EQ(img.rows, 400);
  ASSERT_EQ(img.cols, 600);
  ASSERT_EQ(img.type(), CV_8UC3);
  // cart body is black at the centre, 100 px above the bottom, and the background is white
  EXPECT_EQ(img.at<cv::Vec3b>(399 - 100, 300), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(10, 10), cv::Vec3b(255, 255, 255));
  // the upright pole (RGB 202,152,101) stands above the cart
  EXPECT_EQ(img.at<cv::Vec3b>(399 - 200, 300), cv::Vec3b(202, 152, 101));
  // leaning right moves the top of the pole right
  env.set_state({0, 0, 0.2, 0});
  const cv::Mat lean = env.Render();
  EXPECT_EQ(lean.at<cv::Vec3b>(399 - 200, 300), cv::Vec3b(255, 255, 255));
  const int top_x = 300 + static_cast<int>(std::lround(std::sin(0.2) * 100));
  const int top_y = 399 - static_cast<int>(std::lround(107.5 + std::cos(0.2) * 100));
  EXPECT_EQ(lean.at<cv::Vec3b>(top_y, top_x), cv::Vec3b(202, 152, 101));
}

}  // namespace
}  // namespace asyncrl::env
