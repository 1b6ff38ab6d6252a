// The checks every registered env must pass (STYLE.md habit 9), run against each id of
// RegisteredIds(): an env added to the registry is covered without touching this file.
// The checks themselves are env::CheckEnv (src/env/check.cc), the code `asyncrl
// check-env` runs; this file asserts them and that they can fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>

#include "asyncrl/env/check.h"
#include "asyncrl/env/lunar_lander.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST_P(Conformance, PassesEveryCheck) {
  const CheckOptions options{.steps = 3000, .seed = testing::TestSeed(2024)};
  const std::vector<CheckResult> results = CheckEnv(GetParam(), options);
  ASSERT_EQ(results.size(), CheckNames().size());
  for (const CheckResult& r : results) EXPECT_TRUE(r.passed) << r.name << ": " << r.detail;
}

std::string IdName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  std::replace_if(
      name.begin(), name.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return name;
}

INSTANTIATE_TEST_SUITE_P(AllRegistered, Conformance, ::testing::ValuesIn(RegisteredIds()), IdName);

// A counter env that breaks determinism: a seeded Reset starts from the seed, but an
// unseeded Reset takes its start from a process-wide counter, not from the env's own
// stream, so two envs with the same seed part ways at their first episode end.
class NondeterministicReset final : public Env {
 public:
  const EnvSpec& spec() const override { return spec_; }
  const Space& observation_space() const override { return obs_; }
  const Space& action_space() const override { return act_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override {
    x_ = seed ? static_cast<float>(*seed % 5)
              : static_cast<float>(counter_++ % 7);  // 7: no period shared with the 20 resets of a run
    t_ = 0;
    obs[0] = x_;
  }
  StepResult Step(const Action&, std::span<float> obs) override {
    obs[0] = x_ + static_cast<float>(++t_);
    return {.reward = 1.0, .terminated = t_ == 10};
  }
  cv::Mat Render() const override { return cv::Mat(400, 600, CV_8UC3, cv::Scalar(t_, 0, 0)); }
  std::vector<uint8_t> SaveState() const override { return {}; }
  void RestoreState(std::span<const uint8_t>) override {}

 private:
  static inline std::atomic<int> counter_{0};
  EnvSpec spec_{.id = "test/NondeterministicReset-v0", .max_episode_steps = 50};
  Space obs_ = Space::Box({1}, {-100.0f}, {100.0f});
  Space act_ = Space::Discrete(2);
  float x_ = 0.0f;
  int t_ = 0;
};

// In a child process (a death test): the env registered there stays out of this process's
// registry, which other tests iterate.
TEST(CheckEnv, FailsANondeterministicResetNamingTheStep) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const auto run = [] {
    Register({.id = "test/NondeterministicReset-v0", .max_episode_steps = 50},
             [] { return std::make_unique<NondeterministicReset>(); });
    const std::vector<CheckResult> results = CheckEnv("test/NondeterministicReset-v0", {.steps = 200, .seed = 3});
    int code = 0;
    for (const CheckResult& r : results) {
      std::fprintf(stderr, "%s %s: %s\n", r.passed ? "pass" : "FAIL", r.name.c_str(), r.detail.c_str());
      // the failure is named where it is, not smeared over every check
      if (r.name == "same_seed_same_trajectory" && r.passed) code = 1;
      if (r.name == "spec" && !r.passed) code = 1;
    }
    std::exit(code);
  };
  // the first episode ends at step 10 and the next one starts from the shared counter
  EXPECT_EXIT(run(), ::testing::ExitedWithCode(0),
              "FAIL same_seed_same_trajectory: two envs with the same seed and actions differ at step 10 \\(after "
              "its reset\\): observation element 0");
}

// A fixed-start env (EnvSpec.deterministic_reset) whose trajectory ignores the seed too: the
// seeded_reset check must notice that the seed changes nothing.
class SeedBlind final : public Env {
 public:
  const EnvSpec& spec() const override { return spec_; }
  const Space& observation_space() const override { return obs_; }
  const Space& action_space() const override { return act_; }
  void Reset(std::optional<uint64_t>, std::span<float> obs) override { obs[0] = static_cast<float>(t_ = 0); }
  StepResult Step(const Action& a, std::span<float> obs) override {
    obs[0] = static_cast<float>(++t_ + a.index);
    return {.reward = 0.0, .terminated = t_ == 10};
  }
  cv::Mat Render() const override { return cv::Mat(400, 600, CV_8UC3, cv::Scalar(t_, 0, 0)); }
  std::vector<uint8_t> SaveState() const override { return {}; }
  void RestoreState(std::span<const uint8_t>) override {}

 private:
  EnvSpec spec_{.id = "test/SeedBlind-v0", .max_episode_steps = 50, .deterministic_reset = true};
  Space obs_ = Space::Box({1}, {-100.0f}, {100.0f});
  Space act_ = Space::Discrete(2);
  int t_ = 0;
};

TEST(CheckEnv, FailsAFixedStartEnvWhoseTrajectoryIgnoresTheSeed) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const auto run = [] {
    Register({.id = "test/SeedBlind-v0", .max_episode_steps = 50, .deterministic_reset = true},
             [] { return std::make_unique<SeedBlind>(); });
    for (const CheckResult& r : CheckEnv("test/SeedBlind-v0", {.steps = 200, .seed = 3})) {
      if (r.name == "seeded_reset") std::fprintf(stderr, "%s: %s\n", r.passed ? "pass" : "FAIL", r.detail.c_str());
    }
    std::exit(0);
  };
  EXPECT_EXIT(run(), ::testing::ExitedWithCode(0), "FAIL: seeds 3 and 4 give the same 200 steps of random play");
}

// An env under another id (everything else forwarded): the windy landers below register
// under test ids, and the checks require spec().id to be the id the env was made by.
class Renamed final : public Wrapper {
 public:
  Renamed(std::unique_ptr<Env> inner, std::string id) : Wrapper(std::move(inner)), spec_(inner_->spec()) {
    spec_.id = std::move(id);
  }
  const EnvSpec& spec() const override { return spec_; }

 private:
  EnvSpec spec_;
};

// The windy variants of both LunarLanders (env.enable_wind, Gymnasium's default wind and
// turbulence powers) pass the same checks. Registered under test ids in a child process (a
// death test), so that this process's registry, which other tests iterate, keeps only the
// built-ins.
TEST(Conformance, WindyLunarLandersPassEveryCheck) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const auto run = [] {
    int failed = 0;
    for (const std::string id : {"LunarLander-v3", "LunarLanderContinuous-v3"}) {
      EnvSpec spec = SpecOf(id);
      spec.id = "test/" + id + "-windy";
      const bool continuous = id == "LunarLanderContinuous-v3";
      Register(spec, [continuous, id = spec.id] {
        return std::make_unique<Renamed>(
            std::make_unique<LunarLander>(LunarLanderOptions{.continuous = continuous, .enable_wind = true}), id);
      });
      for (const CheckResult& r : CheckEnv(spec.id, {.steps = 3000, .seed = testing::TestSeed(2024)})) {
        if (!r.passed) {
          std::fprintf(stderr, "%s FAIL %s: %s\n", spec.id.c_str(), r.name.c_str(), r.detail.c_str());
          ++failed;
        }
      }
    }
    std::fprintf(stderr, "windy checks failed: %d\n", failed);
    std::exit(failed == 0 ? 0 : 1);
  };
  EXPECT_EXIT(run(), ::testing::ExitedWithCode(0), "windy checks failed: 0");
}

TEST(CheckEnv, UnknownIdAndTooFewStepsAreInputErrors) {
  EXPECT_THROW(CheckEnv("NoSuchEnv-v0"), InputError);
  EXPECT_THROW(CheckEnv("CartPole-v1", {.steps = 10}), InputError);
}

}  // namespace
}  // namespace asyncrl::env
