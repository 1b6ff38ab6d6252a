// A small env for the plugin tests: a walk on a chain of 10 cells (action 0 right, 1 left),
// seeded start cell and phase (observed as cell + phase), reward 1 at the right end
// (terminated). `broken`: unseeded resets take their start from a counter
// shared by every instance, not from the env's own RNG (a non-deterministic reset).
#pragma once

#include <asyncrl/env/env.h>
#include <asyncrl/env/state_io.h>
#include <asyncrl/util/error.h>
#include <asyncrl/util/rng.h>

#include <atomic>
#include <opencv2/core.hpp>

namespace test_plugins {

class ChainEnv final : public asyncrl::env::Env {
 public:
  static asyncrl::env::EnvSpec MakeSpec(const std::string& id) {
    return {.id = id,
            .max_episode_steps = 40,
            .reward_threshold = 0.5,
            .has_reward_threshold = true,
            .render_fps = 10.0,
            .render_height = 20,
            .render_width = 200};
  }
  explicit ChainEnv(std::string id, bool broken = false) : spec_(MakeSpec(id)), broken_(broken) {}

  const asyncrl::env::EnvSpec& spec() const override { return spec_; }
  const asyncrl::env::Space& observation_space() const override { return obs_space_; }
  const asyncrl::env::Space& action_space() const override { return action_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override {
    if (seed) rng_.Seed(*seed);
    if (broken_ && !seed) {
      const int n = counter_++;
      cell_ = n % 5;
      phase_ = 0.1f * static_cast<float>(n % 5);
    } else {
      cell_ = static_cast<int>(rng_.Below(5));
      phase_ = static_cast<float>(rng_.Uniform(0.0, 0.5));
    }
    done_ = false;
    obs[0] = static_cast<float>(cell_) + phase_;
  }
  asyncrl::env::StepResult Step(const asyncrl::env::Action& action, std::span<float> obs) override {
    if (done_) throw asyncrl::InternalError(spec_.id + ": Step after the end");
    if (action.index < 0 || action.index > 1) {
      throw asyncrl::InputError(asyncrl::Format("action ", action.index, " is not in ", action_space_.ToString()));
    }
    cell_ = std::max(0, cell_ + (action.index == 0 ? 1 : -1));  // 0: right, 1: left
    done_ = cell_ == 9;
    obs[0] = static_cast<float>(cell_) + phase_;
    return {.reward = done_ ? 1.0 : 0.0, .terminated = done_};
  }
  cv::Mat Render() const override {
    cv::Mat image(20, 200, CV_8UC3, cv::Scalar(0, 0, 0));
    image.colRange(cell_ * 20, cell_ * 20 + 20).setTo(cv::Scalar(255, 255, 255));
    return image;
  }
  std::vector<uint8_t> SaveState() const override {
    asyncrl::env::StateWriter w(spec_.id, 1);
    w.payload().WriteU32(static_cast<uint32_t>(cell_));
    w.payload().WriteBool(done_);
    w.payload().WriteF32(phase_);
    asyncrl::env::WriteRng(w.payload(), rng_);
    return w.Finish();
  }
  void RestoreState(std::span<const uint8_t> bytes) override {
    asyncrl::ByteReader r = asyncrl::env::OpenState(bytes, spec_.id, 1);
    const uint32_t cell = r.ReadU32();
    if (cell > 9) r.Fail("cell out of range");
    const bool done = r.ReadBool();
    const float phase = r.ReadF32();
    if (!(phase >= 0.0f && phase <= 0.5f)) r.Fail("phase out of range");
    const asyncrl::Rng::State rng = asyncrl::env::ReadRng(r);
    r.ExpectEnd();
    cell_ = static_cast<int>(cell);
    done_ = done;
    phase_ = phase;
    rng_.set_state(rng);
  }

 private:
  static inline std::atomic<int> counter_{0};
  asyncrl::env::EnvSpec spec_;
  asyncrl::env::Space obs_space_ = asyncrl::env::Space::Box({1}, {0.0f}, {9.5f});
  asyncrl::env::Space action_space_ = asyncrl::env::Space::Discrete(2);
  asyncrl::Rng rng_;
  int cell_ = 0;
  float phase_ = 0.0f;
  bool done_ = true;
  bool broken_ = false;
};

}  // namespace test_plugins
