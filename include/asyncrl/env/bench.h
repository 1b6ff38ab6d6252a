// `asyncrl bench env`: single-thread environment throughput. Every registered env (with
// its TimeLimit, as Make builds it) is stepped with uniformly random actions, resetting
// at episode ends, for `seconds_per_case`; LunarLander-v3 is timed once more with a
// Render() after every step, and each ALE id once more through MakePixelEnv's defaults (whole
// agent steps of 4 frames). One line per case: id, steps/s, steps, episodes, seconds,
// steps per CPU second of the stepping thread (the per-core rate, which a shared machine does
// not dilute) and its ratio to CartPole-v1's in the same run.
#pragma once

#include <ostream>

namespace asyncrl::env {

void RunEnvBenchmark(std::ostream& out, double seconds_per_case = 1.0);

}  // namespace asyncrl::env
