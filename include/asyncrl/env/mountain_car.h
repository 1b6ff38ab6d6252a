// MountainCar-v0 as in Gymnasium (gymnasium/envs/classic_control/mountain_car.py): an
// underpowered car in a valley must rock back and forth to reach the flag. Moore (1990).
//
// Observation Box(2) float32 [position, velocity]; action Discrete(3): accelerate left,
// none, right. Reward -1 every step. Terminated when position >= 0.5 with velocity >= 0.
// Make wraps it in a TimeLimit of 200 steps.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

class MountainCar final : public Env {
 public:
  static constexpr double kMinPosition = -1.2;
  static constexpr double kMaxPosition = 0.6;
  static constexpr double kMaxSpeed = 0.07;
  static constexpr double kGoalPosition = 0.5;
  static constexpr double kGoalVelocity = 0.0;
  static constexpr double kForce = 0.001;
  static constexpr double kGravity = 0.0025;
  static constexpr double kResetLow = -0.6;  // reset position ~ U(-0.6, -0.4), velocity 0
  static constexpr double kResetHigh = -0.4;
  static constexpr uint32_t kStateVersion = 1;
  static constexpr std::size_t kObsSize = 2;  // floats per observation
  static constexpr int kNumActions = 3;

  struct State {
    double position = 0.0;
    double velocity = 0.0;
  };

  // id MountainCar-v0, max_episode_steps 200, reward_threshold -110.
  static const EnvSpec& Spec();

  MountainCar();

  const EnvSpec& spec() const override { return Spec(); }
  const Space& observation_space() const override;
  const Space& action_space() const override;
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  cv::Mat Render() const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // The physics state. set_state starts an episode from s without touching the RNG;
  // s must lie within the position and speed limits.
  const State& state() const { return state_; }
  void set_state(const State& s);
  // Writes the observation of the current state (2 floats).
  void Observe(std::span<float> obs) const;

 private:
  State state_;
  Rng rng_;
  bool needs_reset_ = true;
};

}  // namespace asyncrl::env
