// The conformance checks every registered env must pass (STYLE.md habit 9): what
// `asyncrl check-env ID` prints and tests/env/conformance_test.cc asserts for every id.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

struct CheckOptions {
  int steps = 3000;      // random-play steps of the longer checks (>= 100)
  uint64_t seed = 2024;  // the seed of the envs and of the random actions
};

struct CheckResult {
  std::string name;  // e.g. "same_seed_same_trajectory"
  std::string what;  // the property checked, one line
  bool passed = false;
  std::string detail = {};  // on failure: the step, the element and the values that failed
};

// The names of the checks, in the order CheckEnv runs them.
std::vector<std::string> CheckNames();

// Runs every check on the registered `id` (built in, registered by a program, or by a
// loaded plugin). A check that throws fails with the exception's message. Throws
// InputError for an unknown id, or steps < 100.
std::vector<CheckResult> CheckEnv(const std::string& id, const CheckOptions& options = {});

// A random element of an action space: an index for Discrete, uniform in [low, high] for
// Box (infinite bounds replaced by +-1). `values` backs the Box action. The checks' and
// the env tests' random policy.
Action RandomAction(const Space& space, Rng& rng, std::vector<float>& values);

}  // namespace asyncrl::env
