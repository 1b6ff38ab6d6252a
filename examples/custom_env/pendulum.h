// Gymnasium's Pendulum-v1, from its published equations: an env asyncrl does not ship,
// written against the installed headers only (docs/ENVS.md, "Bring your own environment").
//
//   u      = clip(u, -2, 2)                               (max torque 2)
//   reward = -(norm(th)^2 + 0.1 thdot^2 + 0.001 u^2)      (norm: th wrapped to [-pi, pi), before the step)
//   thdot' = clip(thdot + (3 g / (2 l) sin th + 3 / (m l^2) u) dt, -8, 8)
//   th'    = th + thdot' dt                               (g 10, m 1, l 1, dt 0.05)
//   obs    = [cos th, sin th, thdot]; 200-step limit; never terminates;
//   start    th ~ U[-pi, pi], thdot ~ U[-1, 1].
#pragma once

#include <asyncrl/env/env.h>
#include <asyncrl/util/rng.h>

namespace custom_env {

class Pendulum final : public asyncrl::env::Env {
 public:
  static constexpr double kMaxSpeed = 8.0, kMaxTorque = 2.0, kDt = 0.05, kG = 10.0, kM = 1.0, kL = 1.0;

  // what Register takes: id, limit, reward threshold (Gymnasium has none), fps, no-op
  static const asyncrl::env::EnvSpec& Spec();

  Pendulum();
  const asyncrl::env::EnvSpec& spec() const override { return Spec(); }
  const asyncrl::env::Space& observation_space() const override { return observation_space_; }
  const asyncrl::env::Space& action_space() const override { return action_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  asyncrl::env::StepResult Step(const asyncrl::env::Action& action, std::span<float> obs) override;
  cv::Mat Render() const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // the state, for tests of the dynamics
  double theta() const { return theta_; }
  double theta_dot() const { return theta_dot_; }
  void set_state(double theta, double theta_dot);

 private:
  void Observe(std::span<float> obs) const;

  asyncrl::env::Space observation_space_;
  asyncrl::env::Space action_space_;
  asyncrl::Rng rng_;
  double theta_ = 0.0, theta_dot_ = 0.0;
  bool needs_reset_ = true;
};

// Registers Pendulum-v1 (the plugin's entry point and the standalone program call it).
void RegisterPendulum();

}  // namespace custom_env
