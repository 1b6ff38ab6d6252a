#include "asyncrl/env/car_racing.h"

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

#include "asyncrl/env/pixels.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

using testing::Act;
using testing::TestSeed;

constexpr double kPi = std::numbers::pi;
constexpr double kTileStep = 21.0 / 6.0;     // TRACK_DETAIL_STEP
constexpr double kPlayfield = 2000.0 / 6.0;  // PLAYFIELD

Action Values(const std::array<float, 3>& v) {
  Action a;
  a.values = v;
  return a;
}

bool WriteFrames() {
  const char* write = std::getenv("ASYNCRL_WRITE_FRAMES");
  return write != nullptr && std::string(write) == "1";
}

void WritePng(const cv::Mat& rgb, const std::string& path) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  ASSERT_TRUE(cv::imwrite(path, bgr));
  std::cout << "wrote " << path << "\n";
}

TEST(CarRacing, SpecsAndSpaces) {
  CarRacing continuous, discrete(CarRacingOptions{.continuous = false});
  EXPECT_EQ(continuous.spec().id, "CarRacing-v3");
  EXPECT_EQ(discrete.spec().id, "CarRacingDiscrete-v3");
  for (const CarRacing* env : {&continuous, &discrete}) {
    EXPECT_EQ(env->spec().max_episode_steps, 1000);
    EXPECT_EQ(env->spec().reward_threshold, 900.0);
    EXPECT_EQ(env->observation_space().shape, (std::vector<int>{3, 96, 96}));
    EXPECT_EQ(env->observation_space().low.front(), 0.0f);
    EXPECT_EQ(env->observation_space().high.back(), 1.0f);
  }
  EXPECT_EQ(continuous.action_space().ToString(), "Box(3)");
  EXPECT_EQ(continuous.action_space().low, (std::vector<float>{-1, 0, 0}));
  EXPECT_EQ(continuous.action_space().high, (std::vector<float>{1, 1, 1}));
  EXPECT_EQ(discrete.action_space().ToString(), "Discrete(5)");
  EXPECT_THROW(CarRacing(CarRacingOptions{.lap_complete_percent = 0.0}), InputError);
  EXPECT_THROW(CarRacing(CarRacingOptions{.lap_complete_percent = 1.5}), InputError);
}

TEST(CarRacing, NonFiniteOrMisSizedActionsAreRejected) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(1, obs);
  EXPECT_THROW(env.Step(Values({0, NAN, 0}), obs), InputError);
  const std::array<float, 2> two = {0, 1};
  Action a;
  a.values = two;
  EXPECT_THROW(env.Step(a, obs), InputError);
  EXPECT_NO_THROW(env.Step(Values({0, 1, 0}), obs));
}

// The track of every seed is a closed loop of 3.5 m steps whose ends meet, as the
// generator's glue check demands; tile counts lie in a plausible band for a lap around
// checkpoints at radius 50..150 m (start and finish at 225 m).
TEST(CarRacing, TracksAreClosedLoopsOfPlausibleLength) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  std::vector<int> tiles;
  int retries = 0;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    env.Reset(seed, obs);
    const std::span<const CarRacing::TrackPoint> t = env.track();
    const int n = static_cast<int>(t.size());
    tiles.push_back(n);
    retries += env.track_attempts() - 1;
    for (int i = 1; i < n; ++i) {
      const double step = std::hypot(t[i].x - t[i - 1].x, t[i].y - t[i - 1].y);
      ASSERT_NEAR(step, kTileStep, 1e-9) << "seed " << seed << " point " << i;
    }
    const double gx = std::cos(t[0].beta) * (t[0].x - t[n - 1].x), gy = std::sin(t[0].beta) * (t[0].y - t[n - 1].y);
    ASSERT_LE(std::hypot(gx, gy), kTileStep) << "seed " << seed;
    // the lap starts just after the start angle -pi/12 and runs counter-clockwise
    EXPECT_GT(t[0].alpha, -kPi / 12) << "seed " << seed;
    EXPECT_NEAR(std::atan2(t[0].y, t[0].x), -kPi / 12, 0.1) << "seed " << seed;
    EXPECT_EQ(env.progress().tiles(), n);
  }
  std::vector<int> sorted = tiles;
  std::sort(sorted.begin(), sorted.end());
  std::cout << "[ measure  ] tiles over seeds 0..99: min " << sorted.front() << ", median "
            << (sorted[49] + sorted[50]) / 2.0 << ", max " << sorted.back() << "; " << retries
            << " track retries in all\n";
  EXPECT_GE(sorted.front(), 150);
  EXPECT_LE(sorted.back(), 450);
  EXPECT_NE(sorted.front(), sorted.back()) << "tracks must differ between seeds";
}

TEST(CarRacing, ResetPlacesTheCarAtRestOnTheStart) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(TestSeed(3), obs);
  const CarRacing::TrackPoint start = env.track()[0];
  const CarRacing::BodyState hull = env.hull_state();
  EXPECT_NEAR(hull.x, start.x, 0.05);
  EXPECT_NEAR(hull.y, start.y, 0.05);
  EXPECT_NEAR(hull.angle, start.beta, 0.01);
  EXPECT_LT(std::hypot(hull.vx, hull.vy), 1.0);
  EXPECT_DOUBLE_EQ(env.time(), 0.02);
  EXPECT_EQ(env.episode_steps(), 0);
  // the wheels touch tiles 0 (rear) and 1 (front) in Reset's own step, scored already
  EXPECT_TRUE(env.progress().visited(0));
  EXPECT_TRUE(env.progress().visited(1));
  EXPECT_GT(env.progress().visited_count(), 0);
  EXPECT_DOUBLE_EQ(env.total_reward(), env.progress().visited_count() * 1000.0 / env.progress().tiles());
  for (int w = 0; w < 4; ++w) EXPECT_GT(env.wheel_state(w).tiles, 0) << "wheel " << w;
}

// Gymnasium's step reward: +1000/N for each tile touched for the first time, -0.1 per
// frame; the tiles of Reset's step are credited to the first Step.
TEST(CarRacing, RewardIsTilesMinusTimeAndSumsToTheTotal) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(TestSeed(4), obs);
  const int n = env.progress().tiles();
  int counted = 0;  // tiles already credited
  double sum = 0.0;
  for (int t = 0; t < 200; ++t) {
    const StepResult r = env.Step(Values({0.0f, 0.6f, 0.0f}), obs);
    ASSERT_FALSE(r.done());
    const int now = env.progress().visited_count();
    EXPECT_NEAR(r.reward, (now - counted) * 1000.0 / n - 0.1, 1e-9) << "step " << t;
    counted = now;
    sum += r.reward;
  }
  EXPECT_GT(counted, 10) << "gas on the start straight covers tiles";
  EXPECT_NEAR(sum, env.total_reward(), 1e-9);
  EXPECT_NEAR(env.total_reward(), counted * 1000.0 / n - 0.1 * 200, 1e-9);
}

TEST(CarRacing, ControlsFollowGymnasiumsCar) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(TestSeed(5), obs);
  // steer +1 is full right: the front wheels aim for -1 (held at the joint limit -0.4)
  for (int t = 0; t < 3; ++t) env.Step(Values({1.0f, 1.0f, 0.3f}), obs);
  for (int w = 0; w < 4; ++w) {
    const CarRacing::WheelState s = env.wheel_state(w);
    EXPECT_EQ(s.steer, w < 2 ? -1.0 : 0.0) << "wheel " << w;
    EXPECT_NEAR(s.gas, w < 2 ? 0.0 : 0.3, 1e-12) << "gas ramps by 0.1 per step on the rear wheels";
    EXPECT_NEAR(s.brake, 0.3, 1e-7) << "wheel " << w;
  }
  for (int t = 0; t < 40; ++t) env.Step(Values({1.0f, 0.0f, 0.0f}), obs);
  EXPECT_NEAR(env.wheel_state(0).joint_angle, -0.4, 0.02) << "at the steering limit";
  EXPECT_EQ(env.wheel_state(2).gas, 0.0) << "gas drops at once";
  // a locking brake stops the wheels' rotation
  env.Step(Values({0.0f, 0.0f, 0.95f}), obs);
  for (int w = 0; w < 4; ++w) EXPECT_EQ(env.wheel_state(w).brake, static_cast<double>(0.95f));

  // the discrete actions: 1 right (-0.6), 2 left (+0.6), 3 gas 0.2, 4 brake 0.8
  CarRacing d(CarRacingOptions{.continuous = false});
  d.Reset(TestSeed(5), obs);
  d.Step(Act(1), obs);
  EXPECT_EQ(d.wheel_state(0).steer, -0.6);
  EXPECT_EQ(d.wheel_state(1).steer, -0.6);
  d.Step(Act(2), obs);
  EXPECT_EQ(d.wheel_state(0).steer, 0.6);
  d.Step(Act(3), obs);
  EXPECT_EQ(d.wheel_state(0).steer, 0.0);
  EXPECT_NEAR(d.wheel_state(3).gas, 0.1, 1e-12) << "the ramp";
  d.Step(Act(3), obs);
  EXPECT_NEAR(d.wheel_state(3).gas, 0.2, 1e-12);
  EXPECT_EQ(d.wheel_state(0).gas, 0.0);
  d.Step(Act(4), obs);
  EXPECT_EQ(d.wheel_state(2).gas, 0.0);
  EXPECT_EQ(d.wheel_state(1).brake, 0.8);
  d.Step(Act(0), obs);
  EXPECT_EQ(d.wheel_state(1).brake, 0.0);
}

TEST(CarRacing, LeavingThePlayfieldTerminatesWithMinus100) {
  // steer radially outwards at a moderate speed (full gas spins the car on grass)
  const std::unique_ptr<Env> raw = MakeUnwrapped("CarRacing-v3");
  auto& env = dynamic_cast<CarRacing&>(*raw);
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(TestSeed(6), obs);
  StepResult r;
  int t = 0;
  for (; t < 3000 && !r.done(); ++t) {
    const CarRacing::BodyState h = env.hull_state();
    ASSERT_TRUE(std::abs(h.x) <= kPlayfield && std::abs(h.y) <= kPlayfield) << "step " << t;
    double err = std::atan2(h.y, h.x) - (h.angle + kPi / 2);
    while (err > kPi) err -= 2 * kPi;
    while (err < -kPi) err += 2 * kPi;
    const float gas = std::hypot(h.vx, h.vy) < 30.0 ? 0.4f : 0.0f;
    r = env.Step(Values({static_cast<float>(std::clamp(-2.0 * err, -1.0, 1.0)), gas, 0.0f}), obs);
    if (!r.done()) {
      ASSERT_GT(r.reward, -1.0) << "step " << t;
    }
  }
  ASSERT_TRUE(r.terminated) << "still inside after " << t << " steps";
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, -100.0);
  const CarRacing::BodyState hull = env.hull_state();
  EXPECT_TRUE(std::abs(hull.x) > kPlayfield || std::abs(hull.y) > kPlayfield);
  EXPECT_FALSE(env.progress().finished());
  EXPECT_THROW(env.Step(Values({0, 0, 0}), obs), InternalError);
  std::cout << "[ measure  ] left the playfield after " << t << " steps\n";
}

TEST(CarRacing, TruncatedAtTheTimeLimitOnly) {
  const std::unique_ptr<Env> env = Make("CarRacing-v3");
  std::vector<float> obs(CarRacing::kObsSize);
  env->Reset(TestSeed(7), obs);
  const std::array<float, 3> idle = {0, 0, 0};
  for (int t = 1; t <= 1000; ++t) {
    const StepResult r = env->Step(Values(idle), obs);
    ASSERT_FALSE(r.terminated) << "step " << t;
    ASSERT_EQ(r.truncated, t == 1000) << "step " << t;
    if (t > 1) {
      ASSERT_NEAR(r.reward, -0.1, 1e-9) << "a standing car only pays for time";
    }
  }
}

// Gymnasium's lap rule on a constructed track of 100 tiles: a lap ends when all tiles are
// touched, or when tile 0 is first touched after more than 95 % of them.
TEST(LapProgress, CompletesOnAllTilesOrOnTileZeroPastThePercentage) {
  LapProgress p;
  p.Start(100, 0.95);
  for (int i = 1; i <= 95; ++i) EXPECT_TRUE(p.Touch(i));
  EXPECT_FALSE(p.Touch(50)) << "a second touch scores nothing";
  EXPECT_EQ(p.visited_count(), 95);
  EXPECT_FALSE(p.finished());
  EXPECT_TRUE(p.Touch(0));  // 96 / 100 > 0.95
  EXPECT_TRUE(p.new_lap());
  EXPECT_TRUE(p.finished());

  // exactly 95 % is not more than 95 %
  p.Start(100, 0.95);
  for (int i = 1; i < 95; ++i) p.Touch(i);
  p.Touch(0);  // 95 / 100
  EXPECT_FALSE(p.new_lap());
  EXPECT_FALSE(p.finished());
  for (int i = 95; i < 99; ++i) p.Touch(i);
  EXPECT_FALSE(p.finished());
  p.Touch(99);
  EXPECT_TRUE(p.finished()) << "every tile touched";
  EXPECT_FALSE(p.new_lap());

  // tile 0 touched first (the car starts on it): only all tiles end the lap
  p.Start(10, 0.5);
  p.Touch(0);
  for (int i = 1; i < 9; ++i) p.Touch(i);
  EXPECT_FALSE(p.finished());
  p.Touch(9);
  EXPECT_TRUE(p.finished());
}

// A lap driven by a simple pursuit controller ends the episode: terminated, every tile
// touched (tile 0 is touched at the start, so Gymnasium's percentage rule cannot fire
// before), and the return is 1000 minus 0.1 per frame.
TEST(CarRacing, DrivingALapTerminatesTheEpisode) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(TestSeed(9), obs);
  const std::span<const CarRacing::TrackPoint> track = env.track();
  const int n = static_cast<int>(track.size());
  double sum = 0.0;
  StepResult r;
  int t = 0;
  int target = 1;
  for (; t < 3000 && !r.done(); ++t) {
    const CarRacing::BodyState h = env.hull_state();
    // aim 4 points (14 m) ahead of the nearest point in the lap's direction
    for (int k = 0; k < 8; ++k) {
      const int next = (target + 1) % n;
      if (std::hypot(track[next].x - h.x, track[next].y - h.y) <
          std::hypot(track[target].x - h.x, track[target].y - h.y)) {
        target = next;
      }
    }
    const CarRacing::TrackPoint& aim = track[(target + 4) % n];
    const double heading = h.angle + kPi / 2;  // the car's forward direction
    double err = std::atan2(aim.y - h.y, aim.x - h.x) - heading;
    while (err > kPi) err -= 2 * kPi;
    while (err < -kPi) err += 2 * kPi;
    const double speed = std::hypot(h.vx, h.vy);
    const float steer = static_cast<float>(std::clamp(-2.0 * err, -1.0, 1.0));  // +1 turns right
    const float gas = speed < 25.0 ? 0.5f : 0.0f;
    const float brake = speed > 32.0 ? 0.3f : 0.0f;
    r = env.Step(Values({steer, gas, brake}), obs);
    sum += r.reward;
    if (t == 700 && WriteFrames()) {
      cv::Mat big;
      cv::resize(env.state_frame(), big, cv::Size(384, 384), 0, 0, cv::INTER_NEAREST);
      WritePng(big, "/tmp/car_racing_lap_state_x4.png");
      WritePng(env.Render(), "/tmp/car_racing_lap_video.png");
    }
  }
  ASSERT_TRUE(r.terminated) << "no lap after " << t << " steps (" << env.progress().visited_count() << " of " << n
                            << " tiles)";
  EXPECT_EQ(env.progress().visited_count(), n);
  EXPECT_TRUE(env.progress().finished());
  EXPECT_NEAR(sum, 1000.0 - 0.1 * t, 1e-6);
  std::cout << "[ measure  ] lap of " << n << " tiles in " << t << " steps, return " << sum << "\n";
}

TEST(CarRacing, ObservationIsTheStateFrameAndShowsTheScene) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  env.Reset(TestSeed(10), obs);
  const cv::Mat start = env.state_frame().clone();  // zoomed out: the whole track, small
  for (int t = 0; t < 80; ++t) env.Step(Values({0.0f, 0.3f, 0.0f}), obs);
  const cv::Mat frame = env.state_frame();
  ASSERT_EQ(frame.rows, 96);
  ASSERT_EQ(frame.cols, 96);
  ASSERT_EQ(frame.type(), CV_8UC3);
  EXPECT_GT(cv::norm(start, frame, cv::NORM_L1), 0.0);
  // the observation is the frame: R, G, B planes of byte / 255
  for (int y = 0; y < 96; ++y) {
    for (int x = 0; x < 96; ++x) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(obs[static_cast<std::size_t>(c * 96 * 96 + y * 96 + x)], frame.at<cv::Vec3b>(y, x)[c] / 255.0f);
      }
    }
  }
  auto px = [&](int row, int col) { return frame.at<cv::Vec3b>(row, col); };
  // the car at (48, 72) facing up: the middle of its hull is red
  EXPECT_EQ(px(73, 48), cv::Vec3b(204, 0, 0));
  // road on both sides of it (plain or index-shaded grey), the black bar below
  for (int col : {44, 52}) {
    const cv::Vec3b road = px(72, col);
    EXPECT_TRUE(road[0] == road[1] && road[1] == road[2] && road[0] >= 102 && road[0] <= 107)
        << "column " << col << ": " << road;
  }
  EXPECT_EQ(px(84, 50), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(px(95, 95), cv::Vec3b(0, 0, 0));
  // the speed bar (white, from row 93.6 up) at columns 12..14: the car is moving
  EXPECT_EQ(px(92, 13), cv::Vec3b(255, 255, 255));
  // grass colours (green > red) fill the far corners of the view
  const cv::Vec3b corner = px(2, 2);
  EXPECT_GT(corner[1], corner[0] + 50) << corner;

  const cv::Mat video = env.Render();
  ASSERT_EQ(video.rows, 400);
  ASSERT_EQ(video.cols, 600);
  EXPECT_EQ(cv::norm(video, env.Render(), cv::NORM_L1), 0.0) << "rendering is deterministic";
  EXPECT_EQ(video.at<cv::Vec3b>(305, 300), cv::Vec3b(204, 0, 0)) << "the hull at (300, 300)";
  if (WriteFrames()) {
    WritePng(frame, "/tmp/car_racing_state.png");
    cv::Mat big;
    cv::resize(frame, big, cv::Size(384, 384), 0, 0, cv::INTER_NEAREST);
    WritePng(big, "/tmp/car_racing_state_x4.png");
    WritePng(video, "/tmp/car_racing_video.png");
    cv::resize(start, big, cv::Size(384, 384), 0, 0, cv::INTER_NEAREST);
    WritePng(big, "/tmp/car_racing_state_start_x4.png");
  }
}

// The pixel chain of a CarRacing config (action repeat 4 with max-pooling, 84x84 grey,
// 4 stacked) sees the 96x96 state frame, not the 600x400 video view: the newest stacked
// frame equals the max of the last two state frames of each repeat, converted with
// cv::cvtColor and cv::resize(INTER_AREA) on a separate env fed the same raw actions.
TEST(CarRacing, PixelChainObservesTheStateFrame) {
  PixelOptions o;
  o.noop_max = 0;
  o.clip_reward = false;
  const std::unique_ptr<Env> pixels = MakePixelEnv("CarRacingDiscrete-v3", o);
  ASSERT_EQ(pixels->observation_space().shape, (std::vector<int>{4, 84, 84}));
  const std::unique_ptr<Env> raw = Make("CarRacingDiscrete-v3");
  std::vector<float> obs(static_cast<std::size_t>(pixels->observation_space().Size()));
  std::vector<float> raw_obs(CarRacing::kObsSize);
  pixels->Reset(TestSeed(3), obs);
  raw->Reset(TestSeed(3), raw_obs);
  constexpr std::size_t kFrame = 84 * 84;
  auto expect_newest = [&](const cv::Mat& rgb, int step) {
    cv::Mat gray, small;
    cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
    cv::resize(gray, small, cv::Size(84, 84), 0, 0, cv::INTER_AREA);
    int off = 0;
    for (int y = 0; y < 84; ++y) {
      for (int x = 0; x < 84; ++x) {
        const float got = obs[3 * kFrame + static_cast<std::size_t>(y * 84 + x)] * 255.0f;
        const float diff = std::abs(got - small.at<uint8_t>(y, x));
        ASSERT_LE(diff, 1.01f) << "agent step " << step << " pixel (" << x << ", " << y << ")";
        if (diff > 0.5f) ++off;
      }
    }
    EXPECT_LE(off, 20) << "agent step " << step << ": AreaResizer agrees with cv::resize to +-1 at rare pixels";
  };
  cv::Mat frame;
  raw->RenderObservationInto(frame);
  ASSERT_EQ(frame.rows, 96);
  expect_newest(frame, 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(obs[static_cast<std::size_t>(k) * kFrame + 4000], obs[3 * kFrame + 4000]) << "reset fills the stack";
  }
  const std::vector<int> actions = {3, 3, 3, 3, 3, 3, 1, 1, 3, 3, 2, 2, 3, 4, 0, 3, 3, 3, 3, 3,
                                    3, 3, 3, 3, 3, 3, 3, 3, 1, 3, 3, 3, 3, 2, 3, 3, 3, 3, 3, 3};
  double moved = 0.0;
  for (std::size_t t = 0; t < actions.size(); ++t) {
    const StepResult r = pixels->Step(Act(actions[t]), obs);
    double raw_reward = 0.0;
    cv::Mat previous, last;
    for (int i = 0; i < 4; ++i) {
      raw_reward += raw->Step(Act(actions[t]), raw_obs).reward;
      if (i == 2) raw->RenderObservationInto(previous);
    }
    raw->RenderObservationInto(last);
    EXPECT_NEAR(r.reward, raw_reward, 1e-9) << "agent step " << t;
    moved += cv::norm(previous, last, cv::NORM_L1);
    cv::Mat pooled;
    cv::max(previous, last, pooled);
    expect_newest(pooled, static_cast<int>(t) + 1);
  }
  EXPECT_GT(moved, 0.0) << "the frames change, so pooling is exercised";
  const cv::Mat video = pixels->Render();
  EXPECT_EQ(video.cols, 600) << "Render stays the full-size view for videos";
  EXPECT_EQ(video.rows, 400);
}

TEST(CarRacing, DomainRandomizationDrawsColoursPerReset) {
  CarRacing a(CarRacingOptions{.domain_randomize = true}), b(CarRacingOptions{.domain_randomize = true});
  std::vector<float> oa(CarRacing::kObsSize), ob(CarRacing::kObsSize);
  a.Reset(TestSeed(12), oa);
  b.Reset(TestSeed(12), ob);
  EXPECT_EQ(oa, ob);
  const CarRacing::Colors first = a.colors();
  int raised = 0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(first.road[k], 0.0);
    EXPECT_LT(first.road[k], 210.0);
    EXPECT_GE(first.bg[k], 0.0);
    EXPECT_LT(first.bg[k], 210.0);
    if (first.grass[k] != first.bg[k]) {
      EXPECT_DOUBLE_EQ(first.grass[k], first.bg[k] + 20.0);
      ++raised;
    }
  }
  EXPECT_EQ(raised, 1) << "one grass channel is the background's + 20";
  a.Reset(std::nullopt, oa);
  EXPECT_NE(a.colors().road[0], first.road[0]) << "new colours on every Reset";
  // the colours come before the track: the same seed gives another track than without them
  CarRacing plain;
  plain.Reset(TestSeed(12), oa);
  EXPECT_NE(plain.track()[0].x, b.track()[0].x);
  EXPECT_EQ(plain.colors().road[0], 102.0) << "Gymnasium's road colour";
  EXPECT_EQ(plain.colors().bg[1], 204.0);
  EXPECT_EQ(plain.colors().grass[1], 230.0);
}

TEST(CarRacing, SaveRestoreReplaysTheEpisode) {
  for (bool continuous : {true, false}) {
    SCOPED_TRACE(continuous ? "continuous" : "discrete");
    const CarRacingOptions options{.continuous = continuous};
    CarRacing env(options);
    std::vector<float> obs(CarRacing::kObsSize);
    env.Reset(TestSeed(13), obs);
    Rng rng(TestSeed(13));
    std::vector<float> values;
    for (int t = 0; t < 150; ++t) env.Step(testing::RandomAction(env.action_space(), rng, values), obs);
    const std::vector<uint8_t> saved = env.SaveState();

    CarRacing copy(options);
    copy.RestoreState(saved);
    EXPECT_EQ(copy.SaveState(), saved);
    EXPECT_EQ(copy.episode_steps(), 150);
    EXPECT_EQ(cv::norm(env.state_frame(), copy.state_frame(), cv::NORM_L1), 0.0);
    EXPECT_EQ(cv::norm(env.Render(), copy.Render(), cv::NORM_L1), 0.0);
    EXPECT_EQ(env.progress().visited_count(), copy.progress().visited_count());
    std::vector<float> o2(CarRacing::kObsSize);
    Rng r1 = rng, r2 = rng;
    std::vector<float> v1, v2;
    for (int t = 0; t < 100; ++t) {
      const StepResult a = env.Step(testing::RandomAction(env.action_space(), r1, v1), obs);
      const StepResult b = copy.Step(testing::RandomAction(copy.action_space(), r2, v2), o2);
      ASSERT_EQ(obs, o2) << "step " << t;
      ASSERT_EQ(a.reward, b.reward) << "step " << t;
    }
    // bytes that do not replay to their own checks are rejected, leaving the env as it was
    const std::vector<uint8_t> before = copy.SaveState();
    std::vector<uint8_t> bad = saved;
    bad[bad.size() - 1] ^= 0x01;  // a bit of the saved hull angle
    EXPECT_THROW(copy.RestoreState(bad), InputError);
    bad = saved;
    constexpr std::size_t kAfterActions = 32 + 1 + 8 + 8 + 3 * 4;     // RNG, needs_reset, reward, time, hull
    bad[bad.size() - kAfterActions - 1] ^= continuous ? 0x40 : 0x01;  // the last logged action
    EXPECT_THROW(copy.RestoreState(bad), InputError);
    EXPECT_EQ(copy.SaveState(), before);
    // a state of other options is rejected
    CarRacing randomized(CarRacingOptions{.continuous = continuous, .domain_randomize = true});
    EXPECT_THROW(randomized.RestoreState(saved), InputError);
  }
}

// The reference figures (envpool's Gymnasium alignment check, 100 envs): the mean return of
// the first 100 steps with a constant action, over seeds 0..99 (about 5 s; set
// ASYNCRL_CAR_RACING_SEEDS for another count). envpool asserts +-1 against its own
// Box2D 2.3 build; +-2 here leaves room for Box2D 2.4.1's joint solver and the RNG.
double FixedActionMean(const std::array<float, 3>& action, int seeds) {
  CarRacing env;
  std::vector<float> obs(CarRacing::kObsSize);
  double total = 0.0;
  for (int seed = 0; seed < seeds; ++seed) {
    env.Reset(static_cast<uint64_t>(seed), obs);
    for (int t = 0; t < 100; ++t) {
      const StepResult r = env.Step(Values(action), obs);
      total += r.reward;
      if (r.done()) break;
    }
  }
  return total / seeds;
}

int FixedActionSeeds() {
  if (const char* s = std::getenv("ASYNCRL_CAR_RACING_SEEDS")) return std::max(1, std::atoi(s));
  return 100;
}

TEST(CarRacingAlignment, FixedActionReturns) {
  const int seeds = FixedActionSeeds();
  struct Case {
    std::array<float, 3> action;
    double expected;
  };
  for (const Case& c :
       {Case{{0.0f, 0.5f, 0.0f}, 65.0}, Case{{0.1f, 0.3f, 0.0f}, 18.5}, Case{{0.0f, 0.7f, 0.1f}, 42.7}}) {
    const double mean = FixedActionMean(c.action, seeds);
    std::cout << "[ measure  ] CarRacing-v3 action (" << c.action[0] << ", " << c.action[1] << ", " << c.action[2]
              << "): mean return of 100 steps " << mean << " over " << seeds << " seeds (reference " << c.expected
              << ")\n";
    EXPECT_NEAR(mean, c.expected, 2.0);
  }
}

}  // namespace
}  // namespace asyncrl::env
