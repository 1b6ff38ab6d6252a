#include "asyncrl/env/lunar_lander.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "asyncrl/env/registry.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

using testing::Act;
using testing::TestSeed;

constexpr double kW = 20.0;
constexpr double kH = 400.0 / 30.0;
constexpr double kHelipadY = kH / 4;

LunarLander MakeLander(bool continuous) { return LunarLander(LunarLanderOptions{.continuous = continuous}); }

// Gymnasium's heuristic(env, s) (lunar_lander.py), from the observation alone.
struct HeuristicAction {
  int index = 0;
  std::array<float, 2> values{};
};

HeuristicAction Heuristic(std::span<const float> obs, bool continuous) {
  const double s[8] = {obs[0], obs[1], obs[2], obs[3], obs[4], obs[5], obs[6], obs[7]};
  const double angle_targ = std::clamp(s[0] * 0.5 + s[2] * 1.0, -0.4, 0.4);  // point towards the centre
  const double hover_targ = 0.55 * std::abs(s[0]);                           // lower when closer
  double angle_todo = (angle_targ - s[4]) * 0.5 - s[5] * 1.0;
  double hover_todo = (hover_targ - s[1]) * 0.5 - s[3] * 0.5;
  if (s[6] != 0.0 || s[7] != 0.0) {  // legs down: only damp the fall
    angle_todo = 0;
    hover_todo = -s[3] * 0.5;
  }
  HeuristicAction a;
  if (continuous) {
    a.values = {static_cast<float>(std::clamp(hover_todo * 20 - 1, -1.0, 1.0)),
                static_cast<float>(std::clamp(-angle_todo * 20, -1.0, 1.0))};
  } else if (hover_todo > std::abs(angle_todo) && hover_todo > 0.05) {
    a.index = 2;
  } else if (angle_todo < -0.05) {
    a.index = 3;
  } else if (angle_todo > 0.05) {
    a.index = 1;
  }
  return a;
}

Action ToAction(const HeuristicAction& h, bool continuous) {
  Action a;
  a.index = h.index;
  if (continuous) a.values = h.values;
  return a;
}

Action Values(const std::array<float, 2>& v) {
  Action a;
  a.values = v;
  return a;
}

// The published observation (Gymnasium's step()), from the body state in double.
std::array<double, 8> RefObservation(const LunarLander& env) {
  const LunarLander::BodyState b = env.lander_state();
  return {(b.x - kW / 2) / (kW / 2),
          (b.y - (kHelipadY + 18.0 / 30.0)) / (kH / 2),
          b.vx * (kW / 2) / 50.0,
          b.vy * (kH / 2) / 50.0,
          b.angle,
          20.0 * b.angular_velocity / 50.0,
          env.leg_contact(0) ? 1.0 : 0.0,
          env.leg_contact(1) ? 1.0 : 0.0};
}

double RefShaping(const std::array<double, 8>& s) {
  return -100 * std::hypot(s[0], s[1]) - 100 * std::hypot(s[2], s[3]) - 100 * std::abs(s[4]) + 10 * s[6] + 10 * s[7];
}

// Fuel use of an action by the published rules: (main, side) power.
std::pair<double, double> RefPower(const Action& a, bool continuous) {
  if (!continuous) return {a.index == 2 ? 1.0 : 0.0, (a.index == 1 || a.index == 3) ? 1.0 : 0.0};
  const double a0 = std::clamp<double>(a.values[0], -1, 1), a1 = std::clamp<double>(a.values[1], -1, 1);
  const double main = a0 > 0 ? (std::clamp(a0, 0.0, 1.0) + 1.0) * 0.5 : 0.0;
  const double side = std::abs(a1) > 0.5 ? std::clamp(std::abs(a1), 0.5, 1.0) : 0.0;
  return {main, side};
}

TEST(LunarLander, SpecsAndSpaces) {
  const LunarLander discrete = MakeLander(false), continuous = MakeLander(true);
  EXPECT_EQ(discrete.spec().id, "LunarLander-v3");
  EXPECT_EQ(continuous.spec().id, "LunarLanderContinuous-v3");
  for (const LunarLander* env : {&discrete, &continuous}) {
    EXPECT_EQ(env->spec().max_episode_steps, 1000);
    EXPECT_EQ(env->spec().reward_threshold, 200.0);
    EXPECT_TRUE(env->spec().has_reward_threshold);
    const Space& obs = env->observation_space();
    ASSERT_EQ(obs.ToString(), "Box(8)");
    const float two_pi = static_cast<float>(2 * std::numbers::pi);
    EXPECT_EQ(obs.low, (std::vector<float>{-2.5f, -2.5f, -10, -10, -two_pi, -10, 0, 0}));
    EXPECT_EQ(obs.high, (std::vector<float>{2.5f, 2.5f, 10, 10, two_pi, 10, 1, 1}));
  }
  EXPECT_EQ(discrete.action_space().ToString(), "Discrete(4)");
  const Space& box = continuous.action_space();
  ASSERT_EQ(box.ToString(), "Box(2)");
  EXPECT_EQ(box.low, (std::vector<float>{-1, -1}));
  EXPECT_EQ(box.high, (std::vector<float>{1, 1}));
  EXPECT_FALSE(discrete.options().enable_wind);
  EXPECT_EQ(discrete.options().gravity, -10.0);
  EXPECT_EQ(discrete.options().wind_power, 15.0);
  EXPECT_EQ(discrete.options().turbulence_power, 1.5);
}

TEST(LunarLander, OptionsAreChecked) {
  for (double g : {-12.0, 0.0, 1.0, std::nan("")}) {
    EXPECT_THROW(LunarLander(LunarLanderOptions{.gravity = g}), InputError) << g;
  }
  EXPECT_NO_THROW(LunarLander(LunarLanderOptions{.gravity = -11.99}));
  EXPECT_THROW(LunarLander(LunarLanderOptions{.wind_power = INFINITY}), InputError);
  EXPECT_THROW(LunarLander(LunarLanderOptions{.turbulence_power = std::nan("")}), InputError);
}

TEST(LunarLander, ResetBuildsTheReferenceScene) {
  LunarLander env = MakeLander(false);
  std::vector<float> obs(8);
  env.Reset(TestSeed(3), obs);
  EXPECT_EQ(env.episode_steps(), 0);
  EXPECT_FALSE(env.game_over());
  EXPECT_FALSE(env.leg_contact(0));
  EXPECT_FALSE(env.leg_contact(1));
  // the pad: chunks 4..6 at 0.33 * 3 * helipad_y (0.99 of the height the observation uses)
  const std::span<const double> y = env.terrain_heights();
  ASSERT_EQ(y.size(), 11u);
  for (int i = 4; i <= 6; ++i) EXPECT_NEAR(y[i], 0.99 * kHelipadY, 1e-12) << i;
  for (double h : y) {
    EXPECT_GE(h, 0.0);
    EXPECT_LE(h, 0.99 * kH / 2);
  }
  // after the reset's one physics step of 0.02 s the lander is still at the top centre,
  // pushed by at most 1000 N per axis for one step
  const LunarLander::BodyState b = env.lander_state();
  EXPECT_NEAR(b.x, kW / 2, 0.2);
  EXPECT_NEAR(b.y, kH, 0.2);
  EXPECT_LT(std::abs(b.vx), 1000 * 0.02 / 4.0);
  EXPECT_TRUE(b.awake);
  EXPECT_TRUE(env.observation_space().Contains(obs));
  // the reset step's reward is dropped but its shaping is kept
  EXPECT_DOUBLE_EQ(env.prev_shaping(), RefShaping(RefObservation(env)));
}

TEST(LunarLander, ObservationAndRewardFollowThePublishedEquations) {
  for (bool continuous : {false, true}) {
    SCOPED_TRACE(continuous ? "continuous" : "discrete");
    LunarLander env = MakeLander(continuous);
    const uint64_t seed = TestSeed(11);
    std::vector<float> obs(8), values;
    env.Reset(seed, obs);
    Rng rng(seed);
    double prev = env.prev_shaping();
    int checked = 0, contacts = 0, fuel_main = 0, fuel_side = 0;
    for (int t = 0; t < 4000; ++t) {
      // random play, with heuristic stretches so that legs touch down too
      const HeuristicAction h = Heuristic(obs, continuous);
      const Action act =
          (t / 50) % 2 == 0 ? testing::RandomAction(env.action_space(), rng, values) : ToAction(h, continuous);
      const StepResult r = env.Step(act, obs);

      const std::array<double, 8> s = RefObservation(env);
      for (int i = 0; i < 8; ++i) ASSERT_EQ(obs[i], static_cast<float>(s[i])) << "element " << i << " step " << t;
      const double shaping = RefShaping(s);
      EXPECT_NEAR(env.prev_shaping(), shaping, 1e-9);
      const auto [m_power, s_power] = RefPower(act, continuous);
      fuel_main += m_power > 0;
      fuel_side += s_power > 0;
      contacts += s[6] + s[7] > 0;
      if (!r.terminated) {
        ASSERT_NEAR(r.reward, shaping - prev - 0.30 * m_power - 0.03 * s_power, 1e-9) << "step " << t;
        ++checked;
      }
      prev = shaping;
      if (r.done()) {
        env.Reset(std::nullopt, obs);
        prev = env.prev_shaping();
      }
    }
    EXPECT_GT(checked, 3000);
    EXPECT_GT(contacts, 20);
    EXPECT_GT(fuel_main, 500);
    EXPECT_GT(fuel_side, 500);
  }
}

TEST(LunarLander, TerminationReasonsAndRewards) {
  for (bool continuous : {false, true}) {
    SCOPED_TRACE(continuous ? "continuous" : "discrete");
    LunarLander env = MakeLander(continuous);
    const uint64_t seed = TestSeed(5);
    std::vector<float> obs(8), values;
    int crashes = 0, outside = 0, rests = 0;
    Rng rng(seed);
    env.Reset(seed, obs);
    // random play crashes or leaves the screen; the heuristic comes to rest on the pad
    for (int episode = 0; episode < 80; ++episode) {
      const bool heuristic = episode % 2 == 1;
      for (StepResult r; !r.done();) {
        HeuristicAction h = Heuristic(obs, continuous);
        const Action a = heuristic ? ToAction(h, continuous) : testing::RandomAction(env.action_space(), rng, values);
        r = env.Step(a, obs);
        ASSERT_FALSE(r.truncated) << "the env itself never truncates";
        const LunarLander::BodyState b = env.lander_state();
        const bool crash = env.game_over(), out = std::abs(RefObservation(env)[0]) >= 1.0, rest = !b.awake;
        ASSERT_EQ(r.terminated, crash || out || rest);
        if (rest) {
          EXPECT_EQ(r.reward, 100.0);  // checked last in Gymnasium: overrides a crash flag
          ++rests;
        } else if (crash || out) {
          EXPECT_EQ(r.reward, -100.0);
          crashes += crash;
          outside += !crash;
        }
        ASSERT_LT(env.episode_steps(), 5000) << "an episode that never ends";
      }
      EXPECT_THROW(env.Step(Act(0), obs), InternalError);
      env.Reset(std::nullopt, obs);
    }
    EXPECT_GT(crashes, 0);
    EXPECT_GT(outside, 0);
    EXPECT_GT(rests, 0);
  }
}

TEST(LunarLander, TruncatedOnlyAtTheTimeLimit) {
  std::unique_ptr<Env> env = Make("LunarLander-v3");
  EXPECT_EQ(dynamic_cast<const TimeLimit&>(*env).max_episode_steps(), 1000);
  // hovering with the main engine on and off outlasts a short limit
  std::unique_ptr<Env> short_env = Make("LunarLander-v3", 30);
  std::vector<float> obs(8);
  short_env->Reset(TestSeed(2), obs);
  for (int t = 1; t <= 30; ++t) {
    const StepResult r = short_env->Step(Act(t % 3 == 0 ? 0 : 2), obs);
    ASSERT_FALSE(r.terminated) << "step " << t;
    ASSERT_EQ(r.truncated, t == 30) << "step " << t;
  }
}

// Branching from one saved state, the engines push the way the published impulses do:
// the main engine up (for an upright lander), the left engine (1) towards -x with a
// counter-clockwise turn, the right engine (3) towards +x with a clockwise turn.
TEST(LunarLander, EnginesPushAsPublished) {
  LunarLander env = MakeLander(false);
  std::vector<float> obs(8);
  env.Reset(TestSeed(21), obs);
  for (int t = 0; t < 5; ++t) env.Step(Act(0), obs);
  const std::vector<uint8_t> saved = env.SaveState();
  auto after = [&](int action) {
    env.RestoreState(saved);
    env.Step(Act(action), obs);
    return env.lander_state();
  };
  const LunarLander::BodyState none = after(0), main = after(2), left = after(1), right = after(3);
  ASSERT_LT(std::abs(none.angle), 0.2);
  // main: impulse 13 * (4/30 + dispersion) N s against about 5 kg
  EXPECT_GT(main.vy - none.vy, 0.2);
  EXPECT_LT(main.vy - none.vy, 0.6);
  EXPECT_LT(left.vx, none.vx);
  EXPECT_GT(left.angular_velocity, none.angular_velocity);
  EXPECT_GT(right.vx, none.vx);
  EXPECT_LT(right.angular_velocity, none.angular_velocity);
  // the side engines mirror each other in x up to dispersion: lever 12/30 +- 3/30 m
  const double ratio = (none.vx - left.vx) / (right.vx - none.vx);
  EXPECT_GT(ratio, 0.3 / 0.5);
  EXPECT_LT(ratio, 0.5 / 0.3);
}

TEST(LunarLander, ContinuousActionsAreClippedAndThresholded) {
  const uint64_t seed = TestSeed(4);
  auto run = [&](std::array<float, 2> v) {
    LunarLander env = MakeLander(true);
    std::vector<float> obs(8);
    env.Reset(seed, obs);
    std::vector<float> trace;
    for (int t = 0; t < 20; ++t) {
      const StepResult r = env.Step(Values(v), obs);
      trace.insert(trace.end(), obs.begin(), obs.end());
      trace.push_back(static_cast<float>(r.reward));
    }
    return trace;
  };
  EXPECT_EQ(run({5.0f, -7.0f}), run({1.0f, -1.0f}));
  EXPECT_EQ(run({1e30f, 0.75f}), run({1.0f, 0.75f}));
  // main off at <= 0, side off at |a1| <= 0.5: all of these are noops
  const std::vector<float> noop = run({-1.0f, 0.0f});
  EXPECT_EQ(run({0.0f, 0.5f}), noop);
  EXPECT_EQ(run({-0.3f, -0.5f}), noop);
  EXPECT_NE(run({0.01f, 0.0f}), noop);
  EXPECT_NE(run({-1.0f, 0.51f}), noop);

  LunarLander env = MakeLander(true);
  std::vector<float> obs(8);
  env.Reset(seed, obs);
  const std::array<float, 2> nan = {std::nanf(""), 0.0f}, inf = {0.0f, -INFINITY};
  const std::array<float, 3> three = {0, 0, 0};
  Action too_many;
  too_many.values = three;
  for (const Action& bad : {Values(nan), Values(inf), too_many, Action{}}) {
    try {
      env.Step(bad, obs);
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("Box(2)"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(env.episode_steps(), 0) << "rejected actions are not logged";
  EXPECT_NO_THROW(env.Step(Values({0.5f, 0.5f}), obs));
}

TEST(LunarLander, HeuristicEpisodeIsDeterministicAndSeedsDiffer) {
  auto episode = [](uint64_t seed) {
    LunarLander env = MakeLander(false);
    std::vector<float> obs(8);
    env.Reset(seed, obs);
    std::vector<float> trace(obs);
    for (StepResult r; !r.done();) {
      r = env.Step(ToAction(Heuristic(obs, false), false), obs);
      trace.insert(trace.end(), obs.begin(), obs.end());
      trace.push_back(static_cast<float>(r.reward));
    }
    return trace;
  };
  const uint64_t seed = TestSeed(17);
  const std::vector<float> a = episode(seed);
  EXPECT_EQ(a, episode(seed));
  EXPECT_NE(a, episode(seed + 1));
  EXPECT_GT(a.size(), 9u * 50);
  // different seeds give different terrain as well as different pushes
  LunarLander e1 = MakeLander(false), e2 = MakeLander(false);
  std::vector<float> obs(8);
  e1.Reset(seed, obs);
  e2.Reset(seed + 1, obs);
  EXPECT_NE(e1.terrain_heights()[0], e2.terrain_heights()[0]);
}

TEST(LunarLander, SaveRestoreReplaysTheEpisode) {
  for (bool continuous : {false, true}) {
    SCOPED_TRACE(continuous ? "continuous" : "discrete");
    const uint64_t seed = TestSeed(8);
    LunarLander env = MakeLander(continuous);
    std::vector<float> obs(8);
    // before the first Reset: the state restores to an env that continues identically
    {
      LunarLander fresh = MakeLander(continuous), other = MakeLander(continuous);
      other.RestoreState(fresh.SaveState());
      std::vector<float> o1(8), o2(8);
      fresh.Reset(std::nullopt, o1);
      other.Reset(std::nullopt, o2);
      EXPECT_EQ(o1, o2);
    }
    env.Reset(seed, obs);
    for (int t = 0; t < 120; ++t) env.Step(ToAction(Heuristic(obs, continuous), continuous), obs);
    const std::vector<uint8_t> saved = env.SaveState();
    const std::vector<float> saved_obs = obs;

    LunarLander copy = MakeLander(continuous);
    copy.RestoreState(saved);
    EXPECT_EQ(copy.episode_steps(), 120);
    EXPECT_EQ(copy.SaveState(), saved);
    const LunarLander::BodyState a = env.lander_state(), b = copy.lander_state();
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.vy, b.vy);
    EXPECT_EQ(a.angular_velocity, b.angular_velocity);
    EXPECT_EQ(cv::norm(env.Render(), copy.Render(), cv::NORM_L1), 0.0);
    std::vector<float> o2 = saved_obs;
    for (StepResult r1, r2; !r1.done();) {
      r1 = env.Step(ToAction(Heuristic(obs, continuous), continuous), obs);
      r2 = copy.Step(ToAction(Heuristic(o2, continuous), continuous), o2);
      ASSERT_EQ(obs, o2);
      ASSERT_EQ(r1.reward, r2.reward);
      ASSERT_EQ(r1.terminated, r2.terminated);
    }
    // a finished episode restores as finished
    copy.RestoreState(env.SaveState());
    EXPECT_THROW(copy.Step(Act(0), obs), InternalError);

    // bytes that do not replay to their own observation are rejected, leaving the env as it was
    const std::vector<uint8_t> before = copy.SaveState();
    std::vector<uint8_t> bad = saved;
    bad[bad.size() - 1] ^= 0x01;  // a bit of the saved observation
    EXPECT_THROW(copy.RestoreState(bad), InputError);
    bad = saved;
    constexpr std::size_t kAfterActions = 32 + 1 + 8 * 4;             // current RNG, needs_reset, observation
    bad[bad.size() - kAfterActions - 1] ^= continuous ? 0x40 : 0x01;  // the last logged action
    EXPECT_THROW(copy.RestoreState(bad), InputError);
    EXPECT_EQ(copy.SaveState(), before);

    // a state of other options is rejected
    LunarLander windy(LunarLanderOptions{.continuous = continuous, .enable_wind = true});
    EXPECT_THROW(windy.RestoreState(saved), InputError);
  }
}

TEST(LunarLander, WindIsOffByDefaultAndPushesWhenOn) {
  const uint64_t seed = TestSeed(6);
  LunarLander calm = MakeLander(false);
  LunarLander windy(LunarLanderOptions{.enable_wind = true});
  std::vector<float> o1(8), o2(8);
  calm.Reset(seed, o1);
  windy.Reset(seed, o2);
  // the terrain is drawn before the wind indices, the push before them too
  EXPECT_EQ(std::vector<double>(calm.terrain_heights().begin(), calm.terrain_heights().end()),
            std::vector<double>(windy.terrain_heights().begin(), windy.terrain_heights().end()));
  for (int t = 0; t < 30; ++t) {
    calm.Step(Act(0), o1);
    windy.Step(Act(0), o2);
  }
  EXPECT_NE(calm.lander_state().vx, windy.lander_state().vx);
  EXPECT_NE(calm.lander_state().angular_velocity, windy.lander_state().angular_velocity);
  // and a windy episode is deterministic and restorable
  LunarLander twin(LunarLanderOptions{.enable_wind = true});
  twin.RestoreState(windy.SaveState());
  EXPECT_EQ(twin.SaveState(), windy.SaveState());
}

TEST(LunarLander, RenderShowsSkyGroundFlagsAndLander) {
  LunarLander env = MakeLander(false);
  const cv::Mat blank = env.Render();
  ASSERT_EQ(blank.type(), CV_8UC3);
  EXPECT_EQ(cv::countNonZero(blank.reshape(1)), 0) << "black before the first Reset";

  std::vector<float> obs(8);
  env.Reset(TestSeed(12), obs);
  // fly the heuristic until both legs are down: the landing frame
  for (StepResult r; !r.done() && !(env.leg_contact(0) && env.leg_contact(1));) {
    r = env.Step(ToAction(Heuristic(obs, false), false), obs);
  }
  const cv::Mat frame = env.Render();
  ASSERT_EQ(frame.rows, 400);
  ASSERT_EQ(frame.cols, 600);
  auto pixel = [&](double x_m, double y_m) {  // metres, y up
    const int col = static_cast<int>(x_m * 30), row = 399 - static_cast<int>(y_m * 30);
    return frame.at<cv::Vec3b>(row, col);
  };
  EXPECT_EQ(pixel(1.0, 13.0), cv::Vec3b(0, 0, 0)) << "sky";
  EXPECT_EQ(pixel(10.0, 1.0), cv::Vec3b(255, 255, 255)) << "ground under the pad";
  EXPECT_EQ(pixel(8.0 + 12.0 / 30, kHelipadY + 45.0 / 30), cv::Vec3b(204, 204, 0)) << "left flag";
  EXPECT_EQ(pixel(12.0 + 12.0 / 30, kHelipadY + 45.0 / 30), cv::Vec3b(204, 204, 0)) << "right flag";
  const LunarLander::BodyState b = env.lander_state();
  EXPECT_EQ(pixel(b.x, b.y), cv::Vec3b(128, 102, 230)) << "lander body";

  if (const char* write = std::getenv("ASYNCRL_WRITE_FRAMES"); write != nullptr && std::string(write) == "1") {
    cv::Mat bgr;
    cv::cvtColor(frame, bgr, cv::COLOR_RGB2BGR);
    ASSERT_TRUE(cv::imwrite("/tmp/lunar_lander_frame.png", bgr));
    std::cout << "wrote /tmp/lunar_lander_frame.png\n";
  }
}

// The alignment check with Gymnasium: the heuristic controller's mean return over seeded
// episodes against the 1000-episode means envpool records for Gymnasium (236.90 +- 105.8
// discrete, 283.87 +- 18.9 continuous), within envpool's tolerances (20 and 10).
double HeuristicMeanReturn(std::unique_ptr<Env> env, int episodes) {
  const bool continuous = !env->action_space().discrete();
  std::vector<float> obs(8);
  double sum = 0;
  for (int episode = 0; episode < episodes; ++episode) {
    env->Reset(static_cast<uint64_t>(episode), obs);
    for (StepResult r; !r.done();) {
      const HeuristicAction h = Heuristic(obs, continuous);
      r = env->Step(ToAction(h, continuous), obs);
      sum += r.reward;
    }
  }
  return sum / episodes;
}
double HeuristicMeanReturn(const std::string& id, int episodes) { return HeuristicMeanReturn(Make(id), episodes); }

constexpr int kHeuristicEpisodes = 400;  // seeds 0..399

TEST(LunarLanderAlignment, HeuristicMeanReturnDiscrete) {
  const double mean = HeuristicMeanReturn("LunarLander-v3", kHeuristicEpisodes);
  std::cout << "[ measure  ] LunarLander-v3 heuristic mean return " << mean << " over " << kHeuristicEpisodes
            << " episodes\n";
  EXPECT_NEAR(mean, 236.9, 20.0);
}

TEST(LunarLanderAlignment, HeuristicMeanReturnContinuous) {
  const double mean = HeuristicMeanReturn("LunarLanderContinuous-v3", kHeuristicEpisodes);
  std::cout << "[ measure  ] LunarLanderContinuous-v3 heuristic mean return " << mean << " over " << kHeuristicEpisodes
            << " episodes\n";
  EXPECT_NEAR(mean, 283.9, 10.0);
}

// The windy variant (Gymnasium's enable_wind, default powers 15 and 1.5) on the same seeds:
// Gymnasium publishes no heuristic figure for it, so the check is what the physics implies,
// that the calm-tuned controller loses return to the wind in both action spaces. The means
// are printed for docs/ENVS.md.
TEST(LunarLanderAlignment, HeuristicLosesReturnToTheWind) {
  for (const bool continuous : {false, true}) {
    const std::string id = continuous ? "LunarLanderContinuous-v3" : "LunarLander-v3";
    const double calm = HeuristicMeanReturn(id, kHeuristicEpisodes);
    const double windy = HeuristicMeanReturn(
        std::make_unique<TimeLimit>(
            std::make_unique<LunarLander>(LunarLanderOptions{.continuous = continuous, .enable_wind = true}), 1000),
        kHeuristicEpisodes);
    std::cout << "[ measure  ] " << id << " heuristic mean return " << calm << " calm, " << windy << " with wind, over "
              << kHeuristicEpisodes << " episodes\n";
    EXPECT_LT(windy, calm - 5.0) << id;
  }
}

}  // namespace
}  // namespace asyncrl::env
