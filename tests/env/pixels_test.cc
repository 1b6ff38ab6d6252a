// The pixel wrappers: preprocessing against the published formulas, each wrapper on a
// scripted env whose frames, rewards and episode ends are known, and the whole chain of
// MakePixelEnv on registered envs (shape, bounds, determinism, save/restore, allocations).
#include "asyncrl/env/pixels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "asyncrl/env/state_io.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

// Allocation counting for this binary: malloc and the aligned allocators (behind operator
// new, which step_alloc_test.cc replaces with a malloc-based one, and behind cv::Mat's
// fastMalloc) forward to glibc and count. Not under ASan or TSan, which own malloc.
#if defined(__GLIBC__) && !defined(ASYNCRL_SANITIZE_address) && !defined(ASYNCRL_SANITIZE_thread)
#define ASYNCRL_PIXELS_COUNT_MALLOC 1
namespace {
std::atomic<long> g_mallocs{0};
std::atomic<long> g_large_mallocs{0};  // >= 4 KiB: frame-sized buffers
void Count(std::size_t n) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  if (n >= 4096) g_large_mallocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace
extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t n);
void* __libc_memalign(std::size_t alignment, std::size_t n);
void* malloc(std::size_t n) noexcept {
  Count(n);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  Count(n * size);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  Count(n);
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  Count(n);
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  Count(n);
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  Count(n);
  return __libc_memalign(alignment, n);
}
}
#endif

namespace asyncrl::env {
namespace {

using testing::Act;

// --- a scripted env -------------------------------------------------------------------

// Discrete(3); the observation is {t}, the steps since Reset. Step t (1-based) returns
// rewards[(t - 1) % size] and terminates at t == episode_length (0: never). The frame at t
// is gray (R = G = B): value Left(t) in the left half, Right(t) in the right half, so that
// two frames differ in opposite directions. Draws in place (no allocation).
class ScriptedEnv final : public Env {
 public:
  static constexpr int kWidth = 8;
  static constexpr int kHeight = 6;
  static int Left(int t) { return std::min(255, 10 * t); }
  static int Right(int t) { return std::max(0, 200 - 10 * t); }

  explicit ScriptedEnv(std::vector<double> rewards = {1.0}, int episode_length = 0)
      : rewards_(std::move(rewards)), episode_length_(episode_length) {}

  const EnvSpec& spec() const override { return spec_; }
  const Space& observation_space() const override { return obs_space_; }
  const Space& action_space() const override { return action_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override {
    if (seed) last_seed_ = *seed;
    t_ = 0;
    done_ = false;
    ++resets_;
    obs[0] = 0.0f;
  }
  StepResult Step(const Action& action, std::span<float> obs) override {
    if (done_) throw InternalError("ScriptedEnv: step after end");
    const int a = action.index;
    if (a < 0 || a >= 3) throw InputError("ScriptedEnv: bad action");
    ++t_;
    ++steps_;
    ++action_counts_[a];
    last_action_ = a;
    obs[0] = static_cast<float>(t_);
    StepResult r;
    r.reward = rewards_[static_cast<std::size_t>(t_ - 1) % rewards_.size()];
    r.terminated = episode_length_ > 0 && t_ >= episode_length_;
    done_ = r.terminated;
    return r;
  }
  cv::Mat Render() const override {
    cv::Mat out;
    RenderInto(out);
    return out;
  }
  void RenderInto(cv::Mat& out) const override {
    out.create(kHeight, kWidth, CV_8UC3);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const auto v = static_cast<uint8_t>(x < kWidth / 2 ? Left(t_) : Right(t_));
        out.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
      }
    }
  }
  std::vector<uint8_t> SaveState() const override {
    StateWriter w(spec_.id, 1);
    w.payload().WriteI32(t_);
    w.payload().WriteBool(done_);
    return w.Finish();
  }
  void RestoreState(std::span<const uint8_t> bytes) override {
    ByteReader r = OpenState(bytes, spec_.id, 1);
    t_ = r.ReadI32();
    done_ = r.ReadBool();
    r.ExpectEnd();
  }

  int t() const { return t_; }
  long steps() const { return steps_; }
  long resets() const { return resets_; }
  int last_action() const { return last_action_; }
  long action_count(int a) const { return action_counts_[a]; }

 private:
  EnvSpec spec_{.id = "Scripted-v0"};
  Space obs_space_ = Space::Box({1}, {0.0f}, {1e9f});
  Space action_space_ = Space::Discrete(3);
  std::vector<double> rewards_;
  int episode_length_;
  int t_ = 0;
  bool done_ = true;
  long steps_ = 0, resets_ = 0;
  long action_counts_[3] = {0, 0, 0};
  int last_action_ = -1;
  uint64_t last_seed_ = 0;
};

// Keeps a raw pointer to an env handed to a wrapper, for inspecting it.
template <typename E>
std::unique_ptr<E> Keep(std::unique_ptr<E> env, E*& view) {
  view = env.get();
  return env;
}

// the float an observation holds for pixel value v
float Px(int v) { return static_cast<float>(v) / 255.0f; }

// --- preprocessing --------------------------------------------------------------------

TEST(PixelPreprocess, GrayscaleIsTheLuminanceOfRgb) {
  // a random RGB image at the target size, so the resize is the identity
  Rng rng(testing::TestSeed(11));
  cv::Mat rgb(32, 32, CV_8UC3);
  for (int y = 0; y < rgb.rows; ++y) {
    for (int x = 0; x < rgb.cols; ++x) {
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(rng.Below(256)), static_cast<uint8_t>(rng.Below(256)),
                                          static_cast<uint8_t>(rng.Below(256)));
    }
  }
  cv::Mat out;
  FramePreprocessor(32).Run(rgb, out);
  ASSERT_EQ(out.type(), CV_8UC1);
  ASSERT_EQ(out.rows, 32);
  ASSERT_EQ(out.cols, 32);
  for (int y = 0; y < rgb.rows; ++y) {
    for (int x = 0; x < rgb.cols; ++x) {
      const cv::Vec3b p = rgb.at<cv::Vec3b>(y, x);
      const double luminance = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];  // channel 0 is R
      EXPECT_NEAR(out.at<uint8_t>(y, x), luminance, 1.0) << "at " << x << "," << y;
    }
  }
  // the channel order: pure red is darker than pure green and brighter than pure blue
  const cv::Mat red(4, 4, CV_8UC3, cv::Scalar(255, 0, 0)), blue(4, 4, CV_8UC3, cv::Scalar(0, 0, 255));
  FramePreprocessor(4).Run(red, out);
  EXPECT_EQ(out.at<uint8_t>(0, 0), 76);  // round(0.299 * 255)
  FramePreprocessor(4).Run(blue, out);
  EXPECT_EQ(out.at<uint8_t>(0, 0), 29);  // round(0.114 * 255)
}

TEST(PixelPreprocess, InterAreaAveragesBlocks) {
  // 84 x 84 blocks of 3 x 3 pixels of varied values; gray input (R = G = B), for which
  // the grayscale is exact since the fixed-point weights sum to one
  Rng rng(testing::TestSeed(12));
  cv::Mat rgb(252, 252, CV_8UC3);
  for (int y = 0; y < rgb.rows; ++y) {
    for (int x = 0; x < rgb.cols; ++x) {
      const auto v = static_cast<uint8_t>(rng.Below(256));
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  }
  cv::Mat out;
  FramePreprocessor(84).Run(rgb, out);
  ASSERT_EQ(out.rows, 84);
  for (int by = 0; by < 84; ++by) {
    for (int bx = 0; bx < 84; ++bx) {
      int sum = 0;
      for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) sum += rgb.at<cv::Vec3b>(3 * by + y, 3 * bx + x)[0];
      }
      EXPECT_NEAR(out.at<uint8_t>(by, bx), sum / 9.0, 0.5 + 1e-9) << "block " << bx << "," << by;
    }
  }
  // 2 x 2 blocks, whose means may be exact halves (either rounding is a nearest value)
  cv::Mat half;
  cv::resize(rgb, half, cv::Size(168, 168), 0.0, 0.0, cv::INTER_NEAREST);
  FramePreprocessor(84).Run(half, out);
  for (int by = 0; by < 84; ++by) {
    for (int bx = 0; bx < 84; ++bx) {
      int sum = 0;
      for (int y = 0; y < 2; ++y) {
        for (int x = 0; x < 2; ++x) sum += half.at<cv::Vec3b>(2 * by + y, 2 * bx + x)[0];
      }
      EXPECT_NEAR(out.at<uint8_t>(by, bx), sum / 4.0, 0.5 + 1e-9) << "block " << bx << "," << by;
    }
  }
  // a fractional scale, 5 -> 2: each output pixel covers 2.5 x 2.5 input pixels, the
  // middle row and column shared half and half between the outputs
  cv::Mat five(5, 5, CV_8UC3);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 5; ++x) {
      const auto v = static_cast<uint8_t>(40 * x + 7 * y);
      five.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  }
  FramePreprocessor(2).Run(five, out);
  const double w[2][5] = {{1, 1, 0.5, 0, 0}, {0, 0, 0.5, 1, 1}};
  for (int oy = 0; oy < 2; ++oy) {
    for (int ox = 0; ox < 2; ++ox) {
      double sum = 0.0;
      for (int y = 0; y < 5; ++y) {
        for (int x = 0; x < 5; ++x) sum += w[oy][y] * w[ox][x] * five.at<cv::Vec3b>(y, x)[0];
      }
      EXPECT_NEAR(out.at<uint8_t>(oy, ox), sum / 6.25, 1.0) << "pixel " << ox << "," << oy;
    }
  }
}

TEST(PixelPreprocess, AreaResizerAgreesWithOpenCv) {
  Rng rng(testing::TestSeed(13));
  AreaResizer resizer;
  // renders of the registered envs, Atari's screen, odd sizes, integer scales, the identity
  const cv::Size cases[][2] = {{{600, 400}, {84, 84}}, {{160, 210}, {84, 84}}, {{97, 85}, {84, 84}},
                               {{600, 400}, {64, 48}}, {{252, 168}, {84, 84}}, {{84, 84}, {84, 84}},
                               {{600, 400}, {84, 84}}, {{1000, 3}, {7, 1}}};
  for (const auto& [from, to] : cases) {
    SCOPED_TRACE(::testing::Message() << from << " -> " << to);
    cv::Mat src(from, CV_8UC1);
    for (int y = 0; y < src.rows; ++y) {
      for (int x = 0; x < src.cols; ++x) {
        // smooth areas, edges and noise, as in a render
        const int v = ((x / 17 + y / 13) % 2) * 200 + static_cast<int>(rng.Below(40));
        src.at<uint8_t>(y, x) = static_cast<uint8_t>(v);
      }
    }
    cv::Mat ours, theirs;
    resizer.Run(src, ours, to);
    cv::resize(src, theirs, to, 0.0, 0.0, cv::INTER_AREA);
    ASSERT_EQ(ours.size(), to);
    ASSERT_EQ(ours.type(), CV_8UC1);
    cv::Mat diff;
    cv::absdiff(ours, theirs, diff);
    double worst = 0.0;
    cv::minMaxLoc(diff, nullptr, &worst);
    EXPECT_LE(worst, 1.0);
    // off by one only where a value lies within float rounding of a half; at integer
    // scales exact halves are common and OpenCV's integer path rounds them its own way
    const bool integer_scale = from.width % to.width == 0 && from.height % to.height == 0;
    if (!integer_scale) {
      EXPECT_LE(cv::countNonZero(diff), to.area() / 200);
    }
  }
}

TEST(PixelPreprocess, ObservationIsFrameOver255) {
  cv::Mat frame(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) frame.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
  std::vector<float> obs(256);
  FrameToObs(frame, obs);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(obs[static_cast<std::size_t>(i)], static_cast<float>(i) / 255.0f);
  EXPECT_EQ(obs[0], 0.0f);
  EXPECT_EQ(obs[255], 1.0f);
}

// What a pixel agent sees of env: its RenderObservationInto.
cv::Mat Observed(const Env& env) {
  cv::Mat out;
  env.RenderObservationInto(out);
  return out;
}

// --- PixelObservation -----------------------------------------------------------------

TEST(PixelObservation, ObservesTheRenderedFrame) {
  PixelObservation env(std::make_unique<ScriptedEnv>(), ScriptedEnv::kHeight);
  EXPECT_EQ(env.spec().id, "Pixels(Scripted-v0)");
  EXPECT_EQ(env.observation_space().shape, (std::vector<int>{1, 6, 6}));
  std::vector<float> obs = testing::ObsBuffer(env);
  env.Reset(1, obs);
  env.Step(Act(0), obs);
  // 8 x 6 -> 6 x 6: the left third of the outputs only sees the left half
  EXPECT_EQ(obs[0], Px(ScriptedEnv::Left(1)));
  EXPECT_EQ(obs[5], Px(ScriptedEnv::Right(1)));
  EXPECT_EQ(env.frame().at<uint8_t>(0, 0), ScriptedEnv::Left(1));
  std::vector<float> wrong(5);
  EXPECT_THROW(env.Step(Act(0), wrong), InternalError);
  EXPECT_THROW(PixelObservation(std::make_unique<ScriptedEnv>(), 0), InputError);
}

// --- ActionRepeat ---------------------------------------------------------------------

TEST(PixelActionRepeat, SumsRewardsAndMaxPoolsTheLastTwoFrames) {
  ScriptedEnv* inner = nullptr;
  ActionRepeat env(Keep(std::make_unique<ScriptedEnv>(std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8}), inner), 4);
  std::vector<float> obs(1);
  env.Reset(1, obs);
  cv::Mat frame = Observed(env);
  EXPECT_EQ(frame.at<cv::Vec3b>(0, 0)[0], ScriptedEnv::Left(0)) << "after reset: the first frame";
  StepResult r = env.Step(Act(2), obs);
  EXPECT_EQ(r.reward, 1 + 2 + 3 + 4);
  EXPECT_EQ(inner->steps(), 4);
  EXPECT_EQ(inner->action_count(2), 4);
  EXPECT_EQ(obs[0], 4.0f) << "the observation after the last inner step";
  r = env.Step(Act(1), obs);
  EXPECT_EQ(r.reward, 5 + 6 + 7 + 8);
  EXPECT_FALSE(r.done());
  // frames 7 and 8: the left half grows with t, the right half shrinks
  frame = Observed(env);
  ASSERT_EQ(frame.type(), CV_8UC3);
  EXPECT_EQ(frame.at<cv::Vec3b>(0, 0), cv::Vec3b(80, 80, 80));
  EXPECT_EQ(frame.at<cv::Vec3b>(0, 7), cv::Vec3b(130, 130, 130));
  EXPECT_EQ(env.Render().at<cv::Vec3b>(0, 7)[0], ScriptedEnv::Right(8)) << "Render is the inner, unpooled view";
  cv::Mat into;
  env.RenderInto(into);
  EXPECT_EQ(into.at<cv::Vec3b>(0, 7)[0], ScriptedEnv::Right(8));
  // without pooling, the last frame
  ActionRepeat plain(std::make_unique<ScriptedEnv>(), 4, /*max_pool=*/false);
  plain.Reset(1, obs);
  plain.Step(Act(0), obs);
  EXPECT_EQ(Observed(plain).at<cv::Vec3b>(0, 7)[0], ScriptedEnv::Right(4));
  EXPECT_THROW(ActionRepeat(std::make_unique<ScriptedEnv>(), 0), InputError);
}

TEST(PixelActionRepeat, StopsAtTheEpisodeEnd) {
  ScriptedEnv* inner = nullptr;
  ActionRepeat env(Keep(std::make_unique<ScriptedEnv>(std::vector<double>{1.0}, 6), inner), 4);
  std::vector<float> obs(1);
  env.Reset(1, obs);
  EXPECT_FALSE(env.Step(Act(0), obs).done());
  const StepResult r = env.Step(Act(0), obs);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, 2.0) << "two inner steps, then the end";
  EXPECT_EQ(inner->steps(), 6);
  EXPECT_EQ(Observed(env).at<cv::Vec3b>(0, 7)[0], ScriptedEnv::Right(6)) << "the last frame alone";
  EXPECT_THROW(env.Step(Act(0), obs), InternalError);
  // a truncation inside the repeat ends it too
  ActionRepeat limited(std::make_unique<TimeLimit>(std::make_unique<ScriptedEnv>(), 5), 4);
  limited.Reset(1, obs);
  EXPECT_FALSE(limited.Step(Act(0), obs).done());
  const StepResult t = limited.Step(Act(0), obs);
  EXPECT_TRUE(t.truncated);
  EXPECT_FALSE(t.terminated);
  EXPECT_EQ(t.reward, 1.0);
}

// --- FrameStack -----------------------------------------------------------------------

TEST(PixelFrameStack, OldestFirstAndResetFillsEverySlot) {
  // frames at the render's height, so each frame's left column is exactly Left(t)
  FrameStack env(std::make_unique<PixelObservation>(std::make_unique<ScriptedEnv>(), ScriptedEnv::kHeight), 4);
  EXPECT_EQ(env.observation_space().shape, (std::vector<int>{4, 6, 6}));
  std::vector<float> obs = testing::ObsBuffer(env);
  const std::size_t plane = 36;
  auto left = [&](int slot) { return obs[static_cast<std::size_t>(slot) * plane]; };
  env.Reset(1, obs);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(left(i), Px(ScriptedEnv::Left(0))) << "slot " << i;
  env.Step(Act(0), obs);
  env.Step(Act(0), obs);
  EXPECT_EQ(left(0), Px(ScriptedEnv::Left(0)));
  EXPECT_EQ(left(1), Px(ScriptedEnv::Left(0)));
  EXPECT_EQ(left(2), Px(ScriptedEnv::Left(1)));
  EXPECT_EQ(left(3), Px(ScriptedEnv::Left(2)));
  for (int t = 3; t <= 9; ++t) env.Step(Act(0), obs);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(left(i), Px(ScriptedEnv::Left(6 + i))) << "slot " << i;
    EXPECT_EQ(env.frame(i).at<uint8_t>(0, 0), ScriptedEnv::Left(6 + i));
  }
  // a new episode forgets the old frames
  env.Reset(std::nullopt, obs);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(left(i), Px(ScriptedEnv::Left(0))) << "slot " << i;
  EXPECT_THROW(FrameStack(std::make_unique<PixelObservation>(std::make_unique<ScriptedEnv>()), 0), InputError);
}

// --- ClipReward -----------------------------------------------------------------------

TEST(PixelClipReward, ClipsToTheSignAndKeepsTheRawReward) {
  const std::vector<double> rewards = {2.5, -0.25, 0.0, 1.0, -7.0};
  ClipReward env(std::make_unique<ScriptedEnv>(rewards));
  std::vector<float> obs(1);
  env.Reset(1, obs);
  EXPECT_EQ(env.last_raw_reward(), 0.0);
  const double clipped[] = {1.0, -1.0, 0.0, 1.0, -1.0};
  for (std::size_t i = 0; i < rewards.size(); ++i) {
    const StepResult r = env.Step(Act(0), obs);
    EXPECT_EQ(r.reward, clipped[i]);
    EXPECT_EQ(env.last_raw_reward(), rewards[i]);
    EXPECT_EQ(RawReward(env, r), rewards[i]);
  }
  // an env without clipping reports its reward as it is
  ScriptedEnv plain(rewards);
  plain.Reset(1, obs);
  EXPECT_EQ(RawReward(plain, plain.Step(Act(0), obs)), 2.5);
}

TEST(PixelClipReward, ScalesAfterClippingAndLogsTheEnvsOwnReward) {
  const std::vector<double> rewards = {2.5, -0.25, 0.0, 1.0, -7.0};
  ClipReward scaled(std::make_unique<ScriptedEnv>(rewards), /*sign=*/false, 0.1);
  ClipReward both(std::make_unique<ScriptedEnv>(rewards), /*sign=*/true, 0.5);
  std::vector<float> obs(1);
  scaled.Reset(1, obs);
  both.Reset(1, obs);
  const double clipped[] = {1.0, -1.0, 0.0, 1.0, -1.0};
  for (std::size_t i = 0; i < rewards.size(); ++i) {
    const StepResult r = scaled.Step(Act(0), obs);
    EXPECT_DOUBLE_EQ(r.reward, 0.1 * rewards[i]);
    EXPECT_EQ(RawReward(scaled, r), rewards[i]);
    const StepResult c = both.Step(Act(0), obs);
    EXPECT_EQ(c.reward, 0.5 * clipped[i]);
    EXPECT_EQ(RawReward(both, c), rewards[i]);
  }
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
    EXPECT_THROW(ClipReward(std::make_unique<ScriptedEnv>(rewards), false, bad), InputError) << bad;
  }
  PixelOptions o;
  o.reward_scale = -2.0;
  try {
    MakePixelEnv("CartPole-v1", o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reward_scale"), std::string::npos) << e.what();
  }
}

// --- NoopReset ------------------------------------------------------------------------

TEST(PixelNoopReset, CountWithinBoundsAndDeterministicPerSeed) {
  ScriptedEnv* inner = nullptr;
  NoopReset env(Keep(std::make_unique<ScriptedEnv>(), inner), 30, Act(2));
  std::vector<float> obs(1);
  const uint64_t base = testing::TestSeed(21);
  int lo = 1000, hi = 0;
  double sum = 0.0;
  std::vector<int> counts;
  constexpr int kSeeds = 3000;
  for (int s = 0; s < kSeeds; ++s) {
    const long before = inner->steps();
    env.Reset(base + static_cast<uint64_t>(s), obs);
    const int n = env.last_noops();
    EXPECT_EQ(inner->steps() - before, n);
    EXPECT_EQ(obs[0], static_cast<float>(n)) << "the observation after the no-ops";
    EXPECT_EQ(inner->last_action(), 2);
    lo = std::min(lo, n);
    hi = std::max(hi, n);
    sum += n;
    counts.push_back(n);
  }
  EXPECT_EQ(inner->action_count(2), inner->steps()) << "only the no-op was stepped";
  EXPECT_EQ(lo, 1);
  EXPECT_EQ(hi, 30);
  EXPECT_NEAR(sum / kSeeds, 15.5, 0.5);  // U{1..30}: mean 15.5, sd of the mean 0.16
  // the same seeds again give the same counts
  for (int s = 0; s < 50; ++s) {
    env.Reset(base + static_cast<uint64_t>(s), obs);
    EXPECT_EQ(env.last_noops(), counts[static_cast<std::size_t>(s)]);
  }
  EXPECT_THROW(NoopReset(std::make_unique<ScriptedEnv>(), 0, Act(0)), InputError);
  EXPECT_THROW(NoopReset(std::make_unique<ScriptedEnv>(), 30, Act(3)), InputError);
}

TEST(PixelNoopReset, EpisodeEndingDuringTheNoopsIsReset) {
  ScriptedEnv* inner = nullptr;
  NoopReset env(Keep(std::make_unique<ScriptedEnv>(std::vector<double>{1.0}, 3), inner), 30, Act(0));
  std::vector<float> obs(1);
  for (int s = 0; s < 100; ++s) {
    env.Reset(static_cast<uint64_t>(s), obs);
    const int n = env.last_noops();
    EXPECT_EQ(inner->t(), n % 3) << "steps since the last inner reset";
    EXPECT_FALSE(env.Step(Act(1), obs).done() && n % 3 != 2);
  }
}

// --- StickyActions --------------------------------------------------------------------

TEST(PixelStickyActions, RepeatsWithTheGivenProbability) {
  ScriptedEnv* inner = nullptr;
  constexpr double kP = 0.25;
  StickyActions env(Keep(std::make_unique<ScriptedEnv>(), inner), kP);
  std::vector<float> obs(1);
  env.Reset(testing::TestSeed(31), obs);
  constexpr int kSteps = 20000;
  int repeated = 0, previous = -1;
  for (int t = 0; t < kSteps; ++t) {
    const int requested = t % 2;  // always differs from the previous request
    env.Step(Act(requested), obs);
    if (t == 0) {
      EXPECT_FALSE(env.last_repeated()) << "the first step takes the requested action";
    }
    if (env.last_repeated()) {
      ++repeated;
      EXPECT_EQ(inner->last_action(), previous);
    } else {
      EXPECT_EQ(inner->last_action(), requested);
    }
    previous = inner->last_action();
  }
  // binomial(20000, 0.25): sd of the fraction 0.0031; 5 sd
  EXPECT_NEAR(static_cast<double>(repeated) / kSteps, kP, 0.0155);
  // never with p = 0; a bad request is refused even when it would not be executed
  StickyActions never(std::make_unique<ScriptedEnv>(), 0.0);
  never.Reset(1, obs);
  for (int t = 0; t < 100; ++t) {
    never.Step(Act(t % 3), obs);
    EXPECT_FALSE(never.last_repeated());
  }
  EXPECT_THROW(env.Step(Act(5), obs), InputError);
  EXPECT_THROW(StickyActions(std::make_unique<ScriptedEnv>(), 1.0), InputError);
  EXPECT_THROW(StickyActions(std::make_unique<ScriptedEnv>(), -0.1), InputError);
}

TEST(PixelStickyActions, SameSeedSameRepeats) {
  auto run = [](uint64_t seed) {
    StickyActions env(std::make_unique<ScriptedEnv>(), 0.5);
    std::vector<float> obs(1);
    env.Reset(seed, obs);
    std::vector<bool> repeats;
    for (int t = 0; t < 200; ++t) {
      env.Step(Act(t % 3), obs);
      repeats.push_back(env.last_repeated());
    }
    return repeats;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

// --- the whole chain ------------------------------------------------------------------

TEST(PixelEnv, ShapeBoundsAndSpec) {
  const std::unique_ptr<Env> env = MakePixelEnv("CartPole-v1");
  EXPECT_EQ(env->spec().id, "Pixels(CartPole-v1)");
  const Space& space = env->observation_space();
  EXPECT_EQ(space.shape, (std::vector<int>{4, 84, 84}));
  EXPECT_EQ(space.Size(), 4 * 84 * 84);
  EXPECT_EQ(*std::min_element(space.low.begin(), space.low.end()), 0.0f);
  EXPECT_EQ(*std::max_element(space.high.begin(), space.high.end()), 1.0f);
  EXPECT_EQ(env->action_space().n, 2);
  EXPECT_NE(dynamic_cast<ClipReward*>(env.get()), nullptr);
  std::vector<float> obs = testing::ObsBuffer(*env);
  env->Reset(testing::TestSeed(41), obs);
  Rng rng(testing::TestSeed(42));
  std::vector<float> values;
  float lo = 1.0f, hi = 0.0f;
  for (int t = 0; t < 200; ++t) {
    const StepResult r = env->Step(testing::RandomAction(env->action_space(), rng, values), obs);
    ASSERT_TRUE(space.Contains(obs)) << "step " << t;
    lo = std::min(lo, *std::min_element(obs.begin(), obs.end()));
    hi = std::max(hi, *std::max_element(obs.begin(), obs.end()));
    EXPECT_EQ(r.reward, 1.0);
    EXPECT_LE(RawReward(*env, r), 4.0);
    if (r.done()) env->Reset(std::nullopt, obs);
  }
  EXPECT_LT(lo, 0.1f) << "the cart is dark";
  EXPECT_EQ(hi, 1.0f) << "the background is white";
  // the state headers name every layer
  const std::vector<uint8_t> state = env->SaveState();
  const std::string bytes(state.begin(), state.end());
  for (const char* layer : {"ClipReward(Pixels(CartPole-v1))", "FrameStack(Pixels(CartPole-v1))", "Pixels(CartPole-v1)",
                            "ActionRepeat(CartPole-v1)", "TimeLimit(CartPole-v1)"}) {
    EXPECT_NE(bytes.find(layer), std::string::npos) << layer;
  }
}

TEST(PixelEnv, EveryStageCanBeTurnedOff) {
  PixelOptions o;
  o.size = 42;
  o.action_repeat = 1;
  o.frame_stack = 1;
  o.clip_reward = false;
  o.noop_max = 0;
  const std::unique_ptr<Env> env = MakePixelEnv("LunarLander-v3", o);
  EXPECT_EQ(env->observation_space().shape, (std::vector<int>{1, 42, 42}));
  auto* pixels = dynamic_cast<PixelObservation*>(env.get());
  ASSERT_NE(pixels, nullptr);
  EXPECT_NE(dynamic_cast<TimeLimit*>(&pixels->inner()), nullptr) << "straight onto the base env";
  // the defaults on LunarLander include the no-ops; sticky actions are opt-in
  o = PixelOptions{};
  o.sticky_actions = 0.25;
  const std::unique_ptr<Env> full = MakePixelEnv("LunarLander-v3", o);
  const std::vector<uint8_t> state = full->SaveState();
  const std::string bytes(state.begin(), state.end());
  EXPECT_NE(bytes.find("NoopReset(LunarLander-v3)"), std::string::npos);
  EXPECT_NE(bytes.find("StickyActions(LunarLander-v3)"), std::string::npos);
}

TEST(PixelEnv, InvalidOptionsNameTheField) {
  auto expect_error = [](const PixelOptions& o, const std::string& field) {
    try {
      MakePixelEnv("CartPole-v1", o);
      ADD_FAILURE() << "expected InputError for " << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_error({.size = 0}, "size");
  expect_error({.size = 5000}, "size");
  expect_error({.action_repeat = 0}, "action_repeat");
  expect_error({.frame_stack = 0}, "frame_stack");
  expect_error({.noop_max = -1}, "noop_max");
  expect_error({.sticky_actions = 1.0}, "sticky_actions");
  expect_error({.sticky_actions = std::nan("")}, "sticky_actions");
  expect_error({.max_episode_steps = -3}, "max_episode_steps");
  EXPECT_THROW(MakePixelEnv("CartPol-v1"), InputError);
}

TEST(PixelEnv, DeterministicPerSeed) {
  auto run = [](uint64_t seed) {
    PixelOptions o;
    o.sticky_actions = 0.25;
    const std::unique_ptr<Env> env = MakePixelEnv("LunarLander-v3", o);
    std::vector<float> obs = testing::ObsBuffer(*env);
    env->Reset(seed, obs);
    Rng actions(7);
    return testing::RunRandom(*env, actions, 30);
  };
  const uint64_t seed = testing::TestSeed(51);
  EXPECT_TRUE(run(seed) == run(seed));
  EXPECT_FALSE(run(seed) == run(seed + 1));
}

// Steps `env` `warmup` random steps, saves, steps 100 more; a fresh env restored from the
// saved bytes must give the same 100 steps (observation bytes, rewards, flags, raw
// rewards) and the same render.
void ExpectRestoreContinues(const std::string& id, const PixelOptions& o, uint64_t seed) {
  SCOPED_TRACE(id);
  const std::unique_ptr<Env> a = MakePixelEnv(id, o);
  std::vector<float> obs = testing::ObsBuffer(*a);
  a->Reset(seed, obs);
  Rng actions(seed + 1);
  testing::RunRandom(*a, actions, 23);
  const std::vector<uint8_t> state = a->SaveState();
  const Rng::State action_state = actions.state();

  struct Step {
    std::vector<float> obs;
    double reward, raw;
    bool terminated, truncated;
    bool operator==(const Step&) const = default;
  };
  auto run = [](Env& env, Rng& rng) {
    std::vector<Step> out;
    std::vector<float> o(static_cast<std::size_t>(env.observation_space().Size())), values;
    for (int t = 0; t < 100; ++t) {
      const StepResult r = env.Step(testing::RandomAction(env.action_space(), rng, values), o);
      out.push_back({o, r.reward, RawReward(env, r), r.terminated, r.truncated});
      if (r.done()) {
        env.Reset(std::nullopt, o);
        out.push_back({o, 0.0, 0.0, false, false});
      }
    }
    return out;
  };
  const std::unique_ptr<Env> b = MakePixelEnv(id, o);
  b->RestoreState(state);
  EXPECT_EQ(cv::norm(Observed(*a), Observed(*b), cv::NORM_L1), 0.0) << "the pooled frame is restored";
  const std::vector<Step> first = run(*a, actions);
  Rng replay;
  replay.set_state(action_state);
  const std::vector<Step> second = run(*b, replay);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) ASSERT_TRUE(first[i] == second[i]) << "step " << i;
  EXPECT_EQ(a->SaveState(), b->SaveState());
}

TEST(PixelEnv, RestoredChainContinuesIdentically) {
  PixelOptions o;
  o.sticky_actions = 0.25;  // its RNG and previous action are part of the state too
  ExpectRestoreContinues("CartPole-v1", o, testing::TestSeed(61));
  ExpectRestoreContinues("LunarLander-v3", o, testing::TestSeed(62));
  ExpectRestoreContinues("CartPole-v1", PixelOptions{}, testing::TestSeed(63));
}

TEST(PixelEnv, RestoreRejectsAnotherConfiguration) {
  const std::unique_ptr<Env> a = MakePixelEnv("CartPole-v1");
  std::vector<float> obs = testing::ObsBuffer(*a);
  a->Reset(1, obs);
  a->Step(Act(0), obs);
  const std::vector<uint8_t> state = a->SaveState();
  EXPECT_THROW(MakePixelEnv("CartPole-v1", {.frame_stack = 3})->RestoreState(state), InputError);
  EXPECT_THROW(MakePixelEnv("CartPole-v1", {.size = 64})->RestoreState(state), InputError);
  EXPECT_THROW(MakePixelEnv("CartPole-v1", {.action_repeat = 2})->RestoreState(state), InputError);
  EXPECT_THROW(MakePixelEnv("LunarLander-v3")->RestoreState(state), InputError);
  std::vector<uint8_t> cut(state.begin(), state.end() - 1);
  EXPECT_THROW(MakePixelEnv("CartPole-v1")->RestoreState(cut), InputError);
  // a failed restore changes nothing
  const std::unique_ptr<Env> b = MakePixelEnv("CartPole-v1");
  b->Reset(2, obs);
  const std::vector<uint8_t> before = b->SaveState();
  EXPECT_THROW(b->RestoreState(cut), InputError);
  EXPECT_EQ(b->SaveState(), before);
}

#ifdef ASYNCRL_PIXELS_COUNT_MALLOC
// Allocations of `steps` random steps of `env` (already Reset and warmed up), resets at
// episode ends included: {all, of 4 KiB or more}.
std::pair<long, long> CountAllocations(Env& env, int steps) {
  std::vector<float> obs = testing::ObsBuffer(env);
  std::vector<float> values;
  Rng rng(3);
  const long all = g_mallocs.load(), large = g_large_mallocs.load();
  for (int t = 0; t < steps; ++t) {
    if (env.Step(testing::RandomAction(env.action_space(), rng, values), obs).done()) env.Reset(std::nullopt, obs);
  }
  return {g_mallocs.load() - all, g_large_mallocs.load() - large};
}

void WarmUp(Env& env) {
  std::vector<float> obs = testing::ObsBuffer(env);
  env.Reset(1, obs);
  for (int t = 0; t < 3; ++t) env.Step(Act(1), obs);
  env.Reset(std::nullopt, obs);
}

TEST(PixelAllocations, NoneInStepOrResetOfTheWrappers) {
  {
    const long before = g_mallocs.load();
    std::vector<int> v(3);
    cv::Mat m(100, 100, CV_8UC3);
    // at least the vector, the cv::Mat's header block (operator new) and its pixels
    // (fastMalloc); OpenCV builds differ in extra bookkeeping allocations
    EXPECT_GE(g_mallocs.load() - before, 3) << "the counter sees operator new and cv::Mat";
  }
  // every wrapper, over an env that draws in place
  std::unique_ptr<Env> env = std::make_unique<ScriptedEnv>(std::vector<double>{1.0, -2.0}, 37);
  env = std::make_unique<StickyActions>(std::move(env), 0.25);
  env = std::make_unique<NoopReset>(std::move(env), 30, Act(0));
  env = std::make_unique<ActionRepeat>(std::move(env), 4);
  env = std::make_unique<FrameStack>(std::make_unique<PixelObservation>(std::move(env), 4), 4);
  env = std::make_unique<ClipReward>(std::move(env));
  WarmUp(*env);
  EXPECT_EQ(CountAllocations(*env, 2000).first, 0);
}

TEST(PixelAllocations, NoFrameBuffersInStepOfCartPole) {
  const std::unique_ptr<Env> env = MakePixelEnv("CartPole-v1", {.sticky_actions = 0.25});
  WarmUp(*env);
  const auto [all, large] = CountAllocations(*env, 1000);
  EXPECT_EQ(large, 0) << "frames are drawn and preprocessed in preallocated buffers";
  // what is left is OpenCV's antialiased circle (the axle), a few small vectors a render
  std::cout << "[ info     ] " << all << " small allocations in 1000 steps\n";
}
#endif

}  // namespace
}  // namespace asyncrl::env
