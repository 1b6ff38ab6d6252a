#include "asyncrl/env/guard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "asyncrl/env/registry.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

// CartPole with a fault injected at one step
class Faulty final : public Env {
 public:
  enum class Fault { kNone, kNan, kThrow, kInfReward };
  Faulty(Fault fault, int at) : inner_(Make("CartPole-v1")), fault_(fault), at_(at) {}
  const EnvSpec& spec() const override { return inner_->spec(); }
  const Space& observation_space() const override { return inner_->observation_space(); }
  const Space& action_space() const override { return inner_->action_space(); }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override { inner_->Reset(seed, obs); }
  StepResult Step(const Action& a, std::span<float> obs) override {
    StepResult r = inner_->Step(a, obs);
    if (++t_ != at_) return r;
    if (fault_ == Fault::kNan) obs[2] = std::numeric_limits<float>::quiet_NaN();
    if (fault_ == Fault::kThrow) throw std::runtime_error("solver diverged");
    if (fault_ == Fault::kInfReward) r.reward = std::numeric_limits<double>::infinity();
    return r;
  }
  cv::Mat Render() const override { return inner_->Render(); }
  std::vector<uint8_t> SaveState() const override { return inner_->SaveState(); }
  void RestoreState(std::span<const uint8_t> b) override { inner_->RestoreState(b); }

 private:
  std::unique_ptr<Env> inner_;
  Fault fault_;
  int at_, t_ = 0;
};

std::string FailureAt(Faulty::Fault fault) {
  GuardedEnv env(std::make_unique<Faulty>(fault, 5), 3);
  std::vector<float> obs = testing::ObsBuffer(env);
  env.Reset(1, obs);
  for (int t = 0; t < 8; ++t) {
    try {
      env.Step(testing::Act(t % 2), obs);
    } catch (const EnvFailure& e) {
      return e.what();
    }
  }
  return "";
}

TEST(GuardedEnv, NamesTheEnvTheWorkerAndTheStepOfAFault) {
  EXPECT_EQ(FailureAt(Faulty::Fault::kNan),
            "env CartPole-v1, worker 3, step 5: observation element 2 is nan after Step");
  EXPECT_EQ(FailureAt(Faulty::Fault::kThrow), "env CartPole-v1, worker 3, step 5: Step threw: solver diverged");
  EXPECT_EQ(FailureAt(Faulty::Fault::kInfReward), "env CartPole-v1, worker 3, step 5: reward inf");
  EXPECT_EQ(FailureAt(Faulty::Fault::kNone), "");
}

TEST(GuardedEnv, AWrongSizedBufferIsNamed) {
  GuardedEnv env(Make("CartPole-v1"), 0);
  std::vector<float> obs(5);
  try {
    env.Reset(1, obs);
    FAIL() << "expected EnvFailure";
  } catch (const EnvFailure& e) {
    EXPECT_STREQ(e.what(), "env CartPole-v1, worker 0, step 0: an observation buffer of 5 floats for Box(4)");
  }
}

TEST(GuardedEnv, ForwardsEverythingElseUnchanged) {
  GuardedEnv guarded(Make("CartPole-v1"), 0);
  const std::unique_ptr<Env> plain = Make("CartPole-v1");
  std::vector<float> a = testing::ObsBuffer(*plain), b = a;
  guarded.Reset(7, a);
  plain->Reset(7, b);
  Rng r1(7), r2(7);
  EXPECT_TRUE(testing::RunRandom(guarded, r1, 600) == testing::RunRandom(*plain, r2, 600));
  EXPECT_EQ(guarded.SaveState(), plain->SaveState());
  EXPECT_EQ(guarded.steps(), 600);
}

}  // namespace
}  // namespace asyncrl::env
