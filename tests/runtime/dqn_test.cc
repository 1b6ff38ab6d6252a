// The DQN family through the shared runtime: threads, parameter server, target network,
// checkpoints and resume.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/error.h"
#include "runtime/runtime_test_util.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using test_util::TempRunDir;
using test_util::Quiet;
using test_util::QuietResume;
using test_util::EpisodeRows;
using test_util::ExpectStopAndResumeIsTheSameRun;

// Replay DQN with every option on: Double, dueling, 3-step returns, prioritized replay
// that wraps around, a hard target copy every 250 steps.
io::Config ReplayDqn(int threads, int64_t max_steps) {
  io::Config c;
  c.runtime.episode_log = "all";  // these tests compare episodes.csv row for row
  c.algo = "dqn";
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.dqn.target = "double";
  c.dqn.dueling = true;
  c.dqn.n_step = 3;
  c.dqn.replay_capacity = 2000;
  c.dqn.replay_start = 300;
  c.dqn.update_every = 1;
  c.dqn.prioritized = true;
  c.dqn.target_update = 250;
  c.dqn.epsilon_steps = 3000;
  c.dqn.epsilon_final = 0.05;
  c.optim.lr = 1e-3;
  c.optim.rms_eps = 1e-5;
  c.optim.clip_norm = 10;
  c.runtime.threads = threads;
  c.runtime.seed = 5;
  c.runtime.max_steps = max_steps;
  c.runtime.stop_on_target = false;
  c.runtime.log_every_s = 0.05;
  c.checkpoint.every_seconds = 0;
  return c;
}

// Asynchronous n-step Q: no replay, per-thread final epsilons, soft target.
io::Config AsyncQ(int threads, int64_t max_steps) {
  io::Config c;
  c.runtime.episode_log = "all";  // these tests compare episodes.csv row for row
  c.algo = "async_q";
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.dqn.n_step = 5;
  c.dqn.t_max = 5;
  c.dqn.epsilon_draw = true;
  c.dqn.epsilon_steps = 4000;
  c.dqn.tau = 0.01;
  c.runtime.threads = threads;
  c.runtime.seed = 2;
  c.runtime.max_steps = max_steps;
  c.runtime.stop_on_target = false;
  c.runtime.log_every_s = 0.05;
  c.checkpoint.every_seconds = 0;
  return c;
}

int CountLines(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) ++n;
  return n;
}

// 16 asynchronous n-step Q workers on one server with a soft target (also run under
// ThreadSanitizer by scripts/test.sh).
TEST(DqnConcurrency, SixteenThreadsAsyncQ) {
  const std::string dir = TempRunDir("async16");
  const TrainResult r = Train(AsyncQ(16, 8000), Quiet(dir));
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_GE(r.global_steps, 8000);
  EXPECT_LT(r.global_steps, 8000 + 16 * 5);  // each worker overshoots by at most one rollout
  EXPECT_GE(r.updates, 8000 / 5);
  EXPECT_EQ(r.nonfinite_updates, 0);
  EXPECT_EQ(CountLines(fs::path(dir) / "episodes.csv"), r.episodes + 1);
  const io::Checkpoint ckpt = io::ReadCheckpointFile(r.last_checkpoint);
  EXPECT_EQ(ckpt.Section("target", "ckpt").size(), ckpt.Section("params", "ckpt").size());
  fs::remove_all(dir);
}

// 4 replay workers with a hard target (also under ThreadSanitizer).
TEST(DqnConcurrency, FourThreadsReplayDqn) {
  const std::string dir = TempRunDir("replay4");
  io::Config c = ReplayDqn(4, 3000);
  c.dqn.replay_start = 200;
  const TrainResult r = Train(c, Quiet(dir));
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_GE(r.global_steps, 3000);
  EXPECT_LT(r.global_steps, 3000 + 4);   // one step per update: at most one step over per worker
  EXPECT_GT(r.updates, 3000 - 4 * 250);  // every worker updates once per step after its ~200-step warm-up
  EXPECT_EQ(r.nonfinite_updates, 0);
  fs::remove_all(dir);
}

TEST(DqnTrainer, OneThreadIsBitForBitReproducible) {
  const std::string a = TempRunDir("det-a"), b = TempRunDir("det-b"), c = TempRunDir("det-c");
  const TrainResult ra = Train(ReplayDqn(1, 3000), Quiet(a));
  const TrainResult rb = Train(ReplayDqn(1, 3000), Quiet(b));
  io::Config other = ReplayDqn(1, 3000);
  other.runtime.seed = 6;
  const TrainResult rc = Train(other, Quiet(c));
  EXPECT_EQ(ra.global_steps, 3000);
  EXPECT_EQ(ra.params_sha256, rb.params_sha256);
  EXPECT_EQ(ra.episodes, rb.episodes);
  EXPECT_EQ(EpisodeRows(a), EpisodeRows(b));
  EXPECT_NE(ra.params_sha256, rc.params_sha256);
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(DqnResume, ReplayDqnStopAndResumeIsBitForBitTheSameRun) {
  io::Config c = ReplayDqn(1, 0);
  c.dqn.priority_beta_steps = 8000;  // beta must not depend on the session's max_steps
  ExpectStopAndResumeIsTheSameRun(c, 8000, "replay");
}

TEST(DqnResume, AsyncSarsaStopAndResumeIsBitForBitTheSameRun) {
  io::Config c = AsyncQ(1, 0);
  c.dqn.target = "sarsa";
  c.dqn.n_step = 1;
  c.dqn.tau = 0.0;
  c.dqn.target_update = 500;
  ExpectStopAndResumeIsTheSameRun(c, 6000, "sarsa");
}

TEST(DqnResume, CheckpointWithoutReplayIsSmallAndResumesWithAnEmptyReplay) {
  const std::string with = TempRunDir("with-replay"), without = TempRunDir("without-replay");
  io::Config c = ReplayDqn(1, 2000);
  c.dqn.priority_beta_steps = 4000;
  const TrainResult a = Train(c, Quiet(with));
  c.checkpoint.include_replay = false;
  const TrainResult b = Train(c, Quiet(without));
  EXPECT_EQ(a.params_sha256, b.params_sha256);  // the flag changes checkpoints only
  // the sections' bytes, decompressed (checkpoint.compression stores the replay smaller)
  const auto size = [](const std::string& p) {
    int64_t n = 0;
    for (const auto& section : io::ReadCheckpointFile(p).sections) n += static_cast<int64_t>(section.second.size());
    return n;
  };
  // 2000 entries of 4 floats + action, reward, flags, priority: > 50 KB more with the replay
  EXPECT_GT(size(a.last_checkpoint), size(b.last_checkpoint) + 50000);
  const TrainResult r = Resume(QuietResume(without, 4000));
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_GE(r.global_steps, 4000);
  EXPECT_EQ(r.nonfinite_updates, 0);
  fs::remove_all(with);
  fs::remove_all(without);
}

TEST(DqnTrainer, BadDqnConfigsAreBadInput) {
  io::Config c = ReplayDqn(1, 100);
  c.dqn.target = "sarsa";
  EXPECT_THROW(CheckRunnable(c), InputError);
  c = ReplayDqn(1, 100);
  c.env.id = "LunarLanderContinuous-v3";
  EXPECT_THROW(CheckRunnable(c), InputError);
  c = ReplayDqn(1, 0);  // prioritized, no beta horizon
  EXPECT_THROW(CheckRunnable(c), InputError);
  c = ReplayDqn(1, 100);
  c.dqn.replay_start = 1500;  // more than half of 2000
  EXPECT_THROW(CheckRunnable(c), InputError);
}

}  // namespace
}  // namespace asyncrl::runtime
