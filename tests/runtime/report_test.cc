#include "asyncrl/runtime/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/eval.h"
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

}  // namespace
}  // namespace asyncrl::runtime
