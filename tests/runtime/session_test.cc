// The session's parts: the episode sampler and statistics of the run logger, the worker
// pool's stop-on-destroy, the signal guard, the free-space skip of the checkpointer, and a
// failed checkpoint write stopping the run cleanly.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/run_logger.h"
#include "asyncrl/runtime/signal_guard.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/runtime/worker_pool.h"
#include "asyncrl/util/error.h"
#include "runtime/runtime_test_util.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using test_util::Quiet;
using test_util::TempRunDir;

std::vector<std::vector<std::string>> ReadCsv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(EpisodeSampler, AllAndNoneKeepEverythingOrNothing) {
  EpisodeSampler all("all", 1.0, 1), none("none", 1.0, 1);
  const auto& a = all.Choose(1000, 0.001);
  EXPECT_EQ(std::count(a.begin(), a.end(), true), 1000);
  const auto& n = none.Choose(1000, 10.0);
  EXPECT_EQ(std::count(n.begin(), n.end(), true), 0);
}

TEST(EpisodeSampler, AutoKeepsEveryEpisodeUnderTheRateAndExactlyTheRateAbove) {
  EpisodeSampler s("auto", 50.0, 7);
  // the first 10,000 of a session are kept whole (a short run's file is complete)
  const auto& first = s.Choose(25000, 0.0);
  EXPECT_EQ(std::count(first.begin(), first.end(), true), 10000);
  // 40 episodes a second: all kept, second after second
  for (int i = 0; i < 20; ++i) {
    const auto& k = s.Choose(40, 1.0);
    EXPECT_EQ(std::count(k.begin(), k.end(), true), 40) << "second " << i;
  }
  // 5000 a second: 50 a second kept (the burst allowance of 2 s was refilled above)
  int64_t kept = 0;
  for (int i = 0; i < 100; ++i) {
    const auto& k = s.Choose(5000, 1.0);
    kept += std::count(k.begin(), k.end(), true);
  }
  EXPECT_GE(kept, 100 * 50);
  EXPECT_LE(kept, 100 * 50 + 100);  // at most the burst allowance more
}

// every row of a drain is equally likely to be kept: over many drains of 20 rows keeping
// 5, each position's share is 1/4 within a few standard errors
TEST(EpisodeSampler, TheSampleIsUniformOverTheRows) {
  EpisodeSampler s("auto", 5.0, 11);
  s.Choose(20000, 0.0);  // spend the first-rows allowance
  std::vector<int64_t> hits(20, 0);
  const int trials = 20000;
  for (int t = 0; t < trials; ++t) {
    const auto& k = s.Choose(20, 1.0);
    ASSERT_EQ(std::count(k.begin(), k.end(), true), 5);
    for (int i = 0; i < 20; ++i) hits[i] += k[i] ? 1 : 0;
  }
  const double p = 0.25, se = std::sqrt(p * (1 - p) / trials);
  for (int i = 0; i < 20; ++i) EXPECT_NEAR(static_cast<double>(hits[i]) / trials, p, 5 * se) << "row " << i;
}

TEST(EpisodeSampler, TheSameSeedChoosesTheSameRows) {
  EpisodeSampler a("auto", 3.0, 5), b("auto", 3.0, 5), c("auto", 3.0, 6);
  a.Choose(20000, 0.0);
  b.Choose(20000, 0.0);
  c.Choose(20000, 0.0);
  const std::vector<bool> ka = a.Choose(200, 1.0), kb = b.Choose(200, 1.0), kc = c.Choose(200, 1.0);
  EXPECT_EQ(ka, kb);
  EXPECT_NE(ka, kc);
}

TEST(RunLoggerStats, QuantilesAreNearestRankOfAllEpisodes) {
  std::vector<double> returns;
  for (int i = 100; i >= 1; --i) returns.push_back(i);  // 1..100, reversed
  const EpisodeStats s = Summarise(returns, 100 * 7.0);
  EXPECT_EQ(s.count, 100);
  EXPECT_DOUBLE_EQ(s.return_mean, 50.5);
  EXPECT_DOUBLE_EQ(s.return_min, 1);
  EXPECT_DOUBLE_EQ(s.return_max, 100);
  EXPECT_DOUBLE_EQ(s.return_p10, 10);
  EXPECT_DOUBLE_EQ(s.return_p50, 50);
  EXPECT_DOUBLE_EQ(s.return_p90, 90);
  EXPECT_DOUBLE_EQ(s.length_mean, 7.0);
  std::vector<double> one = {3.5};
  const EpisodeStats o = Summarise(one, 2);
  EXPECT_DOUBLE_EQ(o.return_p10, 3.5);
  EXPECT_DOUBLE_EQ(o.return_p90, 3.5);
  std::vector<double> none;
  EXPECT_TRUE(std::isnan(Summarise(none, 0).return_mean));
}

TEST(WorkerPool, DestroyingAStartedPoolStopsAndJoinsItsLoops) {
  std::atomic<bool> stop{false};
  std::atomic<int> exited{0};
  {
    WorkerPool pool(4, false, [](int) {});
    pool.Start(
        [&](int) {
          while (!stop.load()) std::this_thread::yield();
          exited.fetch_add(1);
        },
        [&] { stop.store(true); });
    // leaving the scope without a stop condition: the destructor must stop and join
  }
  EXPECT_EQ(exited.load(), 4);
}

TEST(WorkerPool, DestroyingAnUnstartedPoolJoinsWithoutRunningALoop) {
  std::atomic<int> built{0};
  { WorkerPool pool(3, false, [&](int) { built.fetch_add(1); }); }
  EXPECT_EQ(built.load(), 3);
}

TEST(WorkerPool, ABuildThatThrowsIsRethrownAfterEveryThreadIsBuilt) {
  std::atomic<int> built{0};
  EXPECT_THROW(WorkerPool(3, false,
                          [&](int i) {
                            built.fetch_add(1);
                            if (i == 1) throw InputError("worker 1 cannot be built");
                          }),
               InputError);
  EXPECT_EQ(built.load(), 3);
}

void Marker(int) {}

TEST(SignalGuard, RestoresThePreviousHandlersOnEveryPathOut) {
  struct sigaction mine {}, seen {};
  mine.sa_handler = Marker;
  sigemptyset(&mine.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &mine, &old_int);
  sigaction(SIGTERM, &mine, &old_term);
  try {
    SignalGuard guard(true);
    sigaction(SIGINT, nullptr, &seen);
    EXPECT_NE(seen.sa_handler, &Marker);
    throw std::runtime_error("leaving by an exception");
  } catch (const std::runtime_error&) {
  }
  sigaction(SIGINT, nullptr, &seen);
  EXPECT_EQ(seen.sa_handler, &Marker);
  sigaction(SIGTERM, nullptr, &seen);
  EXPECT_EQ(seen.sa_handler, &Marker);
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
}

io::Config CartPole(int threads, int64_t max_steps) {
  io::Config c;
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.runtime.threads = threads;
  c.runtime.max_steps = max_steps;
  c.runtime.seed = 3;
  c.runtime.log_every_s = 0.05;
  return c;
}

// metrics.csv counts every episode of its intervals, whatever episodes.csv keeps
TEST(RunLogger, IntervalColumnsCountEveryEpisodeInEveryLogMode) {
  for (const std::string mode : {"all", "auto", "none"}) {
    const std::string dir = TempRunDir("episode-log-" + mode);
    io::Config c = CartPole(2, 400000);  // ~18,000 episodes: past the first 10,000 kept whole
    // a policy that stays random keeps episodes short (~22 steps) whatever the two threads'
    // interleaving; one that learns could cross 10,000 episodes or not
    c.optim.lr = 1e-12;
    c.runtime.episode_log = mode;
    c.runtime.episode_log_rate = 20;
    const TrainResult r = Train(c, Quiet(dir));
    const auto metrics = ReadCsv(fs::path(dir) / "metrics.csv");
    ASSERT_GE(metrics.size(), 2u);
    const auto& header = metrics[0];
    const size_t col = std::find(header.begin(), header.end(), "interval_episodes") - header.begin();
    const size_t mean_col = std::find(header.begin(), header.end(), "interval_return_mean") - header.begin();
    ASSERT_LT(col, header.size());
    int64_t counted = 0;
    for (size_t i = 1; i < metrics.size(); ++i) {
      ASSERT_EQ(metrics[i].size(), header.size());
      counted += std::stoll(metrics[i][col]);
      if (std::stoll(metrics[i][col]) > 0) {
        EXPECT_GT(std::stod(metrics[i][mean_col]), 0.0);
      }
    }
    EXPECT_EQ(counted, r.episodes) << mode;
    const int64_t rows = static_cast<int64_t>(ReadCsv(fs::path(dir) / "episodes.csv").size()) - 1;
    EXPECT_EQ(rows, r.episode_rows) << mode;
    if (mode == "all") {
      EXPECT_EQ(rows, r.episodes);
    } else if (mode == "none") {
      EXPECT_EQ(rows, 0);
    } else {
      EXPECT_GT(rows, 0);
      EXPECT_LT(rows, r.episodes);  // the first 10,000, then 20 a second
      EXPECT_GE(rows, 10000);
    }
    fs::remove_all(dir);
  }
}

// a periodic checkpoint that cannot fit is skipped with a warning; the run goes on and
// ends normally with its final checkpoint
TEST(Checkpointer, SkipsAPeriodicCheckpointWhenFreeSpaceIsShort) {
  const std::string dir = TempRunDir("short-space");
  io::Config c = CartPole(1, 400000);
  c.checkpoint.every_steps = 10000;  // the main loop looks every 10 ms: several are due
  ::setenv("ASYNCRL_FREE_BYTES", "1000", 1);
  testing::internal::CaptureStderr();
  const TrainResult r = Train(c, Quiet(dir));
  const std::string err = testing::internal::GetCapturedStderr();
  ::unsetenv("ASYNCRL_FREE_BYTES");
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_GE(r.checkpoints_skipped, 3);
  EXPECT_EQ(r.checkpoints_written, 1);  // the final one, always attempted
  EXPECT_NE(err.find("skipping the checkpoint at"), std::string::npos) << err;
  EXPECT_NE(err.find("1.00 kB free"), std::string::npos) << err;
  EXPECT_EQ(io::ListCheckpoints((fs::path(dir) / "checkpoints").string()).size(), 1u);
  // with enough room, the same run writes them all
  const std::string dir2 = TempRunDir("enough-space");
  ::setenv("ASYNCRL_FREE_BYTES", "100000000000", 1);
  const TrainResult r2 = Train(c, Quiet(dir2));
  ::unsetenv("ASYNCRL_FREE_BYTES");
  EXPECT_EQ(r2.checkpoints_skipped, 0);
  EXPECT_GE(r2.checkpoints_written, 4);
  EXPECT_EQ(r2.params_sha256, r.params_sha256);  // skipping changes nothing of the training
  fs::remove_all(dir);
  fs::remove_all(dir2);
}

// A checkpoint write that fails (here: EFBIG under RLIMIT_FSIZE, in a child process) stops
// the run with an IoError naming the file; the workers were joined (the child exits
// normally), `latest` still names the newest complete checkpoint and the run resumes.
TEST(Session, AFailedCheckpointWriteStopsTheRunAndKeepsTheNewestCheckpoint) {
  const std::string dir = TempRunDir("efbig");
  io::Config c = CartPole(2, 400000);
  c.algo = "dqn";
  c.dqn.replay_capacity = 20000;
  c.dqn.replay_start = 500;
  c.checkpoint.every_steps = 3000;  // the first one fits; the replay grows past the limit
  c.checkpoint.check_free_space = false;
  const std::string message_file = dir + ".message";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit limit{600 * 1024, 600 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    int code = 0;
    try {
      Train(c, Quiet(dir));
      code = 10;
    } catch (const IoError& e) {
      std::ofstream(message_file) << e.what();
      code = 42;
    } catch (...) {
      code = 11;
    }
    std::_Exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  ASSERT_EQ(WEXITSTATUS(status), 42);
  std::ifstream in(message_file);
  std::string message((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(message.find("ckpt-"), std::string::npos) << message;
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  const std::string ckpts = (fs::path(dir) / "checkpoints").string();
  std::string loaded;
  std::vector<std::string> skipped;
  const io::Checkpoint newest = io::LoadNewestCheckpoint(ckpts, &loaded, &skipped);
  EXPECT_TRUE(skipped.empty());
  EXPECT_GT(newest.header.global_steps, 0);
  for (const auto& e : fs::directory_iterator(ckpts)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  const TrainResult resumed = Resume(test_util::QuietResume(dir, newest.header.global_steps + 4000));
  EXPECT_EQ(resumed.stop_reason, "max_steps");
  EXPECT_GE(resumed.global_steps, newest.header.global_steps + 4000);
  fs::remove_all(dir);
  fs::remove(message_file);
}

}  // namespace
}  // namespace asyncrl::runtime
