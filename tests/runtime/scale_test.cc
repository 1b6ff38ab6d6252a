#include "asyncrl/runtime/scale.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <cstdio>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/util/affinity.h"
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
  std::ofstream(path) << "env:\n  id: CartPole-v1\nmodel:\n  hidden: [16]\na3c:\n  t_max: 10\nruntime:\n  log_every_s: 0.05\n";
  return path;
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

}  // namespace
}  // namespace asyncrl::runtime
