// The checks every registered env must pass (STYLE.md habit 9), run against each id of
// RegisteredIds(): an env added to the registry is covered without touching this file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

#include "asyncrl/env/lunar_lander.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

using testing::ObsBuffer;
using testing::Rollout;
using testing::RunRandom;
using testing::TestSeed;

// A parameter is a registered id, or "<id>+wind" for a LunarLander id: that env with
// Gymnasium's wind and turbulence at their default powers (env.enable_wind), which must
// pass the same checks.
constexpr std::string_view kWind = "+wind";
bool IsWindy(const std::string& param) { return param.ends_with(kWind); }
std::string IdOf(const std::string& param) {
  return IsWindy(param) ? param.substr(0, param.size() - kWind.size()) : param;
}
std::unique_ptr<Env> MakeUnwrappedFor(const std::string& param) {
  if (!IsWindy(param)) return MakeUnwrapped(param);
  return std::make_unique<LunarLander>(
      LunarLanderOptions{.continuous = IdOf(param) == "LunarLanderContinuous-v3", .enable_wind = true});
}
std::unique_ptr<Env> MakeFor(const std::string& param, int max_steps) {
  if (!IsWindy(param)) return Make(param, max_steps);
  return std::make_unique<TimeLimit>(MakeUnwrappedFor(param),
                                     max_steps > 0 ? max_steps : SpecOf(IdOf(param)).max_episode_steps);
}

class Conformance : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Env> MakeEnv(int max_steps = 0) const { return MakeFor(GetParam(), max_steps); }
  // A constant valid action: index 0 for Discrete, zeros for Box (an empty Action is not
  // an element of a Box space).
  Action Constant(const Env& env) {
    zeros_.assign(static_cast<std::size_t>(env.action_space().Size()), 0.0f);
    Action a;
    if (!env.action_space().discrete()) a.values = zeros_;
    return a;
  }

 private:
  std::vector<float> zeros_;
};

TEST_P(Conformance, SpecMatchesRegistry) {
  const std::unique_ptr<Env> env = MakeEnv();
  const EnvSpec spec = SpecOf(IdOf(GetParam()));
  EXPECT_EQ(env->spec().id, IdOf(GetParam()));
  EXPECT_EQ(env->spec().max_episode_steps, spec.max_episode_steps);
  EXPECT_EQ(env->spec().reward_threshold, spec.reward_threshold);
  EXPECT_GT(env->observation_space().Size(), 0);
  EXPECT_GT(env->action_space().Size(), 0);
}

TEST_P(Conformance, SameSeedAndActionsGiveIdenticalTrajectories) {
  const uint64_t seed = TestSeed(2024);
  const std::unique_ptr<Env> a = MakeEnv(), b = MakeEnv();
  std::vector<float> oa = ObsBuffer(*a), ob = ObsBuffer(*b);
  a->Reset(seed, oa);
  b->Reset(seed, ob);
  EXPECT_EQ(oa, ob);
  Rng ra(seed), rb(seed);
  const Rollout ta = RunRandom(*a, ra, 1500), tb = RunRandom(*b, rb, 1500);
  EXPECT_GT(ta.resets, 0);
  EXPECT_TRUE(ta == tb);

  // reseeding replays the first observation
  std::vector<float> again = ObsBuffer(*a);
  a->Reset(seed, again);
  EXPECT_EQ(again, oa);
}

TEST_P(Conformance, AnotherSeedDiffers) {
  const uint64_t seed = TestSeed(1);
  const std::unique_ptr<Env> env = MakeEnv();
  std::vector<float> o1 = ObsBuffer(*env), o2 = ObsBuffer(*env);
  env->Reset(seed, o1);
  env->Reset(seed + 1, o2);
  EXPECT_NE(o1, o2);
  // and an unseeded Reset continues the stream rather than repeating it
  std::vector<float> o3 = ObsBuffer(*env);
  env->Reset(std::nullopt, o3);
  EXPECT_NE(o2, o3);
}

// Observation elements whose declared bounds are Gymnasium's nominal ones, which the
// physics can leave. LunarLander's angle (element 4) is not wrapped, so a lander that spins
// past a full turn leaves [-2 pi, 2 pi] (about 1 % of random-play episodes), exactly as in
// Gymnasium; those elements are only checked to be finite.
std::vector<int> NominalBoundElements(const std::string& id) {
  if (id == "LunarLander-v3" || id == "LunarLanderContinuous-v3") return {4};
  return {};
}

TEST_P(Conformance, ObservationsStayInBounds) {
  const uint64_t seed = TestSeed(77);
  const std::unique_ptr<Env> env = MakeEnv();
  const Space& space = env->observation_space();
  const std::vector<int> nominal = NominalBoundElements(IdOf(GetParam()));
  auto inside = [&](std::vector<float> o) {
    for (int i : nominal) {
      if (std::isfinite(o[static_cast<std::size_t>(i)])) o[static_cast<std::size_t>(i)] = space.low[i];
    }
    return space.Contains(o);
  };
  std::vector<float> obs = ObsBuffer(*env);
  env->Reset(seed, obs);
  ASSERT_TRUE(space.Contains(obs));
  Rng rng(seed);
  const Rollout r = RunRandom(*env, rng, 3000);
  for (std::size_t t = 0; t < r.steps.size(); ++t) {
    const std::vector<float>& o = r.steps[t].obs;
    ASSERT_TRUE(std::all_of(o.begin(), o.end(), [](float v) { return std::isfinite(v); })) << "step " << t;
    ASSERT_TRUE(inside(o)) << "step " << t;
    if (!r.reset_obs[t].empty()) {
      ASSERT_TRUE(space.Contains(r.reset_obs[t])) << "reset after step " << t;
    }
  }
}

TEST_P(Conformance, TruncationComesOnlyFromTheTimeLimit) {
  const uint64_t seed = TestSeed(5);
  for (int limit : {0, 7}) {
    SCOPED_TRACE(::testing::Message() << "limit override " << limit);
    const std::unique_ptr<Env> env = MakeEnv(limit);
    const int max_steps = env->spec().max_episode_steps;
    std::vector<float> obs = ObsBuffer(*env);
    env->Reset(seed, obs);
    Rng rng(seed);
    std::vector<float> values;
    int elapsed = 0, truncations = 0;
    for (int t = 0; t < 3000; ++t) {
      const StepResult r = env->Step(testing::RandomAction(env->action_space(), rng, values), obs);
      ++elapsed;
      ASSERT_EQ(r.truncated, elapsed == max_steps) << "step " << elapsed << " of an episode";
      if (r.done()) {
        truncations += r.truncated;
        EXPECT_THROW(env->Step(testing::RandomAction(env->action_space(), rng, values), obs), InternalError);
        env->Reset(std::nullopt, obs);
        elapsed = 0;
      }
    }
    if (limit == 7) {
      EXPECT_GT(truncations, 0);
    }
  }
  // the env itself never truncates
  const std::unique_ptr<Env> raw = MakeUnwrappedFor(GetParam());
  std::vector<float> obs = ObsBuffer(*raw);
  raw->Reset(seed, obs);
  Rng rng(seed);
  const Rollout r = RunRandom(*raw, rng, 3000);
  for (const auto& s : r.steps) ASSERT_FALSE(s.truncated);
}

TEST_P(Conformance, StepBeforeResetAndAfterEndThrow) {
  const std::unique_ptr<Env> env = MakeEnv(3);
  std::vector<float> obs = ObsBuffer(*env);
  const Action a = Constant(*env);
  EXPECT_THROW(env->Step(a, obs), InternalError);
  env->Reset(1, obs);
  StepResult r;
  while (!r.done()) r = env->Step(a, obs);
  EXPECT_THROW(env->Step(a, obs), InternalError);
  // Reset after the end starts a valid new episode
  env->Reset(std::nullopt, obs);
  EXPECT_TRUE(env->observation_space().Contains(obs));
  EXPECT_NO_THROW(env->Step(a, obs));
  // and a Reset mid-episode is allowed
  env->Reset(std::nullopt, obs);
  EXPECT_NO_THROW(env->Step(a, obs));
}

TEST_P(Conformance, InvalidActionThrowsNamingIt) {
  const std::unique_ptr<Env> env = MakeEnv();
  if (!env->action_space().discrete()) GTEST_SKIP() << "Box action spaces are checked by their env's tests";
  std::vector<float> obs = ObsBuffer(*env);
  env->Reset(1, obs);
  const int n = env->action_space().n;
  for (int bad : {-1, n, n + 100}) {
    try {
      env->Step(testing::Act(bad), obs);
      ADD_FAILURE() << "no InputError for action " << bad;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("action " + std::to_string(bad)), std::string::npos) << msg;
      EXPECT_NE(msg.find(env->action_space().ToString()), std::string::npos) << msg;
    }
  }
  EXPECT_NO_THROW(env->Step(testing::Act(n - 1), obs));
}

TEST_P(Conformance, SaveRestoreContinuesIdentically) {
  const uint64_t seed = TestSeed(99);
  const std::unique_ptr<Env> a = MakeEnv();
  std::vector<float> obs = ObsBuffer(*a);
  a->Reset(seed, obs);
  Rng rng(seed);
  RunRandom(*a, rng, 37);
  const std::vector<uint8_t> bytes = a->SaveState();
  const Rng::State action_state = rng.state();

  const Rollout expected = RunRandom(*a, rng, 1200);
  ASSERT_GT(expected.resets, 0) << "the continuation must pass through an unseeded Reset";

  // into a fresh env
  const std::unique_ptr<Env> b = MakeEnv();
  b->RestoreState(bytes);
  Rng rb;
  rb.set_state(action_state);
  EXPECT_TRUE(RunRandom(*b, rb, 1200) == expected);

  // and back into the same env (rewind)
  a->RestoreState(bytes);
  Rng ra;
  ra.set_state(action_state);
  EXPECT_TRUE(RunRandom(*a, ra, 1200) == expected);

  // the bytes of a restored env are the bytes it was restored from
  b->RestoreState(bytes);
  EXPECT_EQ(b->SaveState(), bytes);
}

TEST_P(Conformance, RestoreRejectsForeignBytesAndChangesNothing) {
  const uint64_t seed = TestSeed(31);
  const std::unique_ptr<Env> env = MakeEnv(), twin = MakeEnv();
  std::vector<float> obs = ObsBuffer(*env);
  env->Reset(seed, obs);
  twin->Reset(seed, obs);
  const std::vector<uint8_t> good = env->SaveState();

  std::vector<std::vector<uint8_t>> bad;
  bad.emplace_back();                              // empty
  bad.emplace_back(good.begin(), good.end() - 1);  // cut short
  bad.push_back(good);
  bad.back().push_back(0);                            // trailing byte
  bad.emplace_back(good.begin(), good.begin() + 12);  // header only
  Rng noise(seed);
  for (int i = 0; i < 20; ++i) {  // garbage of the right size
    std::vector<uint8_t> g(good.size());
    for (auto& byte : g) byte = static_cast<uint8_t>(noise.NextU64());
    bad.push_back(g);
  }
  for (std::size_t i = 0; i < good.size(); ++i) {  // each single-byte corruption of the header
    if (i >= 40) break;
    std::vector<uint8_t> g = good;
    g[i] ^= 0x5a;
    bad.push_back(g);
  }
  bad.push_back(MakeUnwrappedFor(GetParam())->SaveState());  // the unwrapped env's state
  bad.push_back(MakeEnv(3)->SaveState());                    // another time limit
  for (const std::string& other : RegisteredIds()) {         // other envs, the calm one for a windy one
    if (other != GetParam()) bad.push_back(Make(other)->SaveState());
  }
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_THROW(env->RestoreState(bad[i]), InputError) << "bad state " << i;
  }
  // the failed restores left the env as it was
  EXPECT_EQ(env->SaveState(), good);
  Rng r1(seed), r2(seed);
  EXPECT_TRUE(RunRandom(*env, r1, 300) == RunRandom(*twin, r2, 300));
}

TEST_P(Conformance, RenderIsRgbAndFollowsTheState) {
  const std::unique_ptr<Env> env = MakeEnv();
  std::vector<float> obs = ObsBuffer(*env);
  env->Reset(TestSeed(8), obs);
  const cv::Mat first = env->Render();
  ASSERT_EQ(first.rows, 400);
  ASSERT_EQ(first.cols, 600);
  ASSERT_EQ(first.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(first, env->Render(), cv::NORM_L1), 0.0) << "rendering is deterministic";
  // a constant action for 40 steps moves every classic-control and Box2D system visibly
  const Action a = Constant(*env);
  for (int t = 0; t < 40; ++t) {
    if (env->Step(a, obs).done()) break;
  }
  const cv::Mat later = env->Render();
  ASSERT_EQ(later.size(), first.size());
  EXPECT_GT(cv::norm(first, later, cv::NORM_L1), 0.0);
}

std::string IdName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  std::replace_if(
      name.begin(), name.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return name;
}

INSTANTIATE_TEST_SUITE_P(AllRegistered, Conformance, ::testing::ValuesIn(RegisteredIds()), IdName);
INSTANTIATE_TEST_SUITE_P(Windy, Conformance, ::testing::Values("LunarLander-v3+wind", "LunarLanderContinuous-v3+wind"),
                         IdName);

}  // namespace
}  // namespace asyncrl::env
