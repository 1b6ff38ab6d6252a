#include "asyncrl/io/plot.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "asyncrl/util/error.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

int CountColour(const cv::Mat& img, const cv::Scalar& bgr, cv::Rect where) {
  int n = 0;
  const cv::Vec3b c(static_cast<uint8_t>(bgr[0]), static_cast<uint8_t>(bgr[1]), static_cast<uint8_t>(bgr[2]));
  for (int y = where.y; y < where.y + where.height; ++y) {
    for (int x = where.x; x < where.x + where.width; ++x) n += img.at<cv::Vec3b>(y, x) == c ? 1 : 0;
  }
  return n;
}

TEST(Plot, NiceTicksAreRoundAndCoverTheRange) {
  EXPECT_EQ(NiceTicks(0, 500, 5), (std::vector<double>{0, 100, 200, 300, 400, 500}));
  const std::vector<double> t = NiceTicks(0.13, 0.57, 4);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_NEAR(t[0], 0.2, 1e-12);
  EXPECT_NEAR(t[3], 0.5, 1e-12);
  EXPECT_EQ(NiceTicks(-25, 525, 5), (std::vector<double>{0, 100, 200, 300, 400, 500}));
  EXPECT_EQ(NiceTicks(0, 2.2e6, 6), (std::vector<double>{0, 500e3, 1e6, 1.5e6, 2e6}));
  EXPECT_TRUE(NiceTicks(1, 1, 5).empty());
  EXPECT_TRUE(NiceTicks(0, NAN, 5).empty());
}

TEST(Plot, TickLabelsAreShort) {
  EXPECT_EQ(TickLabel(1.5e6, 5e5), "1.5M");
  EXPECT_EQ(TickLabel(2e6, 5e5), "2.0M");
  EXPECT_EQ(TickLabel(200e3, 100e3), "200k");
  EXPECT_EQ(TickLabel(0.0, 100), "0");
  EXPECT_EQ(TickLabel(500, 100), "500");
  EXPECT_EQ(TickLabel(0.25, 0.05), "0.25");
  EXPECT_EQ(TickLabel(-1.3, 0.1), "-1.3");
  EXPECT_EQ(TickLabel(2e-4, 1e-4), "2.0e-04");
}

TEST(Plot, SeriesAreDrawnInTheirColoursWhereTheirDataIs) {
  const cv::Scalar red(0, 0, 255), light(200, 200, 255);
  PlotPanel rising;
  rising.title = "rising";
  PlotSeries dots;
  dots.style = PlotSeries::Style::kDots;
  dots.color = light;
  PlotSeries line;
  line.color = red;
  line.label = "mean";
  for (int i = 0; i <= 100; ++i) {
    dots.x.push_back(i);
    dots.y.push_back(i % 7 == 0 ? 0.0 : 5.0 * i);
    line.x.push_back(i);
    line.y.push_back(5.0 * i);
  }
  rising.series = {dots, line};
  rising.hlines = {475};
  PlotPanel empty;
  empty.title = "nothing";
  PlotSeries nan_only;
  nan_only.x = {NAN};
  nan_only.y = {1.0};
  nan_only.color = red;
  empty.series.push_back(nan_only);
  const cv::Size panel(400, 300);
  const cv::Mat img = DrawPanels({rising, empty}, 2, panel, "figure");
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.cols, 800);
  EXPECT_EQ(img.rows, 38 + 300);
  const int top = 38;
  // the rising line: in the left panel's lower left and upper right quarters, not the upper left
  const cv::Rect lower_left(0, top + 150, 200, 150), upper_right(200, top, 200, 150), upper_left(70, top + 60, 110, 90);
  EXPECT_GT(CountColour(img, red, lower_left), 20);
  EXPECT_GT(CountColour(img, red, upper_right), 20);
  EXPECT_EQ(CountColour(img, red, upper_left), 0);
  EXPECT_GT(CountColour(img, light, cv::Rect(0, top, 400, 300)), 100);
  // the panel with only non-finite data draws no data
  EXPECT_EQ(CountColour(img, red, cv::Rect(400, top, 400, 300)), 0);
}

TEST(Plot, WritesAPngAtomically) {
  const fs::path dir = fs::temp_directory_path() / ("asyncrl-plot-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const cv::Mat img(50, 80, CV_8UC3, cv::Scalar(10, 20, 30));
  const std::string path = (dir / "p.png").string();
  WritePng(path, img);
  const cv::Mat back = cv::imread(path);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
  EXPECT_THROW(WritePng("/proc/asyncrl-cannot-write.png", img), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::io
