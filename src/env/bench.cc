#include "asyncrl/env/bench.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {
namespace {

using Clock = std::chrono::steady_clock;

struct Throughput {
  int64_t steps = 0;
  int64_t episodes = 0;
  double seconds = 0.0;
  double cpu_seconds = 0.0;  // this thread's CPU time: the per-core rate on a shared machine
};

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Steps `id` with random actions for about `seconds`, rendering after each step if asked.
Throughput Measure(const std::unique_ptr<Env>& env, double seconds, bool render) {
  const Space& actions = env->action_space();
  std::vector<float> obs(static_cast<std::size_t>(env->observation_space().Size()));
  std::vector<float> values(static_cast<std::size_t>(actions.Size()));
  Rng rng(DeriveSeed(1, 0));
  env->Reset(1, obs);
  Throughput t;
  const double cpu_start = ThreadCpuSeconds();
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  for (auto now = start; now < end; now = Clock::now()) {
    for (int i = 0; i < 64; ++i) {  // read the clock once per 64 steps
      Action a;
      if (actions.discrete()) {
        a.index = static_cast<int>(rng.Below(static_cast<uint64_t>(actions.n)));
      } else {
        for (std::size_t k = 0; k < values.size(); ++k) {
          const bool finite = std::isfinite(actions.low[k]) && std::isfinite(actions.high[k]);
          values[k] = static_cast<float>(finite ? rng.Uniform(actions.low[k], actions.high[k]) : rng.Uniform(-1, 1));
        }
        a.values = values;
      }
      const StepResult r = env->Step(a, obs);
      ++t.steps;
      if (render) env->Render();  // a virtual call into OpenCV: not optimised away
      if (r.done()) {
        env->Reset(std::nullopt, obs);
        ++t.episodes;
      }
    }
  }
  t.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  t.cpu_seconds = ThreadCpuSeconds() - cpu_start;
  return t;
}

Throughput Measure(const std::string& id, double seconds, bool render) { return Measure(Make(id), seconds, render); }

// One line; `reference` (CartPole-v1's steps per CPU second in this run, 0 if none) gives the
// ratio column, comparable across runs on a shared machine where steps/s are not.
void Report(std::ostream& out, const std::string& name, const Throughput& t, double reference) {
  char line[320];
  const double per_cpu = t.cpu_seconds > 0 ? static_cast<double>(t.steps) / t.cpu_seconds : 0.0;
  const char* format = "%-34s %12.0f steps/s  %10lld steps  %7lld episodes  %.2f s  %12.0f steps/cpu-s";
  const int n = std::snprintf(line, sizeof line, format, name.c_str(), static_cast<double>(t.steps) / t.seconds,
                              static_cast<long long>(t.steps), static_cast<long long>(t.episodes), t.seconds, per_cpu);
  if (reference > 0 && n > 0 && n < static_cast<int>(sizeof line)) {
    std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), "  %.3fx CartPole-v1", per_cpu / reference);
  }
  out << line << "\n";
}

}  // namespace

void RunEnvBenchmark(std::ostream& out, double seconds_per_case) {
  out << "env steps per second, 1 thread, random actions, reset at episode ends\n";
  double reference = 0.0;
  for (const std::string& id : RegisteredIds()) {
    const Throughput t = Measure(id, seconds_per_case, false);
    if (id == "CartPole-v1" && t.cpu_seconds > 0) reference = static_cast<double>(t.steps) / t.cpu_seconds;
    Report(out, id, t, reference);
  }
  Report(out, "LunarLander-v3 + Render()", Measure("LunarLander-v3", seconds_per_case, true), reference);
  // Atari games (ALE_ROMS_DIR): above, one emulator frame per step; here whole agent steps of
  // the DQN/A3C pixel pipeline (4 frames, max-pooled, 84x84 grayscale, 4 stacked, no-op starts)
  for (const std::string& id : RegisteredIds()) {
    if (!id.starts_with("ALE/")) continue;
    Report(out, id + " pixels (4 frames/step)", Measure(MakePixelEnv(id), seconds_per_case, false), reference);
  }
}

}  // namespace asyncrl::env
