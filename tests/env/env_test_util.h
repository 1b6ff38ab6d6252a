// Shared helpers for the env tests: seeds that are printed, random actions for any action
// space, and recorded rollouts to compare trajectories.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "asyncrl/env/check.h"
#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env::testing {

// The seed of a randomised test: `fixed`, or ASYNCRL_TEST_SEED when set; printed so a
// failure can be replayed.
inline uint64_t TestSeed(uint64_t fixed) {
  uint64_t seed = fixed;
  if (const char* s = std::getenv("ASYNCRL_TEST_SEED")) seed = std::strtoull(s, nullptr, 10);
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::cout << "[ seed     ] " << (info ? std::string(info->test_suite_name()) + "." + info->name() : "")
            << " seed=" << seed << " (set ASYNCRL_TEST_SEED to override)\n";
  return seed;
}

// A Discrete action.
inline Action Act(int index) {
  Action a;
  a.index = index;
  return a;
}

using ::asyncrl::env::RandomAction;  // env/check.h

struct Transition {
  std::vector<float> obs;  // after the step (or after the Reset that follows a done step)
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  bool operator==(const Transition&) const = default;
};

// Steps `env` (already Reset) `steps` times with random actions from `action_rng`,
// resetting without a seed whenever an episode ends. Records each step and, after a
// done step, the first observation of the next episode in `reset_obs` of that step.
struct Rollout {
  std::vector<Transition> steps;
  std::vector<std::vector<float>> reset_obs;  // empty where the step was not done
  int resets = 0;
  bool operator==(const Rollout&) const = default;
};

inline Rollout RunRandom(Env& env, Rng& action_rng, int steps) {
  Rollout out;
  std::vector<float> obs(static_cast<std::size_t>(env.observation_space().Size()));
  std::vector<float> values;
  for (int t = 0; t < steps; ++t) {
    const Action a = RandomAction(env.action_space(), action_rng, values);
    const StepResult r = env.Step(a, obs);
    out.steps.push_back({obs, r.reward, r.terminated, r.truncated});
    if (r.done()) {
      env.Reset(std::nullopt, obs);
      out.reset_obs.push_back(obs);
      ++out.resets;
    } else {
      out.reset_obs.emplace_back();
    }
  }
  return out;
}

inline std::vector<float> ObsBuffer(const Env& env) {
  return std::vector<float>(static_cast<std::size_t>(env.observation_space().Size()));
}

}  // namespace asyncrl::env::testing
