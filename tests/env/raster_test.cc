#include "asyncrl/env/raster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace asyncrl::env {
namespace {

// The picture as doubles: its channel-0 values / 255 (the coverage of white on black).
std::vector<double> Coverage(const Raster& raster) {
  cv::Mat out;
  raster.Finish(out);
  std::vector<double> c;
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) c.push_back(out.at<cv::Vec3b>(y, x)[0] / 255.0);
  }
  return c;
}

double Sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

TEST(Raster, PixelAlignedRectangleIsExact) {
  Raster r;
  r.Begin(10, 8, 0, 0, 0);
  const RasterPoint rect[4] = {{2, 1}, {6, 1}, {6, 4}, {2, 4}};
  r.Fill(rect, 255, 255, 255);
  r.EndLayer();
  const std::vector<double> c = Coverage(r);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 10; ++x) {
      const bool inside = x >= 2 && x < 6 && y >= 1 && y < 4;
      EXPECT_EQ(c[static_cast<std::size_t>(y * 10 + x)], inside ? 1.0 : 0.0) << x << "," << y;
    }
  }
}

TEST(Raster, CoverageIsTheAreaInsideEachPixel) {
  // a rectangle from (1.25, 0.5) to (3.75, 2.5): quarter and half pixels at its edges
  Raster r;
  r.Begin(5, 3, 0, 0, 0);
  const RasterPoint rect[4] = {{1.25, 0.5}, {3.75, 0.5}, {3.75, 2.5}, {1.25, 2.5}};
  r.Fill(rect, 255, 255, 255);
  r.EndLayer();
  const std::vector<double> c = Coverage(r);
  const double expected[3][5] = {{0, 0.375, 0.5, 0.375, 0}, {0, 0.75, 1, 0.75, 0}, {0, 0.375, 0.5, 0.375, 0}};
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 5; ++x)
      EXPECT_NEAR(c[static_cast<std::size_t>(y * 5 + x)], expected[y][x], 0.5 / 255) << x << "," << y;
  }
}

TEST(Raster, TriangleAreaIsPreservedInEitherWinding) {
  for (bool reverse : {false, true}) {
    Raster r;
    r.Begin(40, 30, 0, 0, 0);
    std::vector<RasterPoint> tri = {{3.3, 2.7}, {35.1, 9.4}, {12.6, 27.2}};
    if (reverse) std::swap(tri[0], tri[2]);
    r.Fill(tri, 255, 255, 255);
    r.EndLayer();
    const double area = 0.5 * std::abs((35.1 - 3.3) * (27.2 - 2.7) - (12.6 - 3.3) * (9.4 - 2.7));
    // each pixel rounds to 1/255: the sum is within half a level per edge pixel
    EXPECT_NEAR(Sum(Coverage(r)), area, 0.5) << (reverse ? "clockwise" : "counter-clockwise");
  }
}

TEST(Raster, ClipsPolygonsLeavingThePicture) {
  // a square from (-5, -5) to (5, 5) covers exactly the 5x5 pixels at the corner
  Raster r;
  r.Begin(8, 8, 0, 0, 0);
  const RasterPoint square[4] = {{-5, -5}, {5, -5}, {5, 5}, {-5, 5}};
  r.Fill(square, 255, 255, 255);
  const RasterPoint far_right[4] = {{20, 1}, {30, 1}, {30, 6}, {20, 6}};
  r.Fill(far_right, 255, 255, 255);
  // a triangle crossing the right edge: only its inside part counts
  const RasterPoint cross[3] = {{6, 6}, {12, 6}, {6, 8}};
  r.Fill(cross, 255, 255, 255);
  r.EndLayer();
  const std::vector<double> c = Coverage(r);
  double corner = 0;
  for (std::size_t y = 0; y < 5; ++y) {
    for (std::size_t x = 0; x < 5; ++x) corner += c[y * 8 + x];
  }
  EXPECT_NEAR(corner, 25.0, 1e-9);
  // the triangle's part with x in [6, 8]: area of the whole minus the part beyond x = 8
  const double inside = 0.5 * 6 * 2 - 0.5 * 4 * (2.0 * 4 / 6);
  EXPECT_NEAR(Sum(c) - corner, inside, 0.1);
}

TEST(Raster, AbuttingPolygonsOfALayerLeaveNoSeam) {
  // two triangles sharing a diagonal fill the square exactly, without the colour below
  Raster r;
  r.Begin(6, 6, 0, 0, 0);
  const RasterPoint a[3] = {{0.3, 0.3}, {5.7, 0.3}, {5.7, 5.7}};
  const RasterPoint b[3] = {{0.3, 0.3}, {5.7, 5.7}, {0.3, 5.7}};
  r.Fill(a, 255, 255, 255);
  r.Fill(b, 255, 255, 255);
  r.EndLayer();
  cv::Mat out;
  r.Finish(out);
  for (int i = 1; i < 5; ++i) {
    EXPECT_EQ(out.at<cv::Vec3b>(i, i), cv::Vec3b(255, 255, 255)) << "diagonal pixel " << i;
  }
  // separate layers let the black show through along the shared edge
  Raster two;
  two.Begin(6, 6, 0, 0, 0);
  two.Fill(a, 255, 255, 255);
  two.EndLayer();
  two.Fill(b, 255, 255, 255);
  two.EndLayer();
  two.Finish(out);
  EXPECT_LT(out.at<cv::Vec3b>(2, 2)[0], 250);
}

TEST(Raster, LayersBlendByCoverageAndAverageColours) {
  Raster r;
  r.Begin(2, 1, 100, 50, 0);
  // the left half of pixel 0 red, the right half of pixel 0 blue, in one layer
  const RasterPoint left[4] = {{0, 0}, {0.5, 0}, {0.5, 1}, {0, 1}};
  const RasterPoint right[4] = {{0.5, 0}, {1, 0}, {1, 1}, {0.5, 1}};
  r.Fill(left, 255, 0, 0);
  r.Fill(right, 0, 0, 255);
  // and a quarter of pixel 1 white
  const RasterPoint quarter[4] = {{1, 0}, {1.25, 0}, {1.25, 1}, {1, 1}};
  r.Fill(quarter, 255, 255, 255);
  r.EndLayer();
  cv::Mat out;
  r.Finish(out);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(128, 0, 128));
  EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(139, 101, 64));  // 0.75 * (100, 50, 0) + 0.25 * 255
}

}  // namespace
}  // namespace asyncrl::env
