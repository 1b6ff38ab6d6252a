// Learning tests: each algorithm's shipped CartPole config, on one thread with a fixed seed
// (bit-for-bit reproducible), must solve CartPole-v1 (mean100 >= 475) within a bound on
// env steps, so that a regression in any algorithm fails CI, not only in A3C (whose test is
// Eval.SolvedCartPoleScoresAtLeast475Over30Episodes). The runs are limited by env steps,
// not seconds: a loaded machine changes their time, nothing else. Each bound is about 2.5
// to 4 times the steps the seed needed when the test was written (2026-12-17, noted per
// test); a broken gradient, target or return does not solve within it.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/trainer.h"
#include "runtime/runtime_test_util.h"

namespace asyncrl::runtime {
namespace {

using test_util::Quiet;
using test_util::TempRunDir;

void ExpectSolvesCartPole(const std::string& config_file, uint64_t seed, int64_t bound, const std::string& name) {
  SCOPED_TRACE(::testing::Message() << config_file << " seed " << seed);
  const io::Config c = io::LoadConfigFile(
      std::string(ASYNCRL_SOURCE_DIR) + "/configs/" + config_file,
      {"runtime.threads=1", "runtime.seed=" + std::to_string(seed), "runtime.max_seconds=0",
       "runtime.max_steps=" + std::to_string(bound), "checkpoint.every_seconds=0", "runtime.episode_log=none"});
  ASSERT_EQ(c.env.id, "CartPole-v1");
  const std::string dir = TempRunDir("learn-" + name);
  const TrainResult r = Train(c, Quiet(dir));
  EXPECT_TRUE(r.solved) << "stop reason " << r.stop_reason << " after " << r.global_steps << " env steps";
  EXPECT_EQ(r.stop_reason, "target_return");
  EXPECT_LE(r.global_steps, bound);
  std::filesystem::remove_all(dir);
}

// seed 0: solved after 131,638 env steps
TEST(Learning, AcerSolvesCartPole) { ExpectSolvesCartPole("cartpole_acer.yaml", 0, 400000, "acer"); }

// seed 0: solved after 58,176 env steps (Double, dueling, 3-step, prioritized: the shipped
// config; the config's own max_steps is 200,000)
TEST(Learning, DqnSolvesCartPole) { ExpectSolvesCartPole("cartpole_dqn.yaml", 0, 150000, "dqn"); }

// seed 0: solved after 269,902 env steps
TEST(Learning, AsyncNStepQSolvesCartPole) { ExpectSolvesCartPole("cartpole_nstepq.yaml", 0, 1000000, "nstepq"); }

// seed 2: solved after 1,168,339 env steps (REINFORCE needs whole episodes per update: its
// step counts are an order above A3C's, its time is still seconds)
TEST(Learning, ReinforceWithBaselineSolvesCartPole) {
  ExpectSolvesCartPole("cartpole_reinforce.yaml", 2, 3000000, "reinforce");
}

// seed 0: solved after 454,923 env steps
TEST(Learning, ReinforceWithoutBaselineSolvesCartPole) {
  ExpectSolvesCartPole("cartpole_reinforce_nobaseline.yaml", 0, 1500000, "reinforce-nobaseline");
}

}  // namespace
}  // namespace asyncrl::runtime
