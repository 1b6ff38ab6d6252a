#include "asyncrl/runtime/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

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
  const std::vector<std::string> overrides = {"runtime.threads=1", "runtime.seed=" + std::to_string(seed),
                                              "runtime.max_seconds=0", "runtime.log_every_s=0.1",
                                              solve ? "runtime.max_steps=3000000" : "runtime.max_steps=20000"};
  const io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml", overrides);
  TrainOptions o;
  o.run_dir = d;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  const TrainResult r = Train(c, o);
  EXPECT_EQ(r.solved, solve) << r.stop_reason;
  return d;
}

// pixels of exactly this BGR colour inside a rectangle
int CountColour(const cv::Mat& img, const cv::Scalar& bgr, cv::Rect where) {
  int n = 0;
  const cv::Vec3b c(static_cast<uint8_t>(bgr[0]), static_cast<uint8_t>(bgr[1]), static_cast<uint8_t>(bgr[2]));
  for (int y = where.y; y < where.y + where.height; ++y) {
    for (int x = where.x; x < where.x + where.width; ++x) n += img.at<cv::Vec3b>(y, x) == c ? 1 : 0;
  }
  return n;
}

const cv::Scalar kFirstRun(180, 119, 31);   // the first palette colour (BGR)
const cv::Scalar kSecondRun(14, 127, 255);  // the second

// A solved CartPole run: the mean-100 curve of the return panels starts low and rises to
// the target; curves.png is drawn with it; report.md has the figures and the eval.
TEST(Report, SolvedCartPoleCurvesRiseToTheTarget) {
  const std::string run = TrainedRun("solved", 5, true);  // solves at 557,855 steps
  const Policy p = LoadPolicy(run);
  const EvalResult e = Evaluate(p, {});
  std::ofstream(fs::path(run) / "eval.json") << EvalJson(p, {}, e);

  const std::vector<io::PlotPanel> panels = CurvePanels({run});
  ASSERT_GE(panels.size(), 3u);  // two return panels and at least the losses
  for (int i = 0; i < 2; ++i) {
    const io::PlotPanel& panel = panels[static_cast<size_t>(i)];
    ASSERT_EQ(panel.series.size(), 3u);  // dots, mean-100 line, eval marker
    EXPECT_EQ(panel.series[0].style, io::PlotSeries::Style::kDots);
    const io::PlotSeries& mean = panel.series[1];
    ASSERT_GT(mean.y.size(), 100u);
    EXPECT_LT(mean.y.front(), 100.0);
    EXPECT_GE(mean.y.back(), 475.0);
    EXPECT_EQ(panel.hlines, std::vector<double>{475.0});
    EXPECT_EQ(panel.series[2].y, std::vector<double>{500.0});  // the eval marker
  }
  EXPECT_EQ(panels[0].series[0].x.size(), panels[0].series[0].y.size());

  const ReportResult r = WriteReport(run);
  EXPECT_EQ(r.curves_path, (fs::path(run) / "curves.png").string());
  EXPECT_EQ(r.panels, static_cast<int>(panels.size()));
  const cv::Mat img = cv::imread(r.curves_path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1280);
  EXPECT_EQ(img.rows, 38 + 360 * ((r.panels + 1) / 2));
  // panel 0 spans x [0, 640), y [38, 398); its plot area starts 30 px below its top, 288 px high
  const int top = 38 + 30, height = 360 - 30 - 42;
  const cv::Rect bottom_half(66, top + height / 2, 640 - 66 - 18, height / 2);
  EXPECT_GT(CountColour(img, kFirstRun, bottom_half), 10) << "the mean-100 line is not drawn";

  const std::string md = Slurp(r.report_path);
  for (const char* s : {"# Run report: solved", "| solved | yes", "final / best mean100", "Mean return 500.0",
                        "![learning curves](curves.png)", "```yaml\nalgo: a3c"}) {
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
  EXPECT_TRUE(r.report_path.empty());
  const cv::Mat img = cv::imread(o.curves_path);
  ASSERT_FALSE(img.empty());
  const cv::Rect panel0(0, 38, 640, 360);
  EXPECT_GT(CountColour(img, kFirstRun, panel0), 50);
  EXPECT_GT(CountColour(img, kSecondRun, panel0), 50);
  EXPECT_FALSE(fs::exists(fs::path(a) / "curves.png"));
}

TEST(Report, ARunWithoutEpisodesOrSummaryStillReports) {
  const fs::path run = Scratch() / "fresh";
  fs::create_directories(run);
  std::ofstream(run / "episodes.csv") << "wall_s,global_steps,worker,return,length\n";
  const ReportResult r = WriteReport(run.string());
  EXPECT_TRUE(fs::exists(r.curves_path));
  EXPECT_EQ(r.episodes, 0);
  EXPECT_NE(Slurp(r.report_path).find("No summary.json yet"), std::string::npos);
}

// A worker descheduled between stamping an episode and reporting it leaves its row late
// in episodes.csv; the curves are drawn in steps (and wall) order all the same.
TEST(Report, CurvesFollowStepsOrderEvenWhenRowsDoNot) {
  const fs::path run = Scratch() / "unsorted";
  fs::create_directories(run);
  std::ofstream(run / "episodes.csv") << "wall_s,global_steps,worker,return,length\n"
                                         "0.1,100,0,10,10\n0.3,300,0,30,30\n0.05,50,1,5,5\n0.4,400,1,40,40\n";
  const std::vector<io::PlotPanel> panels = CurvePanels({run.string()});
  ASSERT_EQ(panels.size(), 2u);
  EXPECT_EQ(panels[0].series[1].x, (std::vector<double>{50, 100, 300, 400}));
  EXPECT_EQ(panels[0].series[1].y, (std::vector<double>{5, 7.5, 15, 21.25}));
  EXPECT_EQ(panels[1].series[1].x, (std::vector<double>{0.05, 0.1, 0.3, 0.4}));
  EXPECT_TRUE(panels[0].hlines.empty());  // no summary, no config: no target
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
  EXPECT_THROW(WriteReport(fresh.string(), o), InputError);
}

}  // namespace
}  // namespace asyncrl::runtime
