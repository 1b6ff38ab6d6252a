#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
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

io::Config Small(int64_t max_steps) {
  io::Config c;
  c.runtime.episode_log = "all";  // these tests compare episodes.csv row for row
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.a3c.t_max = 20;
  c.optim.lr = 2e-3;
  c.runtime.threads = 1;
  c.runtime.seed = 3;
  c.runtime.max_steps = max_steps;
  c.runtime.stop_on_target = false;
  c.runtime.log_every_s = 0.05;
  c.checkpoint.every_seconds = 0;
  return c;
}

// The design's promise: with one thread, training to N in one go and training to N/2,
// stopping and resuming to N give the same parameters and the same episodes.
TEST(Resume, StopAndResumeIsBitForBitTheSameRun) { ExpectStopAndResumeIsTheSameRun(Small(0), 60000, "resume"); }

// checkpoint.pause_within_iteration: a snapshot taken while the worker is paused inside an
// iteration holds the state from that iteration's start; resuming from it redoes the
// iteration and must give the same run as not stopping at all.
TEST(Resume, FromAPauseInsideAnIterationIsExact) {
  const int64_t n = 400000;
  const std::string once = TempRunDir("within-once"), split = TempRunDir("within-split");
  io::Config c = Small(n);
  c.checkpoint.pause_within_iteration = "on";
  c.checkpoint.every_steps = 40000;
  c.checkpoint.keep = 1000;
  const TrainResult a = Train(c, Quiet(once));
  ASSERT_EQ(a.stop_reason, "max_steps");
  // the snapshots taken while running (the last file is the final one, at an iteration end)
  std::vector<std::string> files = io::ListCheckpoints((fs::path(once) / "checkpoints").string());
  ASSERT_GE(files.size(), 3u) << "expected checkpoints taken while the worker ran";
  std::sort(files.begin(), files.end(), [](const std::string& x, const std::string& y) {
    return fs::last_write_time(x) < fs::last_write_time(y);
  });
  // resume from the middle one: a copy of the run directory with the later checkpoints removed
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
  ResumeOptions r = QuietResume(split);
  r.max_steps = n;
  const TrainResult b = Resume(r);
  EXPECT_EQ(b.stop_reason, "max_steps");
  EXPECT_GT(b.global_steps - 0, 0);
  EXPECT_EQ(b.global_steps, a.global_steps);
  EXPECT_EQ(b.updates, a.updates);
  EXPECT_EQ(b.episodes, a.episodes);
  EXPECT_EQ(b.params_sha256, a.params_sha256);
  EXPECT_EQ(EpisodeRows(once), EpisodeRows(split));
  fs::remove_all(once);
  fs::remove_all(split);
}

TEST(Resume, RefusesChangedKeysButAcceptsRunLengthOnes) {
  const std::string dir = TempRunDir("keys");
  Train(Small(2000), Quiet(dir));
  const std::string yaml = (fs::path(dir) / "config.yaml").string();
  const std::string original = io::ReadFile(yaml);
  io::Config edited = io::ParseConfig(original, yaml);
  edited.a3c.gamma = 0.5;
  edited.optim.lr = 0.1;
  io::WriteFileAtomic(yaml, io::ToYaml(edited));
  try {
    Resume(QuietResume(dir));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a3c.gamma, optim.lr"), std::string::npos) << e.what();
  }
  io::Config longer = io::ParseConfig(original, yaml);
  longer.runtime.max_steps = 4000;
  longer.runtime.threads = 3;
  io::WriteFileAtomic(yaml, io::ToYaml(longer));
  const TrainResult r = Resume(QuietResume(dir));
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_GE(r.global_steps, 4000);
  EXPECT_EQ(r.threads, 3);
  ASSERT_FALSE(r.notes.empty());
  // (another note may say the build differs from the checkpoint's: a dirty tree always does)
  const bool said = std::any_of(r.notes.begin(), r.notes.end(),
                                [](const std::string& n) { return n.find("workers 1..2 start fresh") != std::string::npos; });
  EXPECT_TRUE(said) << r.notes[0];
  fs::remove_all(dir);
}

TEST(Resume, MissingEmptyOrCheckpointlessRunDirectoriesAreBadInput) {
  const std::string dir = TempRunDir("missing");
  EXPECT_THROW(Resume(QuietResume(dir)), InputError);
  fs::create_directories(dir);
  EXPECT_THROW(Resume(QuietResume(dir)), InputError);
  std::ofstream(fs::path(dir) / "config.yaml") << "algo: a3c\n";
  try {
    Resume(QuietResume(dir));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no checkpoint"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::runtime
