#include "asyncrl/runtime/trainer.h"
#include "runtime/runtime_test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/run_logger.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using test_util::TempRunDir;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int CountLines(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) ++n;
  return n;
}

io::Config SmallCartPole(int threads, int64_t max_steps, uint64_t seed) {
  io::Config c;
  c.runtime.episode_log = "all";  // these tests compare episodes.csv row for row
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.runtime.threads = threads;
  c.runtime.max_steps = max_steps;
  c.runtime.seed = seed;
  c.runtime.log_every_s = 0.2;
  return c;
}

TrainResult RunQuiet(const io::Config& c, const std::string& dir) {
  TrainOptions o;
  o.run_dir = dir;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  return Train(c, o);
}

// 16 workers on one server (also run under ThreadSanitizer by scripts/test.sh).
TEST(TrainerConcurrency, SixteenWorkersCountersAndFilesAgree) {
  const std::string dir = TempRunDir("sixteen");
  const TrainResult r = RunQuiet(SmallCartPole(16, 20000, 1), dir);
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_GE(r.global_steps, 20000);
  EXPECT_LT(r.global_steps, 20000 + 16 * 5);  // each worker overshoots by at most one rollout
  EXPECT_GT(r.updates, 20000 / 5 - 1);
  EXPECT_EQ(r.threads, 16);
  // one episodes.csv row per finished episode, plus the header
  EXPECT_EQ(CountLines(fs::path(dir) / "episodes.csv"), r.episodes + 1);
  const std::string metrics = Slurp(fs::path(dir) / "metrics.csv");
  EXPECT_EQ(metrics.rfind("wall_s,global_steps,updates,episodes,mean_return_100,steps_per_s,", 0), 0u);
  const std::string summary = Slurp(fs::path(dir) / "summary.json");
  EXPECT_NE(summary.find("\"params_sha256\": \"" + r.params_sha256 + "\""), std::string::npos);
  EXPECT_NE(summary.find("\"stop_reason\": \"max_steps\""), std::string::npos);
  EXPECT_EQ(r.params_sha256.size(), 64u);
  const std::string config = Slurp(fs::path(dir) / "config.yaml");
  EXPECT_NE(config.find("target_return: 475"), std::string::npos);  // resolved from the env
  fs::remove_all(dir);
}

TEST(Trainer, OneThreadIsBitForBitReproducible) {
  const std::string a = TempRunDir("det-a"), b = TempRunDir("det-b"), c = TempRunDir("det-c");
  const TrainResult ra = RunQuiet(SmallCartPole(1, 3000, 7), a);
  const TrainResult rb = RunQuiet(SmallCartPole(1, 3000, 7), b);
  const TrainResult rc = RunQuiet(SmallCartPole(1, 3000, 8), c);
  EXPECT_EQ(ra.params_sha256, rb.params_sha256);
  EXPECT_EQ(ra.global_steps, rb.global_steps);
  EXPECT_EQ(ra.episodes, rb.episodes);
  EXPECT_NE(ra.params_sha256, rc.params_sha256);
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Trainer, StopsWhenTheTargetIsReached) {
  const std::string dir = TempRunDir("target");
  io::Config c = SmallCartPole(2, 2'000'000, 3);
  c.runtime.target_return = 30.0;  // a random policy gets ~22; a little learning passes 30
  const TrainResult r = RunQuiet(c, dir);
  EXPECT_EQ(r.stop_reason, "target_return");
  EXPECT_TRUE(r.solved);
  EXPECT_GE(r.best_mean_return_100, 30.0);  // other workers keep finishing episodes after the stop
  EXPECT_GT(r.solved_at_steps, 0);
  fs::remove_all(dir);
}

TEST(Trainer, BadInputLeavesNoRunDirectory) {
  const std::string dir = TempRunDir("bad");
  io::Config c = SmallCartPole(1, 100, 0);
  c.env.id = "CartPol-v1";
  EXPECT_THROW(RunQuiet(c, dir), InputError);
  EXPECT_FALSE(fs::exists(dir));
  c.env.id = "CartPole-v1";
  c.model.torso = "nature_cnn";  // an image torso on a vector observation
  EXPECT_THROW(RunQuiet(c, dir), InputError);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(Trainer, RefusesToOverwriteARun) {
  const std::string dir = TempRunDir("exists");
  fs::create_directories(dir);
  std::ofstream(fs::path(dir) / "metrics.csv") << "precious\n";
  EXPECT_THROW(RunQuiet(SmallCartPole(1, 100, 0), dir), InputError);
  EXPECT_EQ(Slurp(fs::path(dir) / "metrics.csv"), "precious\n");
  fs::remove_all(dir);
}

// TrainOptions::on_metrics_row and stop_requested (the Python module's callback, issue 19):
// every metrics.csv row reaches the hook with the file's columns, on the session's main
// thread, and stop_requested stops the run with stop_reason "callback" (exit code 0).
TEST(TrainerHooks, RowsReachTheHookAndStopRequestedStops) {
  const std::string dir = TempRunDir("hooks");
  io::Config c = SmallCartPole(2, 100'000'000, 4);
  // the hook is the only stop: a fast machine solved CartPole before the third row (CI,
  // 2026-12-24: stop_reason target_return after 2 rows)
  c.runtime.stop_on_target = false;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> columns;
  std::set<std::thread::id> threads;
  TrainOptions o;
  o.run_dir = dir;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  o.on_metrics_row = [&](const std::vector<std::string>& cols, const std::vector<std::string>& row) {
    columns = cols;
    rows.push_back(row);
    threads.insert(std::this_thread::get_id());
  };
  o.stop_requested = [&] { return rows.size() >= 3; };
  const TrainResult r = Train(c, o);
  EXPECT_EQ(r.stop_reason, "callback");
  EXPECT_EQ(ExitCode(r), 0);
  EXPECT_EQ(rows.size(), 4u);  // three, then the final row written at the stop
  EXPECT_EQ(threads, std::set<std::thread::id>{std::this_thread::get_id()});
  EXPECT_EQ(columns, MetricsHeader());
  std::ifstream in(fs::path(dir) / "metrics.csv");
  std::string line;
  std::getline(in, line);  // the header
  for (const auto& row : rows) {
    ASSERT_TRUE(std::getline(in, line));
    std::string joined;
    for (size_t i = 0; i < row.size(); ++i) joined += (i ? "," : "") + row[i];
    EXPECT_EQ(line, joined);
  }
  EXPECT_NE(Slurp(fs::path(dir) / "summary.json").find("\"stop_reason\": \"callback\""), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::runtime
