// Every config shipped in configs/ reads, passes its checks and can start: a typo in one
// is a test failure here, not a surprise for the user who picks it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/env/ale.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/trainer.h"
#include "runtime/runtime_test_util.h"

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
    if (c.env.id.starts_with("ALE/")) {
      // the Atari configs: their ROMs cannot be had here (README, Atari). Without the ALE the
      // id is one line naming what is missing; with it, the config is checked on Tetris, the
      // one ROM there is, with everything else as shipped.
      if (!env::AleAvailable()) {
        try {
          CheckRunnable(c);
          ADD_FAILURE() << "an ALE id ran without the ALE";
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("without the Arcade Learning Environment"), std::string::npos)
              << e.what();
        }
        continue;
      }
#ifdef ASYNCRL_ALE_TEST_ROMS
      c.env.id = "ALE/Tetris-v5";
      c.env.rom_path = std::string(ASYNCRL_ALE_TEST_ROMS) + "/tetris.bin";
#else
      continue;
#endif
    }
    EXPECT_NO_THROW(CheckRunnable(c));
    // one worker of it, with its env, model and (for replay algorithms) its replay
    const auto env = MakeEnv(c);
    const nn::ModelSpec spec = MakeModelSpec(c, env->action_space());
    EXPECT_NO_THROW(MakeWorker(c, spec, 0));
  }
}

// The MinAtar ids get env.sticky_actions (auto: 0.1), env.ramping and the registry's limit
// (Freeway's 2501) or env.max_episode_steps.
TEST(MakeEnv, MinAtarGetsStickyActionsRampingAndItsLimit) {
  const auto trajectory = [](env::Env& e) {
    std::vector<float> obs(static_cast<std::size_t>(e.observation_space().Size()));
    std::vector<float> all;
    e.Reset(5, obs);
    for (int t = 0; t < 300; ++t) {
      env::Action a;
      a.index = t % 2 == 0 ? 1 : 3;  // l, r: a replaced action shows in the paddle
      if (e.Step(a, obs).done()) e.Reset(std::nullopt, obs);
      all.insert(all.end(), obs.begin(), obs.end());
    }
    return all;
  };
  io::Config c;
  c.env.id = "MinAtar/Breakout-v0";
  const auto by_default = MakeEnv(c);
  // fresh envs each time: the last executed action survives Reset (minatar.md 1.4)
  const auto with = [&](double p) { return trajectory(*env::minatar::MakeMinAtar(c.env.id, {.sticky_actions = p})); };
  const std::vector<float> a = trajectory(*by_default);
  EXPECT_EQ(a, with(0.1)) << "auto is 0.1";
  EXPECT_NE(a, with(0.3));
  c.env.sticky_actions = 0.3;
  EXPECT_EQ(trajectory(*MakeEnv(c)), with(0.3));
  c.env.ramping = false;
  const auto flat = MakeEnv(c);
  EXPECT_FALSE(dynamic_cast<env::minatar::MinAtarEnv&>(*flat).game().ramping());
  EXPECT_TRUE(dynamic_cast<env::minatar::MinAtarEnv&>(*by_default).game().ramping());
  c.env.max_episode_steps = 100;
  EXPECT_EQ(MakeEnv(c)->spec().max_episode_steps, 100);
  c.env = io::EnvConfig{};
  c.env.id = "MinAtar/Freeway-v1";
  EXPECT_EQ(MakeEnv(c)->spec().max_episode_steps, 2501);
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

// env.rescale_obs (tests/env/rescale_obs_test.cc checks the map): MakeEnv puts it inside the
// reward scaling, so the logged return stays in the env's units; with pixels it is refused.
TEST(MakeEnv, RescaleObsAppliesInsideTheRewardScaleAndIsRefusedWithPixels) {
  io::Config c;
  c.env.id = "MountainCar-v0";
  c.env.rescale_obs = true;
  c.env.reward_scale = 0.5;
  const auto env = MakeEnv(c);
  EXPECT_EQ(env->observation_space().high, (std::vector<float>{1.0f, 1.0f}));
  std::vector<float> x(2);
  env->Reset(1, x);
  env::Action a;
  a.index = 1;
  const env::StepResult r = env->Step(a, x);
  EXPECT_EQ(r.reward, -0.5);
  EXPECT_EQ(env::RawReward(*env, r), -1.0);  // the logged return stays in the env's units
  c.env.id = "CartPole-v1";
  c.env.pixels = true;
  try {
    MakeEnv(c);
    ADD_FAILURE() << "rescale_obs with pixels was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("env.rescale_obs"), std::string::npos) << e.what();
  }
}

// env.vector_action_repeat: one agent step is k env steps, the rewards summed (inside the
// reward scale, so the logged return is the env's), and MountainCar's 200-step limit ends the
// episode after 200 / k agent steps; with pixels it is refused (env.action_repeat is theirs).
TEST(MakeEnv, VectorActionRepeatSumsKStepsAndEndsAtTheTimeLimit) {
  io::Config c;
  c.env.id = "MountainCar-v0";
  c.env.vector_action_repeat = 8;
  c.env.reward_scale = 0.5;
  const auto env = MakeEnv(c);
  std::vector<float> obs(2);
  env->Reset(1, obs);
  env::Action a;
  a.index = 1;  // no push: never reaches the flag
  int steps = 0;
  env::StepResult r;
  do {
    r = env->Step(a, obs);
    ++steps;
    EXPECT_EQ(r.reward, -4.0);
    EXPECT_EQ(env::RawReward(*env, r), -8.0);
  } while (!r.done() && steps < 1000);
  EXPECT_EQ(steps, 25);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  c.env.id = "CartPole-v1";
  c.env.pixels = true;
  try {
    MakeEnv(c);
    ADD_FAILURE() << "vector_action_repeat with pixels was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("env.vector_action_repeat"), std::string::npos) << e.what();
  }
}

// The returns a run logs (episodes.csv, mean100, the solved check) are the env's own rewards,
// not the clipped or scaled ones it trains on, for every algorithm: CartPole pays 1 per step,
// so each logged return is its episode's length however small env.reward_scale is. (The
// workers' GuardedEnv once hid the ClipReward inside it: every run with reward_scale or
// clip_reward logged scaled returns and compared them with the target.)
TEST(MakeEnv, LoggedReturnsAreTheEnvsRewardsWhateverTheTrainingScale) {
  for (const char* file : {"cartpole_a3c.yaml", "cartpole_acer.yaml", "cartpole_dqn.yaml", "cartpole_nstepq.yaml",
                           "cartpole_reinforce.yaml"}) {
    SCOPED_TRACE(file);
    const io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/" + file,
                                            {"env.reward_scale=0.01", "runtime.threads=1", "runtime.seed=3",
                                             "runtime.max_seconds=0", "runtime.max_steps=3000",
                                             "checkpoint.every_seconds=0", "runtime.episode_log=all"});
    const std::string dir = test_util::TempRunDir(std::string("rawreturn-") + file);
    const TrainResult r = Train(c, test_util::Quiet(dir));
    std::ifstream in(dir + "/episodes.csv");
    std::string line;
    std::getline(in, line);
    ASSERT_EQ(line, "wall_s,global_steps,worker,return,length");
    int rows = 0;
    while (std::getline(in, line)) {
      std::stringstream row(line);
      std::string wall, steps, worker, ret, length;
      std::getline(row, wall, ',');
      std::getline(row, steps, ',');
      std::getline(row, worker, ',');
      std::getline(row, ret, ',');
      std::getline(row, length, ',');
      ASSERT_DOUBLE_EQ(std::stod(ret), std::stod(length)) << line;
      ++rows;
    }
    EXPECT_GT(rows, 10);
    EXPECT_GE(r.best_mean_return_100, 8.0) << "a random CartPole episode lasts about 22 steps";
    std::filesystem::remove_all(dir);
  }
}

TEST(ShippedConfigs, TheDefaultIsCartPoleA3C) {
  const io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml");
  EXPECT_EQ(c.algo, "a3c");
  EXPECT_EQ(c.env.id, "CartPole-v1");
  EXPECT_EQ(c.runtime.threads, 16);
}

}  // namespace
}  // namespace asyncrl::runtime
