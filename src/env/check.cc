#include "asyncrl/env/check.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/core.hpp>

#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

namespace {

// a failed check: thrown inside a check, caught by CheckEnv
struct Failure {
  std::string detail;
};

template <typename... Args>
[[noreturn]] void Fail(const Args&... args) {
  throw Failure{Format(args...)};
}

struct Transition {
  std::vector<float> obs;  // after the step, or after the Reset that follows a done step
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  bool reset = false;  // the step ended the episode and obs is the next episode's first
  bool operator==(const Transition&) const = default;
};

// `steps` random steps of an env already Reset, resetting without a seed after each end
std::vector<Transition> RunRandom(Env& env, Rng& rng, int steps) {
  std::vector<Transition> out;
  out.reserve(static_cast<std::size_t>(steps));
  std::vector<float> obs(static_cast<std::size_t>(env.observation_space().Size()));
  std::vector<float> values;
  for (int t = 0; t < steps; ++t) {
    const StepResult r = env.Step(RandomAction(env.action_space(), rng, values), obs);
    Transition tr{obs, r.reward, r.terminated, r.truncated, false};
    if (r.done()) {
      env.Reset(std::nullopt, obs);
      tr.obs = obs;
      tr.reset = true;
    }
    out.push_back(std::move(tr));
  }
  return out;
}

std::string Show(const std::vector<float>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size() && i < 8; ++i) s += (i ? ", " : "") + Format(v[i]);
  return s + (v.size() > 8 ? ", ...]" : "]");
}

// the first step at which two rollouts differ, named with what differs
void ExpectSameRollout(const std::vector<Transition>& a, const std::vector<Transition>& b, const char* what) {
  for (std::size_t t = 0; t < std::min(a.size(), b.size()); ++t) {
    if (a[t] == b[t]) continue;
    std::string field;
    if (a[t].obs != b[t].obs) {
      for (std::size_t i = 0; i < std::min(a[t].obs.size(), b[t].obs.size()); ++i) {
        if (a[t].obs[i] != b[t].obs[i] && !(std::isnan(a[t].obs[i]) && std::isnan(b[t].obs[i]))) {
          field = Format("observation element ", i, ": ", a[t].obs[i], " vs ", b[t].obs[i]);
          break;
        }
      }
      if (field.empty()) field = "observation (NaN)";
    } else if (a[t].reward != b[t].reward) {
      field = Format("reward ", a[t].reward, " vs ", b[t].reward);
    } else {
      field = Format("terminated/truncated ", a[t].terminated, "/", a[t].truncated, " vs ", b[t].terminated, "/",
                     b[t].truncated);
    }
    Fail(what, " differ at step ", t + 1, (a[t].reset ? " (after its reset)" : ""), ": ", field);
  }
  if (a.size() != b.size()) Fail(what, " differ in length");
}

// an observation is finite, of the declared size, and inside the space (nominal elements:
// finite only)
void ExpectInSpace(const Space& space, const std::vector<int>& nominal, const std::vector<float>& obs,
                   const std::string& where) {
  if (static_cast<int>(obs.size()) != space.Size()) Fail(where, ": observation of size ", obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(obs[i])) Fail(where, ": observation element ", i, " is ", obs[i]);
  }
  if (space.discrete()) {
    if (!space.Contains(obs)) Fail(where, ": observation ", Show(obs), " not in ", space.ToString());
    return;
  }
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (std::find(nominal.begin(), nominal.end(), static_cast<int>(i)) != nominal.end()) continue;
    if (obs[i] < space.low[i] || obs[i] > space.high[i]) {
      Fail(where, ": observation element ", i, " = ", obs[i], " outside [", space.low[i], ", ", space.high[i], "]");
    }
  }
}

struct Context {
  std::string id;
  EnvSpec spec;
  CheckOptions options;
  std::unique_ptr<Env> Make(int max_steps = 0) const { return env::Make(id, max_steps); }
  std::vector<float> Obs(const Env& e) const {
    return std::vector<float>(static_cast<std::size_t>(e.observation_space().Size()));
  }
};

// a constant valid action: index 0, or zeros (clamped into the box)
Action Constant(const Env& env, std::vector<float>& values) {
  Action a;
  const Space& s = env.action_space();
  if (s.discrete()) return a;
  values.assign(static_cast<std::size_t>(s.Size()), 0.0f);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::clamp(0.0f, s.low[i], s.high[i]);
  a.values = values;
  return a;
}

void CheckSpec(const Context& c) {
  const std::unique_ptr<Env> env = c.Make();
  if (env->spec().id != c.id) Fail("the env's spec().id is '", env->spec().id, "'");
  if (env->spec().max_episode_steps != c.spec.max_episode_steps) {
    Fail("spec().max_episode_steps ", env->spec().max_episode_steps, " vs registered ", c.spec.max_episode_steps);
  }
  if (env->observation_space().Size() <= 0) Fail("empty observation space");
  if (env->action_space().Size() <= 0) Fail("empty action space");
  const Space& a = env->action_space();
  if (!a.discrete() && (static_cast<int>(a.low.size()) != a.Size() || static_cast<int>(a.high.size()) != a.Size())) {
    Fail("action space bounds of size ", a.low.size(), "/", a.high.size(), " for ", a.ToString());
  }
  if (c.spec.has_noop) {
    if (a.discrete() && (c.spec.noop_index < 0 || c.spec.noop_index >= a.n)) {
      Fail("noop_index ", c.spec.noop_index, " is not in ", a.ToString());
    }
    if (!a.discrete() && !a.Contains(c.spec.noop_values)) {
      Fail("noop_values ", Show(c.spec.noop_values), " are not in ", a.ToString());
    }
  }
}

void CheckSeededReset(const Context& c) {
  const uint64_t seed = c.options.seed;
  const std::unique_ptr<Env> a = c.Make(), b = c.Make();
  std::vector<float> oa = c.Obs(*a), ob = c.Obs(*b), again = c.Obs(*a);
  a->Reset(seed, oa);
  b->Reset(seed, ob);
  if (oa != ob) Fail("two envs reset with seed ", seed, " observe ", Show(oa), " and ", Show(ob));
  std::vector<float> values;
  a->Step(Constant(*a, values), again);
  a->Reset(seed, again);
  if (again != oa) Fail("a second Reset(", seed, ") observes ", Show(again), ", the first ", Show(oa));
  if (c.spec.deterministic_reset) {
    // the start state carries (almost) no randomness: the seed must show in the trajectory
    const auto rollout = [&](std::optional<uint64_t> s) {
      std::vector<float> o = c.Obs(*a);
      a->Reset(s, o);
      Rng actions(seed);
      return RunRandom(*a, actions, 200);
    };
    const std::vector<Transition> first = rollout(seed), repeat = rollout(seed);
    ExpectSameRollout(first, repeat, "two runs from the same Reset(seed)");
    const std::vector<Transition> other = rollout(seed + 1), unseeded = rollout(std::nullopt);
    if (first == other) Fail("seeds ", seed, " and ", seed + 1, " give the same 200 steps of random play");
    if (other == unseeded) Fail("an unseeded Reset repeated the previous seed's 200 steps of random play");
    return;
  }
  if (c.spec.seed_independent_start) return;  // Atari: every seed starts the same (env.h)
  std::vector<float> other = c.Obs(*a);
  a->Reset(seed + 1, other);
  if (other == oa) Fail("seeds ", seed, " and ", seed + 1, " give the same first observation ", Show(oa));
  std::vector<float> next = c.Obs(*a);
  a->Reset(std::nullopt, next);
  if (next == other) Fail("an unseeded Reset repeated the previous episode's first observation ", Show(next));
}

void CheckTrajectory(const Context& c) {
  const std::unique_ptr<Env> a = c.Make(), b = c.Make();
  std::vector<float> oa = c.Obs(*a), ob = c.Obs(*b);
  a->Reset(c.options.seed, oa);
  b->Reset(c.options.seed, ob);
  Rng ra(c.options.seed), rb(c.options.seed);
  ExpectSameRollout(RunRandom(*a, ra, c.options.steps), RunRandom(*b, rb, c.options.steps),
                    "two envs with the same seed and actions");
}

void CheckObservations(const Context& c) {
  const std::unique_ptr<Env> env = c.Make();
  const Space& space = env->observation_space();
  std::vector<float> obs = c.Obs(*env);
  env->Reset(c.options.seed, obs);
  ExpectInSpace(space, c.spec.nominal_bound_elements, obs, "after Reset");
  Rng rng(c.options.seed + 1);
  const std::vector<Transition> r = RunRandom(*env, rng, c.options.steps);
  for (std::size_t t = 0; t < r.size(); ++t) {
    if (!std::isfinite(r[t].reward)) Fail("step ", t + 1, ": reward ", r[t].reward);
    ExpectInSpace(space, c.spec.nominal_bound_elements, r[t].obs,
                  Format("step ", t + 1, r[t].reset ? " (the reset after it)" : ""));
  }
}

void CheckDoneFlags(const Context& c) {
  const std::unique_ptr<Env> raw = MakeUnwrapped(c.id);
  std::vector<float> obs = c.Obs(*raw);
  raw->Reset(c.options.seed, obs);
  std::vector<float> values;
  Rng rng(c.options.seed + 2);
  for (int t = 1; t <= c.options.steps; ++t) {
    const StepResult r = raw->Step(RandomAction(raw->action_space(), rng, values), obs);
    if (r.truncated) Fail("step ", t, ": the env itself set truncated (only the time limit truncates)");
    if (r.terminated) raw->Reset(std::nullopt, obs);
  }
}

void CheckTimeLimit(const Context& c) {
  constexpr int kLimit = 7;
  const std::unique_ptr<Env> env = c.Make(kLimit);
  std::vector<float> obs = c.Obs(*env), values;
  std::vector<float> constant;
  const Action noop = Constant(*env, constant);
  bool threw = false;
  try {
    env->Step(noop, obs);
  } catch (const InternalError&) {
    threw = true;
  }
  if (!threw) Fail("Step before the first Reset did not throw InternalError");
  env->Reset(c.options.seed, obs);
  Rng rng(c.options.seed + 3);
  int elapsed = 0, truncations = 0;
  for (int t = 1; t <= std::max(c.options.steps / 10, 10 * kLimit); ++t) {
    const StepResult r = env->Step(RandomAction(env->action_space(), rng, values), obs);
    ++elapsed;
    if (r.truncated != (elapsed == kLimit)) {
      Fail("step ", elapsed, " of an episode with limit ", kLimit, ": truncated = ", r.truncated);
    }
    if (r.done()) {
      truncations += r.truncated;
      threw = false;
      try {
        env->Step(noop, obs);
      } catch (const InternalError&) {
        threw = true;
      }
      if (!threw) Fail("step ", elapsed, ": Step after the end did not throw InternalError");
      env->Reset(std::nullopt, obs);
      elapsed = 0;
    }
  }
  if (truncations == 0) Fail("no episode reached the limit of ", kLimit, " steps");
  // a Reset mid-episode is allowed and starts a valid episode
  env->Step(noop, obs);
  env->Reset(std::nullopt, obs);
  ExpectInSpace(env->observation_space(), c.spec.nominal_bound_elements, obs, "Reset mid-episode");
  env->Step(noop, obs);
}

void CheckInvalidAction(const Context& c) {
  const std::unique_ptr<Env> env = c.Make();
  if (!env->action_space().discrete()) return;  // Box actions: each env clips or rejects its own
  std::vector<float> obs = c.Obs(*env);
  env->Reset(c.options.seed, obs);
  const int n = env->action_space().n;
  for (const int bad : {-1, n, n + 100}) {
    Action a;
    a.index = bad;
    bool threw = false;
    try {
      env->Step(a, obs);
    } catch (const InputError&) {
      threw = true;
    }
    if (!threw) Fail("action ", bad, " of ", env->action_space().ToString(), " did not throw InputError");
  }
  Action last;
  last.index = n - 1;
  env->Step(last, obs);
}

void CheckSaveRestore(const Context& c) {
  const std::unique_ptr<Env> a = c.Make();
  std::vector<float> obs = c.Obs(*a);
  a->Reset(c.options.seed, obs);
  Rng rng(c.options.seed + 4);
  RunRandom(*a, rng, 37);
  const std::vector<uint8_t> bytes = a->SaveState();
  const Rng::State action_state = rng.state();
  const std::vector<Transition> expected = RunRandom(*a, rng, c.options.steps / 2);

  const std::unique_ptr<Env> b = c.Make();
  b->RestoreState(bytes);
  Rng rb;
  rb.set_state(action_state);
  ExpectSameRollout(RunRandom(*b, rb, c.options.steps / 2), expected,
                    "a fresh env restored 37 steps in and the original");
  a->RestoreState(bytes);
  Rng ra;
  ra.set_state(action_state);
  ExpectSameRollout(RunRandom(*a, ra, c.options.steps / 2), expected,
                    "the env rewound by RestoreState and its first run");
  b->RestoreState(bytes);
  if (b->SaveState() != bytes) Fail("SaveState after RestoreState(bytes) differs from bytes");
}

void CheckRestoreRejects(const Context& c) {
  const std::unique_ptr<Env> env = c.Make(), twin = c.Make();
  std::vector<float> obs = c.Obs(*env);
  env->Reset(c.options.seed, obs);
  twin->Reset(c.options.seed, obs);
  const std::vector<uint8_t> good = env->SaveState();
  std::vector<std::pair<std::string, std::vector<uint8_t>>> bad;
  bad.emplace_back("empty bytes", std::vector<uint8_t>{});
  if (!good.empty()) bad.emplace_back("bytes cut one short", std::vector<uint8_t>(good.begin(), good.end() - 1));
  bad.emplace_back("a trailing byte", good);
  bad.back().second.push_back(0);
  Rng noise(c.options.seed);
  for (int i = 0; i < 20; ++i) {
    std::vector<uint8_t> g(good.size());
    for (auto& byte : g) byte = static_cast<uint8_t>(noise.NextU64());
    bad.emplace_back(Format("random bytes #", i), g);
  }
  for (std::size_t i = 0; i < good.size() && i < 40; ++i) {
    std::vector<uint8_t> g = good;
    g[i] ^= 0x5a;
    bad.emplace_back(Format("byte ", i, " flipped"), g);
  }
  bad.emplace_back("another time limit's state", c.Make(3)->SaveState());
  for (const std::string& other : RegisteredIds()) {
    if (other != c.id) bad.emplace_back("the state of " + other, env::Make(other)->SaveState());
  }
  for (const auto& [what, bytes] : bad) {
    bool threw = false;
    try {
      env->RestoreState(bytes);
    } catch (const InputError&) {
      threw = true;
    }
    if (!threw) Fail("RestoreState of ", what, " did not throw InputError");
  }
  if (env->SaveState() != good) Fail("a rejected RestoreState changed the env's state");
  Rng r1(c.options.seed), r2(c.options.seed);
  ExpectSameRollout(RunRandom(*env, r1, 300), RunRandom(*twin, r2, 300),
                    "the env after rejected restores and its twin");
}

void CheckRender(const Context& c) {
  const std::unique_ptr<Env> env = c.Make();
  std::vector<float> obs = c.Obs(*env), values;
  env->Reset(c.options.seed, obs);
  const cv::Mat first = env->Render();
  if (first.rows != c.spec.render_height || first.cols != c.spec.render_width || first.type() != CV_8UC3) {
    Fail("Render() is ", first.rows, "x", first.cols, " of type ", first.type(), ", declared ", c.spec.render_height,
         "x", c.spec.render_width, " CV_8UC3 (", CV_8UC3, ")");
  }
  if (cv::norm(first, env->Render(), cv::NORM_L1) != 0.0) Fail("two Render() calls of one state differ");
  cv::Mat into;
  env->RenderInto(into);
  if (into.size() != first.size() || cv::norm(first, into, cv::NORM_L1) != 0.0) Fail("RenderInto differs from Render");
  const Action a = Constant(*env, values);
  for (int t = 0; t < 40; ++t) {
    if (env->Step(a, obs).done()) break;
  }
  if (cv::norm(first, env->Render(), cv::NORM_L1) == 0.0) Fail("the render did not change in 40 steps");
}

struct Check {
  const char* name;
  const char* what;
  void (*run)(const Context&);
};

constexpr Check kChecks[] = {
    {"spec", "the env's spec, spaces and no-op agree with its registration", &CheckSpec},
    {"seeded_reset",
     "Reset(seed) reproduces its observation; another seed and an unseeded Reset differ (unless the spec "
     "has seed_independent_start)",
     &CheckSeededReset},
    {"same_seed_same_trajectory", "the same seed and actions give the same trajectory", &CheckTrajectory},
    {"observations_in_space", "observations are finite, of the declared size and in the space; rewards finite",
     &CheckObservations},
    {"done_flags", "the env never sets truncated itself (only its time limit does)", &CheckDoneFlags},
    {"time_limit", "the time limit truncates on its step; Step before Reset and after the end throws", &CheckTimeLimit},
    {"invalid_action", "a Discrete action outside [0, n) throws InputError", &CheckInvalidAction},
    {"save_restore", "SaveState/RestoreState mid-episode continues identically", &CheckSaveRestore},
    {"restore_rejects", "RestoreState rejects foreign or damaged bytes and changes nothing", &CheckRestoreRejects},
    {"render", "Render returns the declared size, deterministically, and follows the state", &CheckRender},
};

}  // namespace

std::vector<std::string> CheckNames() {
  std::vector<std::string> names;
  for (const Check& c : kChecks) names.emplace_back(c.name);
  return names;
}

std::vector<CheckResult> CheckEnv(const std::string& id, const CheckOptions& options) {
  if (options.steps < 100) throw InputError(Format("--steps must be at least 100, got ", options.steps));
  const Context context{.id = id, .spec = SpecOf(id), .options = options};
  std::vector<CheckResult> results;
  for (const Check& check : kChecks) {
    CheckResult r{.name = check.name, .what = check.what};
    try {
      check.run(context);
      r.passed = true;
    } catch (const Failure& f) {
      r.detail = f.detail;
    } catch (const std::exception& e) {
      r.detail = std::string("threw: ") + e.what();
    }
    results.push_back(std::move(r));
  }
  return results;
}

Action RandomAction(const Space& space, Rng& rng, std::vector<float>& values) {
  Action a;
  if (space.discrete()) {
    a.index = static_cast<int>(rng.Below(static_cast<uint64_t>(space.n)));
    return a;
  }
  values.resize(static_cast<std::size_t>(space.Size()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double lo = std::isfinite(space.low[i]) ? space.low[i] : -1.0;
    const double hi = std::isfinite(space.high[i]) ? space.high[i] : 1.0;
    values[i] = static_cast<float>(rng.Uniform(lo, hi));
  }
  a.values = values;
  return a;
}

}  // namespace asyncrl::env
