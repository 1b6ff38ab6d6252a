// CartPole-v1 as in Gymnasium (gymnasium/envs/classic_control/cartpole.py): a pole
// hinged on a cart that is pushed left or right with a fixed force. Barto, Sutton &
// Anderson (1983); equations from Florian (2007), integrated with explicit Euler.
//
// Observation Box(4) float32 [x, x_dot, theta, theta_dot] (the float cast of the double
// state); action Discrete(2): 0 pushes left, 1 right. Reward +1 every step, including
// the terminating one. Terminated when |x| > 2.4 or |theta| > 12 degrees (strict). The
// env itself never truncates: Make wraps it in a TimeLimit of 500 steps.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

class CartPole final : public Env {
 public:
  static constexpr double kGravity = 9.8;
  static constexpr double kMassCart = 1.0;
  static constexpr double kMassPole = 0.1;
  static constexpr double kTotalMass = kMassPole + kMassCart;
  static constexpr double kLength = 0.5;  // half the pole's length
  static constexpr double kPoleMassLength = kMassPole * kLength;
  static constexpr double kForceMag = 10.0;
  static constexpr double kTau = 0.02;  // seconds per step
  static constexpr double kThetaThreshold = 12 * 2 * 3.141592653589793 / 360;
  static constexpr double kXThreshold = 2.4;
  static constexpr double kResetBound = 0.05;  // reset state ~ U(-0.05, 0.05)^4
  static constexpr uint32_t kStateVersion = 1;
  static constexpr std::size_t kObsSize = 4;  // floats per observation
  static constexpr int kNumActions = 2;

  struct State {
    double x = 0.0;
    double x_dot = 0.0;
    double theta = 0.0;  // radians, 0 = upright, positive leans right
    double theta_dot = 0.0;
  };

  // id CartPole-v1, max_episode_steps 500, reward_threshold 475.
  static const EnvSpec& Spec();

  CartPole();

  const EnvSpec& spec() const override { return Spec(); }
  const Space& observation_space() const override;
  const Space& action_space() const override;
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  cv::Mat Render() const override;
  void RenderInto(cv::Mat& out) const override;  // draws in place
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // The physics state. set_state starts an episode from s (as if Reset had produced it)
  // without touching the RNG: for tests and tools.
  const State& state() const { return state_; }
  void set_state(const State& s);
  // Writes the observation of the current state (4 floats).
  void Observe(std::span<float> obs) const;

 private:
  State state_;
  Rng rng_;
  bool needs_reset_ = true;  // before the first Reset and after termination
};

}  // namespace asyncrl::env
