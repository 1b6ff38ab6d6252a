#include "asyncrl/runtime/scale.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "asyncrl/runtime/distributed.h"
#include "asyncrl/util/affinity.h"
#include "asyncrl/util/cpu_time.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("asyncrl-scale-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

std::string WriteConfig(const std::string& dir) {
  fs::create_directories(dir);
  const std::string path = (fs::path(dir) / "small.yaml").string();
  std::ofstream(path)
      << "env:\n  id: CartPole-v1\nmodel:\n  hidden: [16]\na3c:\n  t_max: 10\nruntime:\n  log_every_s: 0.05\n";
  return path;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

TEST(ScaleThreads, ParsesListsAndNamesBadEntries) {
  EXPECT_EQ(ParseThreadList("1,2,4,8,16"), (std::vector<int>{1, 2, 4, 8, 16}));
  EXPECT_EQ(ParseThreadList("3"), (std::vector<int>{3}));
  for (const std::string bad : {"0,x", "0", "1,,2", "1,2,", "", "-1", "2.5", "99999", "1,a"}) {
    try {
      ParseThreadList(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--threads"), std::string::npos) << e.what();
    }
  }
}

// A two-count study writes one csv row per run, the table and the plot; each run's
// figures are its own trainer's (1 thread: staleness exactly 0; shares sum to 1).
TEST(Scale, WritesOneRowPerRunAndTheTable) {
  const std::string dir = TempDir("study");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.threads = {1, 2};
  o.seconds = 0.4;
  o.seeds = 2;
  o.out_dir = dir;
  std::ostringstream progress;
  const ScaleResult r = RunScale(o, progress);
  ASSERT_EQ(r.runs.size(), 4u);
  for (const auto& run : r.runs) {
    EXPECT_EQ(run.result.threads, run.threads);
    EXPECT_EQ(run.result.stop_reason, "max_seconds");
    EXPECT_GT(run.result.steps_per_s, 0.0);
    ASSERT_EQ(run.result.phase_shares.size(), 8u);
    double sum = 0;
    for (double s : run.result.phase_shares) sum += s;
    EXPECT_NEAR(sum, 1.0, 1e-9);
    // one worker: nobody else updates between its sync and its apply; two: the other does
    if (run.threads == 1) {
      EXPECT_EQ(run.result.staleness_mean, 0.0);
    }
    if (run.threads == 2) {
      EXPECT_GT(run.result.staleness_mean, 0.0);
    }
    EXPECT_TRUE(fs::exists(fs::path(run.run_dir) / "summary.json"));
    // CPU-time accounting (issue 25): steps per CPU second present, finite and consistent
    // with the run's own steps and CPU seconds; CPU shares sum to 1
    const TrainResult& t = run.result;
    EXPECT_GT(t.process_cpu_s, 0.0);
    EXPECT_LE(t.process_cpu_s, t.cpu_wall_s * t.usable_cores + 0.05);
    ASSERT_TRUE(std::isfinite(t.steps_per_cpu_s)) << t.steps_per_cpu_s;
    EXPECT_GT(t.steps_per_cpu_s, 0.0);
    EXPECT_NEAR(t.steps_per_cpu_s * t.worker_cpu_s, static_cast<double>(t.global_steps), 1.0);
    EXPECT_TRUE(std::isfinite(t.cpu_of_usable));
    EXPECT_GT(t.worker_cpu_s, 0.0);
    EXPECT_LE(t.worker_cpu_s, t.process_cpu_s + 0.02);
    EXPECT_LE(t.worker_cpu_s, t.worker_wall_s + 0.02);
    ASSERT_EQ(t.phase_cpu_shares.size(), 8u);
    double cpu_sum = 0;
    for (double s : t.phase_cpu_shares) cpu_sum += s;
    EXPECT_NEAR(cpu_sum, 1.0, 1e-9);
    std::ifstream sj(fs::path(run.run_dir) / "summary.json");
    std::stringstream sjs;
    sjs << sj.rdbuf();
    EXPECT_NE(sjs.str().find("\"steps_per_cpu_s\""), std::string::npos) << sjs.str();
  }
  std::ifstream csv(fs::path(dir) / "scale.csv");
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(csv, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 6u);  // comment, header, 4 runs
  EXPECT_EQ(lines[0].rfind("# asyncrl scale; nproc=", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("threads,seed,core,steps_per_s,updates_per_s", 0), 0u) << lines[1];
  std::ifstream md(fs::path(dir) / "scale.md");
  std::stringstream mds;
  mds << md.rdbuf();
  EXPECT_NE(mds.str().find("| 2 |"), std::string::npos) << mds.str();
  EXPECT_NE(mds.str().find("steps/CPU-s | its ratio |"), std::string::npos) << mds.str();
  EXPECT_NE(lines[1].find(",stop_reason,run_dir,round,attempts,"), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find(",steps_per_cpu_s,contended,"), std::string::npos) << lines[1];
  // the plot is a real image of the size plot_scale.py draws: 12 x 4.8 inches at 110 dpi
  ASSERT_TRUE(r.plotted) << r.plot_error;
  const cv::Mat png = cv::imread((fs::path(dir) / "scale.png").string());
  ASSERT_FALSE(png.empty()) << "scale.png does not decode as an image";
  EXPECT_EQ(png.cols, 1320);
  EXPECT_EQ(png.rows, 528);
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// A plot script that fails: the study's tables are still written, there is no scale.png,
// and the result says which script failed and what it printed.
TEST(Scale, ABrokenPlotScriptLeavesNoPlotAndSaysWhy) {
  const std::string dir = TempDir("broken-plot");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.plot_script = dir + "-cfg/broken_plot.py";
  std::ofstream(o.plot_script) << "raise SystemExit('plot script broken on purpose')\n";
  o.threads = {1};
  o.seconds = 0.2;
  o.out_dir = dir;
  std::ostringstream progress;
  const ScaleResult r = RunScale(o, progress);
  EXPECT_FALSE(r.plotted);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "scale.png"));
  EXPECT_NE(r.plot_error.find("could not draw scale.png with " + o.plot_script), std::string::npos) << r.plot_error;
  EXPECT_NE(r.plot_error.find("plot script broken on purpose"), std::string::npos) << r.plot_error;
  EXPECT_TRUE(fs::exists(fs::path(dir) / "scale.csv"));
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// --per-core-baseline: one 1-thread run per core the process may use, each recorded with
// its core; the table's 1-thread rate is their mean (one seed), the speedup of 2 threads is
// against it, and the calling thread gets its own affinity back afterwards.
TEST(Scale, PerCoreBaselineRunsOnceOnEveryCoreAndAveragesThem) {
  const std::string dir = TempDir("percore");
  const std::vector<int> cores_before = ThreadCores();
  ASSERT_FALSE(cores_before.empty());
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.threads = {1, 2};
  o.seconds = 0.3;
  o.per_core_baseline = true;
  o.out_dir = dir;
  std::ostringstream progress;
  const ScaleResult r = RunScale(o, progress);
  EXPECT_EQ(ThreadCores(), cores_before);
  ASSERT_EQ(r.runs.size(), cores_before.size() + 1);
  double sum = 0;
  for (size_t i = 0; i < cores_before.size(); ++i) {
    EXPECT_EQ(r.runs[i].threads, 1);
    EXPECT_EQ(r.runs[i].core, cores_before[i]);
    EXPECT_GT(r.runs[i].result.steps_per_s, 0.0);
    sum += r.runs[i].result.steps_per_s;
  }
  EXPECT_EQ(r.runs.back().threads, 2);
  EXPECT_EQ(r.runs.back().core, -1);
  const double mean = sum / static_cast<double>(cores_before.size());
  char expect_rate[64], expect_speedup[64];
  std::snprintf(expect_rate, sizeof expect_rate, "| 1 | %.3fM | 1.00x |", mean / 1e6);
  std::snprintf(expect_speedup, sizeof expect_speedup, "| 2 | %.3fM | %.2fx |", r.runs.back().result.steps_per_s / 1e6,
                r.runs.back().result.steps_per_s / mean);
  std::ifstream md(fs::path(dir) / "scale.md");
  std::stringstream mds;
  mds << md.rdbuf();
  EXPECT_NE(mds.str().find(expect_rate), std::string::npos) << expect_rate << "\n" << mds.str();
  EXPECT_NE(mds.str().find(expect_speedup), std::string::npos) << expect_speedup << "\n" << mds.str();
  EXPECT_NE(mds.str().find("core " + std::to_string(cores_before.front()) + " "), std::string::npos) << mds.str();
  // the csv names each baseline run's core
  std::ifstream csv(fs::path(dir) / "scale.csv");
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(csv, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), cores_before.size() + 3);
  EXPECT_NE(lines[0].find("per_core_baseline=true"), std::string::npos) << lines[0];
  EXPECT_EQ(lines[1].rfind("threads,seed,core,steps_per_s", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("1,0," + std::to_string(cores_before.front()) + ",", 0), 0u) << lines[2];
  EXPECT_EQ(lines.back().rfind("2,0,,", 0), 0u) << lines.back();
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

TEST(Scale, BadInputCreatesNothing) {
  const std::string dir = TempDir("bad");
  ScaleOptions o;
  o.config_path = dir + "-missing.yaml";
  o.out_dir = dir;
  std::ostringstream progress;
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_FALSE(fs::exists(dir));
  o.config_path = WriteConfig(dir + "-cfg");
  o.seconds = 0;
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_FALSE(fs::exists(dir));
  o.seconds = 1;
  o.repeats = 0;  // --repeats below 1
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_FALSE(fs::exists(dir));
  o.repeats = 1;
  o.quiet_machine = true;
  o.retries = -1;
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_FALSE(fs::exists(dir));
  o.quiet_machine = false;
  o.retries = 2;
  o.overrides = {"a3c.t_max=0"};
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_FALSE(fs::exists(dir));
  // a per-core baseline needs the list to start with 1 thread
  o.overrides = {};
  o.threads = {2, 4};
  o.per_core_baseline = true;
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_FALSE(fs::exists(dir));
  o.threads = {1, 2, 4, 8, 16};
  o.per_core_baseline = false;
  // an output folder that already holds files is refused, and left as it was
  o.overrides = {};
  fs::create_directories(dir);
  std::ofstream(fs::path(dir) / "keep.txt") << "x";
  EXPECT_THROW(RunScale(o, progress), InputError);
  EXPECT_TRUE(fs::exists(fs::path(dir) / "keep.txt"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "scale.csv"));
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// Processes that spin on every usable core, twice over, until the object goes: the
// machine is then busy whatever else runs on it.
class CpuHogs {
 public:
  CpuHogs() {
    const int n = 2 * UsableCores();
    for (int i = 0; i < n; ++i) {
      const pid_t pid = fork();
      if (pid == 0) {
        volatile unsigned long x = 0;
        for (;;) x = x + 1;
      }
      if (pid > 0) pids_.push_back(pid);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ~CpuHogs() {
    for (pid_t p : pids_) kill(p, SIGKILL);
    for (pid_t p : pids_) waitpid(p, nullptr, 0);
  }
  size_t size() const { return pids_.size(); }

 private:
  std::vector<pid_t> pids_;
};

std::string NoOpPlot(const std::string& dir) {
  const std::string path = (fs::path(dir) / "no_plot.py").string();
  std::ofstream(path) << "pass\n";
  return path;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A study beside CPU hogs the test starts is flagged: the run, its scale.csv row, scale.md's
// column and note.
TEST(ScaleContention, ARunBesideACpuHogIsFlaggedContended) {
  const std::string dir = TempDir("hog");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.plot_script = NoOpPlot(dir + "-cfg");  // matplotlib's start is seconds on a loaded machine
  o.threads = {1, 2};
  o.seconds = 0.6;
  o.out_dir = dir;
  std::ostringstream progress;
  ScaleResult r;
  {
    const CpuHogs hogs;
    ASSERT_EQ(hogs.size(), static_cast<size_t>(2 * UsableCores()));
    r = RunScale(o, progress);
  }
  ASSERT_EQ(r.runs.size(), 2u);
  for (const auto& run : r.runs) {
    EXPECT_TRUE(run.result.contended) << "threads " << run.threads << ": CPU of usable " << run.result.cpu_of_usable
                                      << ", other load " << run.result.other_load;
    EXPECT_GT(run.result.other_load, kMaxOtherLoad) << run.threads;
  }
  const std::string md = Slurp(fs::path(dir) / "scale.md");
  EXPECT_NE(md.find("**Contended: 2 of 2 runs shared the machine**"), std::string::npos) << md;
  EXPECT_NE(md.find("| **yes** |"), std::string::npos) << md;
  EXPECT_NE(progress.str().find("CONTENDED"), std::string::npos) << progress.str();
  const std::string csv = Slurp(fs::path(dir) / "scale.csv");
  EXPECT_NE(csv.find(",true,"), std::string::npos) << csv;
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// On an idle machine the same study is not flagged; a machine that is busy before the test
// starts (a shared build host) cannot show that, and the test says so.
TEST(ScaleContention, ARunOnAnIdleMachineIsNotFlagged) {
  const CpuMeter before;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const CpuWindow w = before.Read();
  if (!std::isfinite(w.other_load) || w.other_load > kMaxOtherLoad / 2) {
    GTEST_SKIP() << "the machine is busy before the test (other processes use " << 100.0 * w.other_load
                 << "% of the usable cores): an idle-machine run cannot be measured here";
  }
  const std::string dir = TempDir("idle");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.threads = {1, 2};
  o.seconds = 0.6;
  o.out_dir = dir;
  o.plot_script = NoOpPlot(dir + "-cfg");
  std::ostringstream progress;
  const ScaleResult r = RunScale(o, progress);
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_FALSE(r.runs[0].result.contended)
      << "CPU of usable " << r.runs[0].result.cpu_of_usable << ", other load " << r.runs[0].result.other_load;
  if (UsableCores() >= 2 && !r.runs[1].result.contended) {
    // two workers on an idle machine with two cores run at once nearly all the time
    EXPECT_GT(r.runs[1].result.corun_share, 0.5) << r.runs[1].result.corun_iterations;
    EXPECT_EQ(Slurp(fs::path(dir) / "scale.md").find("**Contended"), std::string::npos);
  }
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// Co-running (worker_link.h): one worker never runs beside another, and the figure of its
// timed iterations (time-stamp ticks turned into seconds) agrees with its steps per CPU
// second from the thread clock; with two workers each co-running iteration was one during
// which the other one ran, so the share is in (0, 1] and the figure is finite.
TEST(ScaleContention, CoRunningIterationsAreThoseBesideAnotherWorker) {
  const std::string dir = TempDir("corun");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.plot_script = NoOpPlot(dir + "-cfg");
  o.threads = {1, 4};
  o.seconds = 0.8;
  o.out_dir = dir;
  std::ostringstream progress;
  const ScaleResult r = RunScale(o, progress);
  ASSERT_EQ(r.runs.size(), 2u);
  const TrainResult& one = r.runs[0].result;
  EXPECT_EQ(one.corun_iterations, 0);
  EXPECT_EQ(one.corun_share, 0.0);
  ASSERT_TRUE(std::isfinite(one.solo_steps_per_cpu_s));
  // the timed iterations are a fair sample: their rate is the thread's (within 35%: they
  // leave out the loop around the iteration and the preempted ones)
  EXPECT_GT(one.solo_steps_per_cpu_s, 0.65 * one.steps_per_cpu_s) << one.steps_per_cpu_s;
  EXPECT_LT(one.solo_steps_per_cpu_s, 1.35 * one.steps_per_cpu_s) << one.steps_per_cpu_s;
  const TrainResult& four = r.runs[1].result;
  EXPECT_GE(four.corun_share, 0.0);
  EXPECT_LE(four.corun_share, 1.0);
  if (UsableCores() >= 2 && four.corun_iterations > 0) {
    EXPECT_TRUE(std::isfinite(four.corun_steps_per_cpu_s));
  }
  const std::string md = Slurp(fs::path(dir) / "scale.md");
  EXPECT_NE(md.find("| co-running steps/CPU-s | its ratio | co-running |"), std::string::npos) << md;
  EXPECT_NE(Slurp(fs::path(dir) / "scale.csv").find(",corun_share,corun_iterations,corun_steps_per_cpu_s,"),
            std::string::npos);
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// --quiet-machine beside hogs that never stop: it waits at most its limit before each run,
// runs a disturbed run again at most --retries times (keeping the disturbed directory),
// and the run that stays is still flagged.
TEST(ScaleContention, QuietMachineWaitsAndRetriesABoundedNumberOfTimes) {
  const std::string dir = TempDir("quiet");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.plot_script = NoOpPlot(dir + "-cfg");  // matplotlib's start is seconds on a loaded machine
  o.threads = {1};
  o.seconds = 0.3;
  o.quiet_machine = true;
  o.quiet_wait_s = 0.4;
  o.retries = 1;
  o.out_dir = dir;
  std::ostringstream progress;
  ScaleResult r;
  {
    const CpuHogs hogs;
    r = RunScale(o, progress);
  }
  ASSERT_EQ(r.runs.size(), 1u);
  EXPECT_EQ(r.runs[0].attempts, 2);
  EXPECT_TRUE(r.runs[0].result.contended);
  EXPECT_GE(r.runs[0].quiet_wait_s, 0.8);  // two waits of the full limit
  EXPECT_LT(r.runs[0].quiet_wait_s, 4.0);
  EXPECT_TRUE(fs::exists(r.runs[0].run_dir + "-disturbed1"));
  EXPECT_FALSE(fs::exists(r.runs[0].run_dir + "-disturbed2"));
  EXPECT_NE(progress.str().find("running it again"), std::string::npos) << progress.str();
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// --repeats interleaves the thread counts over rounds; --ceiling runs one 1-thread
// asyncrl process per usable core at the start of each round, and every run of a round is
// reported against that round's ceiling.
TEST(Scale, RepeatsInterleaveRoundsAndTheCeilingIsMeasuredInEachRound) {
  const std::string dir = TempDir("repeats");
  ScaleOptions o;
  o.config_path = WriteConfig(dir + "-cfg");
  o.plot_script = NoOpPlot(dir + "-cfg");  // matplotlib's start is seconds on a loaded machine
  o.threads = {1, 2};
  o.seconds = 0.2;
  o.repeats = 2;
  o.ceiling = true;
  o.asyncrl_exe = ASYNCRL_CLI_PATH;
  o.out_dir = dir;
  std::ostringstream progress;
  const ScaleResult r = RunScale(o, progress);
  ASSERT_EQ(r.runs.size(), 4u);
  const int expect[4][2] = {{1, 0}, {2, 0}, {1, 1}, {2, 1}};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(r.runs[k].threads, expect[k][0]);
    EXPECT_EQ(r.runs[k].round, expect[k][1]);
    EXPECT_NE(r.runs[k].run_dir.find("-round" + std::to_string(expect[k][1])), std::string::npos);
  }
  ASSERT_EQ(r.ceilings.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const ScaleCeiling& c = r.ceilings[k];
    EXPECT_TRUE(c.error.empty()) << c.error;
    EXPECT_EQ(c.round, k);
    EXPECT_EQ(c.processes, UsableCores());
    EXPECT_GT(c.steps_per_s, 0.0);
    EXPECT_TRUE(std::isfinite(c.steps_per_cpu_s));
    EXPECT_EQ(r.runs[2 * k].ceiling_steps_per_s, c.steps_per_s);
    EXPECT_EQ(r.runs[2 * k + 1].ceiling_steps_per_s, c.steps_per_s);
    // the baseline per CPU-second of the same round, beside steps/s
    EXPECT_EQ(r.runs[2 * k].ceiling_steps_per_cpu_s, c.steps_per_cpu_s);
    EXPECT_EQ(r.runs[2 * k + 1].ceiling_steps_per_cpu_s, c.steps_per_cpu_s);
  }
  EXPECT_NE(Slurp(fs::path(dir) / "scale.md").find("| of ceiling | CPU-s of ceiling |"), std::string::npos);
  // scale.csv's column: each run's round's ceiling per CPU-second, finite
  {
    std::ifstream in(fs::path(dir) / "scale.csv");
    std::string line, header;
    std::getline(in, line);  // the # line
    std::getline(in, header);
    const auto cols = SplitCsv(header);
    const auto col = std::find(cols.begin(), cols.end(), "ceiling_steps_per_cpu_s") - cols.begin();
    ASSERT_LT(static_cast<size_t>(col), cols.size()) << header;
    int rows = 0;
    while (std::getline(in, line)) {
      const auto cells = SplitCsv(line);
      ASSERT_LT(static_cast<size_t>(col), cells.size());
      EXPECT_TRUE(std::isfinite(std::stod(cells[static_cast<size_t>(col)]))) << line;
      ++rows;
    }
    EXPECT_EQ(rows, 4);
  }
  EXPECT_TRUE(fs::exists(fs::path(dir) / "ceiling.csv"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "ceiling-round1" / "proc0" / "summary.json"));
  fs::remove_all(dir);
  fs::remove_all(dir + "-cfg");
}

// --ranks (issue 21): what cannot work is refused before anything is created, naming the
// flag; the multi-process study itself is tested with mpirun (tests/mpi, scale_ranks).
TEST(ScaleRanks, BadRankStudiesAreOneLineAndCreateNothing) {
  EXPECT_EQ(ParseThreadList("1,2,4", "--ranks"), (std::vector<int>{1, 2, 4}));
  try {
    ParseThreadList("1,0", "--ranks");
    ADD_FAILURE() << "accepted a rank count 0";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--ranks: '0' is not a rank count"), std::string::npos) << e.what();
  }
  const std::string dir = TempDir("ranks-bad");
  ScaleOptions base;
  base.config_path = WriteConfig(dir + "-cfg");
  base.out_dir = dir;
  base.ranks = {1, 2};
  const auto refused = [&](ScaleOptions o, const std::string& expect) {
    std::ostringstream progress;
    try {
      RunScale(o, progress);
      ADD_FAILURE() << "accepted; expected: " << expect;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir)) << "created " << dir << " for: " << expect;
  };
  ScaleOptions o = base;
  o.threads = {1, 2};
  refused(o, "give one thread count per rank");
  o = base;
  o.threads = {3};
  o.split_threads = true;
  refused(o, "3 threads cannot be dealt over 2 ranks evenly");
  o = base;
  o.threads = {2};
  o.pin = true;
  refused(o, "--pin and --ranks do not go together");
  o = base;
  o.threads = {2};
  o.per_core_baseline = true;
  refused(o, "--per-core-baseline and --ranks do not go together");
  o = base;
  o.threads = {2};
  o.mpirun = "/nonexistent/mpirun";
  refused(o, BuiltWithMpi() ? "cannot find '/nonexistent/mpirun'" : "built without MPI");
  o = base;
  o.ranks = {};
  o.split_threads = true;
  refused(o, "--split-threads needs --ranks");
  // dealt over the ranks, or per rank
  o = base;
  o.threads = {8};
  o.split_threads = true;
  EXPECT_EQ(ThreadsPerRank(o, 2), 4);
  o.split_threads = false;
  EXPECT_EQ(ThreadsPerRank(o, 2), 8);
  fs::remove_all(dir + "-cfg");
}

}  // namespace
}  // namespace asyncrl::runtime
