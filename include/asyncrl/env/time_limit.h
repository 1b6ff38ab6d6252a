// TimeLimit: ends episodes after max_episode_steps, as Gymnasium's wrapper does.
//
// On the step that brings the elapsed count to the limit, truncated is set, whether or
// not the inner env also terminated on that step (Gymnasium sets truncated = elapsed >=
// max regardless; terminated keeps its own meaning and callers check it first). After a
// truncation the episode is over: Step throws InternalError until Reset.
#pragma once

#include <memory>
#include <string>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

class TimeLimit final : public Wrapper {
 public:
  static constexpr uint32_t kStateVersion = 1;

  // max_episode_steps >= 1 (InputError otherwise).
  TimeLimit(std::unique_ptr<Env> inner, int max_episode_steps);

  // The inner spec with max_episode_steps set to this wrapper's limit.
  const EnvSpec& spec() const override { return spec_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  // This wrapper's counter and flags, with the inner env's state nested.
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  int max_episode_steps() const { return spec_.max_episode_steps; }
  // Steps since the last Reset.
  int elapsed_steps() const { return elapsed_; }

 private:
  EnvSpec spec_;
  std::string state_name_;  // "TimeLimit(<id>)"
  int elapsed_ = 0;
  bool needs_reset_ = true;
};

}  // namespace asyncrl::env
