#include "asyncrl/runtime/report.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/python.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

fs::path Scratch() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("asyncrl-report-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string TrainedRun(const std::string& name, uint64_t seed, bool solve) {
  const std::string d = (Scratch() / name).string();
  // limited by steps, not seconds: one thread is deterministic, whatever the machine's load
  const std::vector<std::string> overrides = {"runtime.threads=1",
                                              "runtime.seed=" + std::to_string(seed),
                                              "runtime.max_seconds=0",
                                              "runtime.log_every_s=0.1",
                                              solve ? "runtime.max_steps=3000000" : "runtime.max_steps=20000",
                                              "eval.every_steps=200000"};
  const io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml", overrides);
  TrainOptions o;
  o.run_dir = d;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  const TrainResult r = Train(c, o);
  EXPECT_EQ(r.solved, solve) << r.stop_reason;
  return d;
}

// pixels within 12 per channel of this BGR colour inside a rectangle (matplotlib
// antialiases its lines)
int CountNear(const cv::Mat& img, const cv::Scalar& bgr, cv::Rect where) {
  int n = 0;
  where &= cv::Rect(0, 0, img.cols, img.rows);
  for (int y = where.y; y < where.y + where.height; ++y) {
    for (int x = where.x; x < where.x + where.width; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      bool near = true;
      for (int c = 0; c < 3; ++c) near = near && std::abs(p[c] - static_cast<int>(bgr[c])) <= 12;
      n += near ? 1 : 0;
    }
  }
  return n;
}

const cv::Scalar kFirstRun(180, 119, 31);   // matplotlib's tab:blue (BGR)
const cv::Scalar kSecondRun(14, 127, 255);  // tab:orange

// the top-left panel of curves.png (return against env steps): 13 x 3.6 inches per row at 90 dpi
cv::Rect FirstPanel(const cv::Mat& img) { return {0, 0, img.cols / 2, 324}; }

// A solved CartPole run evaluated during training and afterwards: curves.png is a real
// PNG of two panels per row with the first run's colour in the return panel; report.md
// refers to it and has the figures, both evaluations and the config.
TEST(Report, SolvedCartPoleCurvesAndReport) {
  const std::string run = TrainedRun("solved", 5, true);  // solves at 557,855 steps
  const Policy p = LoadPolicy(run);
  const EvalResult e = Evaluate(p, {});
  std::ofstream(fs::path(run) / "eval.json") << EvalJson(p, {}, e);

  const ReportResult r = WriteReport(run);
  ASSERT_TRUE(r.plotted) << r.plot_error;
  EXPECT_EQ(r.curves_path, (fs::path(run) / "curves.png").string());
  EXPECT_GT(fs::file_size(r.curves_path), 30000u);
  const cv::Mat img = cv::imread(r.curves_path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1170);
  EXPECT_GE(img.rows, 2 * 324);  // the return panels and at least one row of losses
  EXPECT_EQ(img.rows % 324, 0);
  EXPECT_GT(CountNear(img, kFirstRun, FirstPanel(img)), 200) << "no mean-100 line";
  EXPECT_GT(r.episodes, 100);

  const std::string md = Slurp(r.report_path);
  for (const char* s : {"# Run report: solved", "| solved | yes", "final / best mean100", "Mean return 500.0",
                        "During training (`eval.csv`, ", "![learning curves](curves.png)", "```yaml\nalgo: a3c"}) {
    EXPECT_NE(md.find(s), std::string::npos) << s << " missing from:\n" << md;
  }
}

TEST(Report, OverlaysRunsInTheirOwnColours) {
  const std::string a = TrainedRun("short-a", 2, false);
  const std::string b = TrainedRun("short-b", 3, false);
  ReportOptions o;
  o.compare = {b};
  o.curves_path = (Scratch() / "compare.png").string();
  o.markdown = false;
  const ReportResult r = WriteReport(a, o);
  ASSERT_TRUE(r.plotted) << r.plot_error;
  EXPECT_TRUE(r.report_path.empty());
  const cv::Mat img = cv::imread(o.curves_path);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(CountNear(img, kFirstRun, FirstPanel(img)), 100);
  EXPECT_GT(CountNear(img, kSecondRun, FirstPanel(img)), 100);
  EXPECT_FALSE(fs::exists(fs::path(a) / "curves.png"));
}

TEST(Report, ARunWithoutEpisodesOrSummaryStillReports) {
  const fs::path run = Scratch() / "fresh";
  fs::create_directories(run);
  std::ofstream(run / "episodes.csv") << "wall_s,global_steps,worker,return,length\n";
  const ReportResult r = WriteReport(run.string());
  EXPECT_TRUE(r.plotted) << r.plot_error;
  EXPECT_TRUE(fs::exists(r.curves_path));
  EXPECT_EQ(r.episodes, 0);
  EXPECT_NE(Slurp(r.report_path).find("No summary.json yet"), std::string::npos);
}

// A killed run leaves a cut-off last line in its CSVs: the complete rows are drawn.
TEST(Report, PartialCsvsOfAKilledRunAreDrawn) {
  const fs::path run = Scratch() / "killed";
  fs::create_directories(run);
  std::ofstream(run / "episodes.csv") << "wall_s,global_steps,worker,return,length\n"
                                         "0.1,100,0,10,10\n0.3,300,0,30,30\n0.05,50,1,5,5\n0.4,400,1,4";
  std::ofstream(run / "metrics.csv") << "wall_s,global_steps,updates,episodes,mean_return_100,steps_per_s,policy_loss\n"
                                        "0.1,100,5,1,10,1000,0.5\n0.2,200,10,2,20,1100,0.4\n0.3,30";
  std::ofstream(run / "eval.csv") << "global_steps,wall_s,due_steps,episodes,mean_return,std_return,min_return,"
                                     "max_return,mean_length,eval_s,policy,epsilon\n200,0.2,200,3,9,1,8,10,9,0.01,gre";
  const ReportResult r = WriteReport(run.string());
  EXPECT_TRUE(r.plotted) << r.plot_error;
  EXPECT_EQ(r.episodes, 3);
}

// Without Python (or matplotlib) there is no plot, but report.md is written and says why.
TEST(Report, WithoutPythonReportMdSaysWhyThereIsNoPlot) {
  const fs::path run = Scratch() / "no-python";
  fs::create_directories(run);
  std::ofstream(run / "episodes.csv") << "wall_s,global_steps,worker,return,length\n0.1,100,0,10,10\n";
  ::setenv("ASYNCRL_PYTHON", "/nonexistent/python3", 1);
  const ReportResult r = WriteReport(run.string());
  ::unsetenv("ASYNCRL_PYTHON");
  EXPECT_FALSE(r.plotted);
  EXPECT_FALSE(fs::exists(run / "curves.png"));
  EXPECT_EQ(r.plot_error.rfind("curves.png was not drawn: /nonexistent/python3 ", 0), 0u) << r.plot_error;
  EXPECT_EQ(r.plot_error.find('\n'), std::string::npos) << r.plot_error;
  const std::string md = Slurp(r.report_path);
  EXPECT_NE(md.find("curves.png was not drawn"), std::string::npos) << md;
  EXPECT_EQ(md.find("![learning curves]"), std::string::npos) << md;
}

TEST(Report, BadInputIsAnInputErrorNamingTheProblem) {
  EXPECT_THROW(WriteReport((Scratch() / "no-such-run").string()), InputError);
  const fs::path not_run = Scratch() / "not-a-run";
  fs::create_directories(not_run);
  try {
    WriteReport(not_run.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no episodes.csv"), std::string::npos) << e.what();
  }
  std::ofstream(not_run / "episodes.csv") << "a,b\n1,2\n";
  try {
    WriteReport(not_run.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no column 'wall_s'"), std::string::npos) << e.what();
  }
  const fs::path fresh = Scratch() / "fresh2";
  fs::create_directories(fresh);
  std::ofstream(fresh / "episodes.csv") << "wall_s,global_steps,worker,return,length\n";
  ReportOptions o;
  o.curves_path = "/proc/asyncrl-cannot-write.png";
  try {
    WriteReport(fresh.string(), o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/asyncrl-cannot-write.png"), std::string::npos) << e.what();
  }
}

// ---- long runs: every reader streams ----

enum class Logged { kAllLegacy, kAllExact, kNone, kEmpty };

// A run directory as a long run leaves it, written here row by row. Episode i returns
// i % 100 + i / 1,000,000 (every window of 100 has the mean 49.5 + its millions), except the
// last 1,000, which return 0: the best mean100, 49.5 + the last full million, is reached
// just before them and the final one is 0. One metrics.csv row per 1,000 episodes, its
// steps/s 10,000 + row % 7 (the upper median of 4,000 rows: 10,003).
//   kAllLegacy  episodes.csv with every episode, metrics.csv without the interval_* columns,
//               no summary.json: the report has to stream episodes.csv
//   kAllExact   the same episodes.csv, metrics.csv with the interval columns, summary.json
//   kNone       runtime.episode_log none: no episodes.csv, the interval columns, no summary
//   kEmpty      an empty episodes.csv (none, as some writers leave it), the interval columns
fs::path WriteLongRun(const std::string& name, int64_t episodes, Logged logged) {
  const fs::path dir = Scratch() / name;
  fs::create_directories(dir);
  const bool exact = logged != Logged::kAllLegacy;
  std::FILE* ep = nullptr;
  if (logged == Logged::kAllLegacy || logged == Logged::kAllExact) {
    ep = std::fopen((dir / "episodes.csv").c_str(), "w");
    std::fputs("wall_s,global_steps,worker,return,length\n", ep);
  } else if (logged == Logged::kEmpty) {
    std::ofstream(dir / "episodes.csv");
  }
  std::FILE* me = std::fopen((dir / "metrics.csv").c_str(), "w");
  std::fputs("wall_s,global_steps,updates,episodes,mean_return_100,steps_per_s,policy_loss", me);
  if (exact) {
    std::fputs(
        ",interval_episodes,interval_return_mean,interval_return_min,interval_return_max,"
        "interval_return_p10,interval_return_p50,interval_return_p90,interval_length_mean",
        me);
  }
  std::fputc('\n', me);
  const auto ret = [&](int64_t i) { return i >= episodes - 1000 ? 0 : i % 100 + i / 1000000; };
  int64_t sum100 = 0;
  char line[256];
  for (int64_t i = 0; i < episodes; ++i) {
    const int64_t r = ret(i);
    sum100 += r - (i >= 100 ? ret(i - 100) : 0);
    if (ep != nullptr) {
      const int n = std::snprintf(line, sizeof line, "%.3f,%lld,%lld,%lld,%lld\n", i * 0.001,
                                  static_cast<long long>(10 * (i + 1)), static_cast<long long>(i % 16),
                                  static_cast<long long>(r), static_cast<long long>(r + 1));
      std::fwrite(line, 1, static_cast<size_t>(n), ep);
    }
    if ((i + 1) % 1000 == 0) {
      const int64_t row = i / 1000;
      std::fprintf(me, "%.3f,%lld,%lld,%lld,%.17g,%lld,0.5", i * 0.001, static_cast<long long>(10 * (i + 1)),
                   static_cast<long long>(row), static_cast<long long>(i + 1),
                   static_cast<double>(sum100) / static_cast<double>(std::min<int64_t>(i + 1, 100)),
                   static_cast<long long>(10000 + row % 7));
      if (exact) std::fputs(",1000,50,0,99,10,50,90,51", me);
      std::fputc('\n', me);
    }
  }
  if (ep != nullptr) std::fclose(ep);
  std::fclose(me);
  if (logged == Logged::kAllExact) {
    // what training knew: the report takes these, not the logs (77 and 88 are in no log)
    std::ofstream(dir / "summary.json") << "{\"solved\": false, \"final_mean_return_100\": 77, "
                                           "\"best_mean_return_100\": 88, \"global_steps\": 123, \"episodes\": 456, "
                                           "\"wall_s\": 7.5, \"steps_per_s\": 16.4, \"cpu_model\": \"Test CPU 9000\", "
                                           "\"nproc\": 64, \"version\": \"9.9.9\", \"git_commit\": \"abc1234\", "
                                           "\"git_dirty\": true}";
  }
  return dir;
}

// Runs WriteReport (without a plot) in a child whose address space may grow by at most
// `headroom` bytes over what it has at the fork; returns report.md, or fails the test.
std::string ReportUnderAddressSpaceLimit(const fs::path& run, size_t headroom) {
#if defined(ASYNCRL_SANITIZE_address) || defined(ASYNCRL_SANITIZE_thread)
  headroom = 0;  // the sanitizers' allocators reserve address space as they go: no limit
#endif
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::ifstream status("/proc/self/status");
    std::string key;
    size_t vm_kb = 0;
    while (status >> key) {
      if (key == "VmSize:") {
        status >> vm_kb;
        break;
      }
    }
    const rlimit limit{vm_kb * 1024 + headroom, vm_kb * 1024 + headroom};
    if (headroom > 0 && (vm_kb == 0 || ::setrlimit(RLIMIT_AS, &limit) != 0)) ::_exit(4);
    ::setenv("ASYNCRL_PYTHON", "/nonexistent-asyncrl/python3", 1);
    try {
      const ReportResult r = WriteReport(run.string());
      ::_exit(r.report_path.empty() ? 5 : 0);
    } catch (const std::bad_alloc&) {
      ::_exit(3);
    } catch (...) {
      ::_exit(6);
    }
  }
  int status = 0;
  EXPECT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "3: out of memory under the limit, 4: no limit set, 5/6: no report";
  return Slurp(run / "report.md");
}

void ExpectRows(const std::string& md, const std::vector<std::string>& rows) {
  for (const std::string& row : rows) EXPECT_NE(md.find(row), std::string::npos) << row << " missing from:\n" << md;
}

// 4 million episodes (a 98 MB episodes.csv) under 96 MB of address space more than the
// process has: loading the rows, or the file, into memory fails; streaming them takes a
// few MB. The figures are the exact ones of the whole file.
TEST(Report, ALongLegacyRunIsStreamedInBoundedMemory) {
  const fs::path run = WriteLongRun("long-legacy", 4000000, Logged::kAllLegacy);
  const size_t headroom = 96u << 20;
  ASSERT_GT(fs::file_size(run / "episodes.csv"), headroom);  // the file alone would not fit
  const std::string md = ReportUnderAddressSpaceLimit(run, headroom);
  ExpectRows(md, {"| final / best mean100 | 0.0 / 52.5 |", "| env steps, episodes | 40,000,000, 4,000,000 |",
                  "| wall time | 4000.0 s |", "| throughput | median of the log intervals 10,003 |",
                  "| trained on | unknown (no summary.json yet) |", "| figures from | episodes.csv (every episode)"});
  fs::remove_all(run);
}

// With summary.json and metrics.csv's exact interval columns the report reads nothing of
// episodes.csv but its header: its figures are summary.json's, the machine is the one that
// trained.
TEST(Report, AnExactRunTakesItsFiguresFromSummaryJson) {
  const fs::path run = WriteLongRun("long-exact", 1000000, Logged::kAllExact);
  const std::string md = ReportUnderAddressSpaceLimit(run, 96u << 20);
  ExpectRows(md, {"| final / best mean100 | 77.0 / 88.0 |", "| env steps, episodes | 123, 456 |",
                  "| wall time | 7.5 s |", "16 env steps/s (last session); median of the log intervals 10,003",
                  "| trained on | Test CPU 9000, 64 logical CPUs; asyncrl 9.9.9 (abc1234, dirty tree) |",
                  "| figures from | summary.json, metrics.csv (exact over every episode"});
  // a summary without provenance keys: a run from before them
  std::ofstream(run / "summary.json") << "{\"solved\": false, \"final_mean_return_100\": 77}";
  const std::string old = ReportUnderAddressSpaceLimit(run, 96u << 20);
  ExpectRows(old, {"| trained on | unknown (run predates provenance) |", "| final / best mean100 | 77.0 / 49.5 |"});
  fs::remove_all(run);
}

// runtime.episode_log none: no episodes.csv, or an empty one; metrics.csv has the figures.
TEST(Report, WithoutEpisodeLogsTheFiguresComeFromMetricsCsv) {
  for (const Logged logged : {Logged::kNone, Logged::kEmpty}) {
    const fs::path run = WriteLongRun(logged == Logged::kNone ? "long-none" : "long-empty", 2000000, logged);
    const std::string md = ReportUnderAddressSpaceLimit(run, 96u << 20);
    // mean100 at the log rows: the best is at the last row before the zeros (49.5 + 1)
    ExpectRows(md, {"| final / best mean100 | 0.0 / 50.5 |", "| env steps, episodes | 20,000,000, 2,000,000 |",
                    "| figures from | metrics.csv (exact over every episode"});
    const ScriptResult plot = RunPythonScript(std::string(ASYNCRL_SOURCE_DIR) + "/scripts/plot_run.py", {run.string()});
    EXPECT_TRUE(plot.ok) << plot.output;
    EXPECT_NE(plot.output.find("2000000 episodes"), std::string::npos) << plot.output;
    fs::remove_all(run);
  }
}

// plot_run.py streams too: a million-episode run from before the interval columns (every
// figure from episodes.csv) is drawn per bin with the python process under 200 MB (it
// held every row as Python floats before, about 400 MB).
TEST(Report, PlotRunOfAMillionEpisodesStaysSmall) {
  const fs::path run = WriteLongRun("long-plot", 1000000, Logged::kAllLegacy);
  const fs::path png = run / "curves.png";
  const ScriptResult plot =
      RunPythonScript(std::string(ASYNCRL_SOURCE_DIR) + "/scripts/plot_run.py", {run.string(), "--out", png.string()});
  ASSERT_TRUE(plot.ok) << plot.output;
  EXPECT_NE(plot.output.find("1000000 episodes"), std::string::npos) << plot.output;
  rusage children{};
  ASSERT_EQ(::getrusage(RUSAGE_CHILDREN, &children), 0);
  EXPECT_LT(children.ru_maxrss, 200 * 1024) << "peak RSS of plot_run.py, KiB";
  const cv::Mat img = cv::imread(png.string());
  ASSERT_FALSE(img.empty());
  EXPECT_GT(CountNear(img, kFirstRun, FirstPanel(img)), 200) << "no mean-100 line";
  fs::remove_all(run);
}

}  // namespace
}  // namespace asyncrl::runtime
