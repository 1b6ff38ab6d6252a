// GuardedEnv: what a misbehaving env does at run time becomes one message naming the env
// id, the worker and the step, instead of a crash or a silently poisoned gradient.
//
// Wrap each worker's env (the trainer does, outermost): a Step or Reset that throws, or
// writes a non-finite observation element, throws EnvFailure with
//   "env mylab/Gridworld-v0, worker 3, step 1234: observation element 2 is nan"
// which the trainer carries to the main thread and reports as the run's error (exit 1),
// keeping the newest checkpoint. Everything else is forwarded unchanged.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

// A user env failed at run time (not bad input: exit code 1). what() is the one line.
class EnvFailure : public std::runtime_error {
 public:
  explicit EnvFailure(const std::string& what) : std::runtime_error(what) {}
};

class GuardedEnv final : public Wrapper {
 public:
  // `worker` is named in messages. Throws EnvFailure when the env's spaces are malformed (a
  // Box whose bounds do not have Size() elements).
  GuardedEnv(std::unique_ptr<Env> inner, int worker);

  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;

  // Steps through this wrapper since it was made (the step messages count).
  int64_t steps() const { return steps_; }

 private:
  [[noreturn]] void Fail(const std::string& what) const;
  void CheckSize(std::span<const float> obs) const;
  void CheckObservation(std::span<const float> obs, const char* after) const;

  int worker_;
  int64_t steps_ = 0;
};

}  // namespace asyncrl::env
