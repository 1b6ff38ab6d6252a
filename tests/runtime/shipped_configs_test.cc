// Every config shipped in configs/ reads, passes its checks and can start: a typo in one
// is a test failure here, not a surprise for the user who picks it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "asyncrl/env/pixels.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/trainer.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> ShippedConfigs() {
  std::vector<std::string> paths;
  for (const auto& e : fs::directory_iterator(fs::path(ASYNCRL_SOURCE_DIR) / "configs")) {
    if (e.path().extension() == ".yaml") paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

TEST(ShippedConfigs, EveryOneReadsChecksAndBuildsItsWorkers) {
  const std::vector<std::string> paths = ShippedConfigs();
  ASSERT_GE(paths.size(), 10u);  // the ones the README lists
  for (const std::string& path : paths) {
    SCOPED_TRACE(path);
    io::Config c;
    ASSERT_NO_THROW(c = io::LoadConfigFile(path));
    EXPECT_NO_THROW(CheckRunnable(c));
    // one worker of it, with its env, model and (for replay algorithms) its replay
    const auto env = MakeEnv(c);
    const nn::ModelSpec spec = MakeModelSpec(c, env->action_space());
    EXPECT_NO_THROW(MakeWorker(c, spec, 0));
  }
}

// env.reward_scale reaches the env without pixels too: the agent trains on the scaled
// reward, the episode return is summed from the env's own.
TEST(MakeEnv, RewardScaleAppliesWithoutPixels) {
  io::Config c;
  c.env.id = "CartPole-v1";
  c.env.reward_scale = 0.25;
  const auto env = MakeEnv(c);
  std::vector<float> obs(static_cast<std::size_t>(env->observation_space().Size()));
  env->Reset(1, obs);
  env::Action a;
  a.index = 0;
  const env::StepResult r = env->Step(a, obs);
  EXPECT_EQ(r.reward, 0.25);
  EXPECT_EQ(env::RawReward(*env, r), 1.0);
  c.env.reward_scale = 1.0;
  const auto plain = MakeEnv(c);
  plain->Reset(1, obs);
  EXPECT_EQ(plain->Step(a, obs).reward, 1.0);
}

TEST(ShippedConfigs, TheDefaultIsCartPoleA3C) {
  const io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml");
  EXPECT_EQ(c.algo, "a3c");
  EXPECT_EQ(c.env.id, "CartPole-v1");
  EXPECT_EQ(c.runtime.threads, 16);
}

}  // namespace
}  // namespace asyncrl::runtime
