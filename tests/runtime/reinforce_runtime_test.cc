// REINFORCE in the runtime: stopping and resuming a one-thread run changes nothing, also when
// the stop falls inside an episode (the cap cuts CartPole's episodes into several updates)
// and when the snapshot is taken while the worker is paused inside an iteration.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/trainer.h"
#include "runtime/runtime_test_util.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using test_util::EpisodeRows;
using test_util::ExpectStopAndResumeIsTheSameRun;
using test_util::Quiet;
using test_util::QuietResume;
using test_util::TempRunDir;

io::Config SmallReinforce(bool baseline) {
  io::Config c;
  c.algo = "reinforce";
  c.runtime.episode_log = "all";
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.reinforce.max_steps_per_update = 7;  // most stops fall inside an episode
  c.reinforce.baseline = baseline ? "value" : "none";
  c.reinforce.normalize = !baseline;
  c.optim.lr = 3e-3;
  c.runtime.threads = 1;
  c.runtime.seed = 4;
  c.runtime.stop_on_target = false;
  c.runtime.log_every_s = 0.05;
  c.checkpoint.every_seconds = 0;
  return c;
}

TEST(ReinforceResume, StopAndResumeInsideAnEpisodeIsBitForBitTheSameRun) {
  ExpectStopAndResumeIsTheSameRun(SmallReinforce(true), 30001, "reinforce");
  ExpectStopAndResumeIsTheSameRun(SmallReinforce(false), 30001, "reinforce-none");
}

// checkpoint.pause_within_iteration on: snapshots taken inside iterations hold the state of
// the iteration's start; resuming from one in the middle redoes that iteration exactly.
TEST(ReinforceResume, FromAPauseInsideAnIterationIsExact) {
  // long enough that the main thread, which polls every 10 ms, sees several checkpoint
  // steps pass even on a fast idle machine (60,000 steps took 35 ms there: 2 checkpoints)
  const int64_t n = 600000;
  const std::string once = TempRunDir("reinforce-within-once"), split = TempRunDir("reinforce-within-split");
  io::Config c = SmallReinforce(true);
  c.reinforce.max_steps_per_update = 500;  // whole episodes: the pauses fall inside them
  c.runtime.max_steps = n;
  c.checkpoint.pause_within_iteration = "on";
  c.checkpoint.every_steps = 50003;
  c.checkpoint.keep = 1000;
  const TrainResult a = Train(c, Quiet(once));
  ASSERT_EQ(a.stop_reason, "max_steps");
  std::vector<std::string> files = io::ListCheckpoints((fs::path(once) / "checkpoints").string());
  ASSERT_GE(files.size(), 3u);
  std::sort(files.begin(), files.end(),
            [](const std::string& x, const std::string& y) { return fs::last_write_time(x) < fs::last_write_time(y); });
  const std::string mid = files[files.size() / 2 - 1];
  fs::copy(once, split, fs::copy_options::recursive);
  for (const auto& f : files) {
    if (f != mid && fs::last_write_time(f) >= fs::last_write_time(mid)) {
      fs::remove(fs::path(split) / "checkpoints" / fs::path(f).filename());
    }
  }
  {
    std::ofstream latest(fs::path(split) / "checkpoints" / "latest", std::ios::trunc);
    latest << fs::path(mid).filename().string() << "\n";
  }
  const TrainResult b = Resume(QuietResume(split, n));
  EXPECT_EQ(b.stop_reason, "max_steps");
  EXPECT_EQ(b.global_steps, a.global_steps);
  EXPECT_EQ(b.updates, a.updates);
  EXPECT_EQ(b.episodes, a.episodes);
  EXPECT_EQ(b.params_sha256, a.params_sha256);
  EXPECT_EQ(EpisodeRows(once), EpisodeRows(split));
  fs::remove_all(once);
  fs::remove_all(split);
}

}  // namespace
}  // namespace asyncrl::runtime
