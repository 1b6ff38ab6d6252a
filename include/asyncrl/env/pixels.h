// Pixel observations of any env that renders, preprocessed as in DQN and A3C on Atari
// (Mnih et al. 2015, 2016) with the evaluation protocol of Machado et al. (2018).
//
// Each stage is a wrapper Env owning its inner env; MakePixelEnv composes them in the
// conventional order (reference: baselines' wrap_deepmind, Gymnasium's AtariPreprocessing):
//
//   Make(id) (with its TimeLimit, counted in raw steps)
//     -> StickyActions(p)        per raw step, as ALE does inside its frame loop
//     -> NoopReset(noop_max)     U{1..noop_max} no-op raw steps after every reset
//     -> ActionRepeat(k)         k raw steps per agent step, rewards summed, max-pool
//     -> PixelObservation(size)  grayscale, INTER_AREA resize of the (pooled) render
//     -> FrameStack(n)           the last n frames, oldest first
//     -> ClipReward              reward -> sign(reward), raw reward kept for logging
//
// Frames are uint8 (CV_8UC1, size x size) inside the wrappers; they become floats only in
// FrameToObs, the one place where a frame turns into an observation (x / 255, in [0, 1]).
// Observations are CHW: Box({n, size, size}, low 0, high 1).
//
// Rendering happens inside Step, so an env's Render must be a pure function of its state.
// The wrappers allocate nothing in Step or Reset once the first Reset has sized their
// buffers; the base env renders through RenderInto, so one that draws in place (CartPole)
// needs no frame buffer either (OpenCV's antialiased drawing still takes small blocks).
//
// Episode returns for logging are the sums of RawReward, not of the clipped rewards. The
// rewards of NoopReset's steps are dropped. Threads: OpenCV may run cvtColor on its own
// thread pool; a trainer with one env per worker thread wants cv::setNumThreads(1).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

// Writes a continuous CV_8UC1 frame as floats frame / 255 (row-major) into obs, which
// holds frame.total() floats. A later uint8 observation path replaces only this.
void FrameToObs(const cv::Mat& frame, std::span<float> obs);

// cv::INTER_AREA downscaling of CV_8UC1 images with its tables and buffers kept between
// calls (cv::resize rebuilds its tables on the heap every call). Each output pixel is the
// mean of the source area it covers, partly covered source pixels weighted by the covered
// fraction, with OpenCV's weights (computeResizeAreaTab). They are applied in float,
// vertically and then horizontally, each pass as axpys over contiguous rows (the vertical
// sums are transposed in between); OpenCV goes horizontally first, so the two agree to
// +-1 at the rare pixels whose value lies within float rounding of a half. An upscale in
// either direction is handed to cv::resize (which allocates).
class AreaResizer {
 public:
  // Resizes src into dst (made CV_8UC1 of `size`). Allocates only when the sizes differ
  // from the previous call.
  void Run(const cv::Mat& src, cv::Mat& dst, cv::Size size);

 private:
  // The weights of one axis: destination pixel d takes source pixels src[k] with weight
  // weight[k] for k in [begin[d], begin[d + 1]).
  struct Axis {
    std::vector<int> begin, src;
    std::vector<float> weight;
  };
  static void Prepare(int src_size, int dst_size, Axis& axis);

  cv::Size src_size_, dst_size_;
  Axis x_, y_;
  cv::Mat rows_;     // CV_32F, dst rows x src cols: the vertical sums
  cv::Mat columns_;  // CV_32F, src cols x dst rows: rows_ transposed
  cv::Mat out_t_;    // CV_32F, dst cols x dst rows: the result, transposed
};

// The frame of an RGB render: cv::COLOR_RGB2GRAY (0.299 R + 0.587 G + 0.114 B, OpenCV's
// fixed-point rounding), then an INTER_AREA resize to size x size (AreaResizer). Keeps
// its buffers, so a steady stream of same-sized renders does not allocate.
class FramePreprocessor {
 public:
  // size >= 1.
  explicit FramePreprocessor(int size) : size_(size) {}
  // `rgb` is CV_8UC3 in RGB order; `out` becomes CV_8UC1 size x size.
  void Run(const cv::Mat& rgb, cv::Mat& out);
  int size() const { return size_; }

 private:
  int size_;
  cv::Mat gray_;
  AreaResizer resizer_;
};

// With probability p the action executed is the previous executed one instead of the one
// requested (Machado et al. 2018, "sticky actions"); one draw per step. The first step
// after a Reset always executes the requested action. The RNG is this wrapper's own,
// reseeded from the Reset seed.
class StickyActions final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // 0 <= repeat_probability < 1 (InputError otherwise).
  StickyActions(std::unique_ptr<Env> inner, double repeat_probability);

  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  double repeat_probability() const { return p_; }
  // Whether the last Step executed the previous action instead of the requested one.
  bool last_repeated() const { return last_repeated_; }

 private:
  std::string state_name_;  // "StickyActions(<id>)"
  double p_;
  Rng rng_;
  bool has_previous_ = false;
  int previous_index_ = 0;
  std::vector<float> previous_values_;  // Box actions; sized once
  bool last_repeated_ = false;
};

// After every Reset, U{1..noop_max} steps of a no-op action (DQN's evaluation start
// states). An episode that ends during them is reset (without a seed) and the no-ops go
// on. The rewards of these steps are not reported to anyone. The RNG is this wrapper's
// own, reseeded from the Reset seed.
class NoopReset final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // noop_max >= 1; `noop` must be in the inner action space (InputError otherwise). Its
  // values are copied.
  NoopReset(std::unique_ptr<Env> inner, int noop_max, const Action& noop);

  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  int noop_max() const { return noop_max_; }
  // The number of no-op steps taken by the last Reset (0 before the first).
  int last_noops() const { return last_noops_; }

 private:
  std::string state_name_;  // "NoopReset(<id>)"
  int noop_max_;
  int noop_index_ = 0;
  std::vector<float> noop_values_;
  Rng rng_;
  int last_noops_ = 0;
};

// Each Step executes the action `repeat` times, summing the rewards, and stops early when
// the episode ends (terminated and truncated are those of the last inner step). The
// observation is the inner one after the last inner step. With max_pool,
// RenderObservationInto gives the element-wise max of the observation frames of the last
// two inner steps (removing Atari's flicker), or the last frame alone when the episode
// ended early or repeat is 1; after a Reset it is the first frame. Render stays the inner
// env's current full-size render (for videos).
class ActionRepeat final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // repeat >= 1 (InputError otherwise).
  ActionRepeat(std::unique_ptr<Env> inner, int repeat, bool max_pool = true);

  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  void RenderObservationInto(cv::Mat& out) const override;
  // Includes the pooled frame.
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  int repeat() const { return repeat_; }
  bool max_pool() const { return max_pool_; }

 private:
  std::string state_name_;  // "ActionRepeat(<id>)"
  int repeat_;
  bool max_pool_;
  // raw frames of the last two inner steps, [1] the newest; pooled_ of them are valid
  cv::Mat raw_[2];
  int pooled_ = 0;
};

// Replaces the observation by the preprocessed observation render of the inner env
// (RenderObservationInto, then FramePreprocessor):
// Box({1, size, size}, 0, 1). The spec id becomes "Pixels(<inner id>)"; Render is the
// inner, full-resolution render.
class PixelObservation final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // size >= 1 (InputError otherwise).
  explicit PixelObservation(std::unique_ptr<Env> inner, int size = 84);

  const EnvSpec& spec() const override { return spec_; }
  const Space& observation_space() const override { return observation_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  // Includes the current frame.
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // Reset and Step without writing an observation: they only update frame(). For
  // wrappers that consume frames (FrameStack).
  void ResetFrame(std::optional<uint64_t> seed);
  StepResult StepFrame(const Action& action);

  int size() const { return size_; }
  // The current frame: CV_8UC1, size x size, continuous (zeros before the first Reset).
  const cv::Mat& frame() const { return frame_; }

 private:
  void Capture();

  EnvSpec spec_;
  Space observation_space_;
  int size_;
  std::vector<float> inner_obs_;  // the inner observation, unused
  FramePreprocessor preprocessor_;
  cv::Mat rgb_, frame_;  // the render, the frame made of it
};

// The last `stack` frames of a PixelObservation as one observation, oldest first:
// Box({stack, size, size}, 0, 1). Reset fills every slot with the first frame.
class FrameStack final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // stack >= 1 (InputError otherwise).
  FrameStack(std::unique_ptr<PixelObservation> inner, int stack);

  const Space& observation_space() const override { return observation_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  // Includes the stacked frames.
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  int stack() const { return stack_; }
  // Frame i of the current observation, 0 the oldest (a view into the stack).
  cv::Mat frame(int i) const;
  PixelObservation& inner() { return *pixels_; }

 private:
  void Push();
  void WriteObs(std::span<float> obs) const;

  PixelObservation* pixels_;  // inner_, as the PixelObservation it is
  std::string state_name_;  // "FrameStack(<id>)"
  Space observation_space_;
  int stack_;
  int size_;
  cv::Mat frames_;  // stack_ slots of size x size, one below the other
  int newest_ = 0;  // slot of the newest frame
};

// The reward trained on: clipped to its sign, -1, 0 or +1 (Mnih et al. 2015) when `sign`,
// then multiplied by `scale`; episode returns are to be logged from the env's own reward,
// last_raw_reward() (or RawReward).
class ClipReward final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // scale > 0 (InputError otherwise).
  explicit ClipReward(std::unique_ptr<Env> inner, bool sign = true, double scale = 1.0);

  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // The unclipped reward of the last Step (0 after Reset).
  double last_raw_reward() const { return last_raw_reward_; }
  bool sign() const { return sign_; }
  double scale() const { return scale_; }

 private:
  std::string state_name_;  // "ClipReward(<id>)"
  bool sign_;
  double scale_;
  double last_raw_reward_ = 0.0;
};

// The unclipped reward of the step of `env` that returned `result`: last_raw_reward() when
// env is a ClipReward or a GuardedEnv around one (a worker's env), else result.reward. What
// episode returns are summed from.
double RawReward(const Env& env, const StepResult& result);

// The no-op action of a registered env (its spec's has_noop, noop_index, noop_values), or
// nullopt where it has none (CartPole-v1 always pushes). Box no-ops view storage that lives
// as long as the process. InputError for an unknown id.
std::optional<Action> NoopActionOf(const std::string& id);

// Every field has the Atari default and a value that turns its stage off.
struct PixelOptions {
  int size = 84;                // frame width and height in pixels, 1..1024
  int action_repeat = 4;        // raw steps per agent step, rewards summed (1: off)
  bool max_pool = true;         // observe the max of the last two raw frames of a repeat
  int frame_stack = 4;          // frames per observation, oldest first, 1..64 (1: off)
  bool clip_reward = true;      // train on sign(reward); raw rewards via RawReward (false: off)
  double reward_scale = 1.0;    // train on reward x this, after clipping, > 0 (1: off)
  int noop_max = 30;            // U{1..noop_max} no-ops after reset (0: off; none where the
                                // env has no no-op action, see NoopActionOf)
  double sticky_actions = 0.0;  // probability of repeating the previous raw action, [0, 1) (0: off)
  int max_episode_steps = 0;    // TimeLimit of the base env in raw steps (0: its registered default)
};

// Builds the chain described at the top of this file for a registered env id. Throws
// InputError for an unknown id or an invalid option (naming the field).
std::unique_ptr<Env> MakePixelEnv(const std::string& id, const PixelOptions& options = {});

}  // namespace asyncrl::env
