// ACER on the runtime: many threads (also under ThreadSanitizer: suites named
// *Concurrency*), one-thread reproducibility, and exact resume with the replays in the
// checkpoint.
#include <gtest/gtest.h>
#include <unistd.h>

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
using test_util::TempRunDir;
using test_util::Quiet;
using test_util::QuietResume;
using test_util::EpisodeRows;
using test_util::ExpectStopAndResumeIsTheSameRun;

io::Config SmallAcer(int threads, int64_t max_steps, uint64_t seed = 3) {
  io::Config c;
  c.runtime.episode_log = "all";  // these tests compare episodes.csv row for row
  c.algo = "acer";
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.acer.t_max = 20;
  c.acer.replay_ratio = 4.0;
  c.acer.replay_capacity = 2000;  // wraps within the run
  c.acer.replay_start = 200;
  c.acer.entropy_beta = 0.01;
  c.optim.lr = 1e-3;
  c.runtime.threads = threads;
  c.runtime.seed = seed;
  c.runtime.max_steps = max_steps;
  c.runtime.stop_on_target = false;
  c.runtime.log_every_s = 0.05;
  c.checkpoint.every_seconds = 0;
  return c;
}

// 16 ACER workers with replay, the average network and checkpoints taken while they run.
TEST(AcerConcurrency, SixteenThreadsShortRun) {
  const std::string dir = TempRunDir("sixteen");
  io::Config c = SmallAcer(16, 0, 1);
  c.runtime.max_seconds = 1.5;  // counted from the start: building 16 replays is slow under TSan
  c.acer.replay_start = 20;
  c.checkpoint.every_steps = 2000;  // snapshots of every worker's replay while they run,
  c.checkpoint.every_seconds = 0.1;  // also by time: a slow (sanitizer) build may not pass 2000 soon enough
  const TrainResult r = Train(c, Quiet(dir));
  EXPECT_EQ(r.stop_reason, "max_seconds");
  EXPECT_GT(r.global_steps, 2000);
  // on-policy updates alone are >= steps / 20; replay updates add about 4 per rollout
  EXPECT_GT(r.updates, 2 * r.global_steps / 20);
  EXPECT_EQ(r.nonfinite_updates, 0);
  EXPECT_GE(r.checkpoints_written, 2);  // the final one and at least one mid-run
  EXPECT_EQ(r.threads, 16);
  // the last checkpoint resumes (every worker's replay decodes)
  ResumeOptions ro = QuietResume(dir);
  ro.max_steps = r.global_steps + 2000;
  ro.max_seconds = 0;
  const TrainResult b = Resume(ro);
  EXPECT_EQ(b.stop_reason, "max_steps");
  EXPECT_LT(b.global_steps, r.global_steps + 2000 + 16 * 20);  // each worker overshoots by at most one rollout
  fs::remove_all(dir);
}

TEST(AcerTrainer, OneThreadIsBitForBitReproducible) {
  const std::string a = TempRunDir("det-a"), b = TempRunDir("det-b"), c = TempRunDir("det-c");
  const TrainResult ra = Train(SmallAcer(1, 4000, 7), Quiet(a));
  const TrainResult rb = Train(SmallAcer(1, 4000, 7), Quiet(b));
  const TrainResult rc = Train(SmallAcer(1, 4000, 8), Quiet(c));
  EXPECT_EQ(ra.params_sha256, rb.params_sha256);
  EXPECT_EQ(ra.global_steps, rb.global_steps);
  EXPECT_EQ(ra.updates, rb.updates);
  EXPECT_EQ(ra.episodes, rb.episodes);
  EXPECT_GT(ra.updates, ra.global_steps / 20 * 2);  // replay updates happened
  EXPECT_NE(ra.params_sha256, rc.params_sha256);
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

// Training to N in one go, and to N/2, stopping, resuming to N: the same parameters and
// episodes, because every worker's replay (and the average network) is in the checkpoint.
TEST(AcerResume, StopAndResumeIsBitForBitTheSameRun) { ExpectStopAndResumeIsTheSameRun(SmallAcer(1, 0), 8000, "acer"); }

// checkpoint.include_replay = false: small checkpoints, and a resumed run starts with empty
// replays (so it is not the same run, but it runs).
TEST(AcerResume, WithoutReplayTheCheckpointIsSmallAndResumes) {
  const int64_t n = 4000;
  const std::string with = TempRunDir("with"), without = TempRunDir("without");
  const TrainResult rw = Train(SmallAcer(1, n / 2), Quiet(with));
  io::Config c = SmallAcer(1, n / 2);
  c.checkpoint.include_replay = false;
  const TrainResult ro = Train(c, Quiet(without));
  EXPECT_EQ(rw.params_sha256, ro.params_sha256);  // the flag changes only what is saved
  // the sections' bytes, decompressed (checkpoint.compression stores the replay smaller)
  const auto raw_size = [](const std::string& path) {
    size_t n = 0;
    for (const auto& section : io::ReadCheckpointFile(path).sections) n += section.second.size();
    return n;
  };
  const size_t size_with = raw_size(rw.last_checkpoint), size_without = raw_size(ro.last_checkpoint);
  // 2000 steps of CartPole replay: at least 2000 * (16 + 4 + 4 + 8) bytes more
  EXPECT_GT(size_with, size_without + 2000 * 32);
  ResumeOptions r = QuietResume(without);
  r.max_steps = n;
  const TrainResult b = Resume(r);
  EXPECT_EQ(b.stop_reason, "max_steps");
  EXPECT_GE(b.global_steps, n);
  fs::remove_all(with);
  fs::remove_all(without);
}

}  // namespace
}  // namespace asyncrl::runtime
