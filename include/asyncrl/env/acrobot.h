// Acrobot-v1 as in Gymnasium (gymnasium/envs/classic_control/acrobot.py): two links
// hanging from a fixed pivot, torque applied at the joint between them. Sutton (1996);
// the "book" dynamics of Sutton & Barto (1998), one RK4 step of 0.2 s per action.
//
// Observation Box(6) float32 [cos th1, sin th1, cos th2, sin th2, dth1, dth2]; action
// Discrete(3): torque -1, 0, +1. Reward -1 per step, 0 on the terminal step. Terminated
// when the free end is more than one link length above the pivot:
// -cos th1 - cos(th1 + th2) > 1. Make wraps it in a TimeLimit of 500 steps.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

class Acrobot final : public Env {
 public:
  static constexpr double kPi = 3.141592653589793;
  static constexpr double kDt = 0.2;
  static constexpr double kLinkLength1 = 1.0;
  static constexpr double kLinkLength2 = 1.0;
  static constexpr double kLinkMass1 = 1.0;
  static constexpr double kLinkMass2 = 1.0;
  static constexpr double kLinkComPos1 = 0.5;  // centre of mass along each link
  static constexpr double kLinkComPos2 = 0.5;
  static constexpr double kLinkMoi = 1.0;  // moment of inertia of either link
  static constexpr double kMaxVel1 = 4 * kPi;
  static constexpr double kMaxVel2 = 9 * kPi;
  static constexpr double kGravity = 9.8;
  static constexpr double kTorques[3] = {-1.0, 0.0, 1.0};
  static constexpr double kResetBound = 0.1;  // reset state ~ U(-0.1, 0.1)^4, rounded to float
  static constexpr uint32_t kStateVersion = 1;
  static constexpr std::size_t kObsSize = 6;  // floats per observation
  static constexpr int kNumActions = 3;

  struct State {
    double theta1 = 0.0;  // first link against straight down, radians in [-pi, pi]
    double theta2 = 0.0;  // second link relative to the first
    double dtheta1 = 0.0;
    double dtheta2 = 0.0;
  };

  // id Acrobot-v1, max_episode_steps 500, reward_threshold -100.
  static const EnvSpec& Spec();

  Acrobot();

  const EnvSpec& spec() const override { return Spec(); }
  const Space& observation_space() const override;
  const Space& action_space() const override;
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  cv::Mat Render() const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // The physics state. set_state starts an episode from s without touching the RNG;
  // angles must lie in [-pi, pi] and velocities within the limits.
  const State& state() const { return state_; }
  void set_state(const State& s);
  // Writes the observation of the current state (6 floats).
  void Observe(std::span<float> obs) const;

 private:
  State state_;
  Rng rng_;
  bool needs_reset_ = true;
};

}  // namespace asyncrl::env
