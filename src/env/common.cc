#include "common.h"

#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "asyncrl/util/error.h"

namespace asyncrl::env::detail {

void ThrowBadAction(const Action& action, const Env& env) {
  const Space& space = env.action_space();
  throw InputError(Format("action ", action.index, " is not in the action space ", space.ToString(), " of ",
                          env.spec().id, " (valid: 0..", space.n - 1, ")"));
}

void ThrowStepAfterEnd(const Env& env) {
  throw InternalError(
      Format(env.spec().id, ": Step called after the episode ended (or before the first Reset); ", "call Reset first"));
}

void ThrowBadObsBuffer(std::size_t got, std::size_t expected, const Env& env) {
  throw InternalError(
      Format(env.spec().id, ": observation buffer has ", got, " floats, the observation needs ", expected));
}

namespace {
constexpr int kShift = 4;  // subpixel bits of OpenCV's drawing functions
constexpr double kSubpixel = 1 << kShift;
}  // namespace

Canvas::Canvas(int width, int height) : image_(height, width, CV_8UC3, cv::Scalar(255, 255, 255)) {}

Canvas::Canvas(cv::Mat& target, int width, int height) {
  target.create(height, width, CV_8UC3);
  // white is all bytes 255 (setTo would take a heap buffer for the pattern)
  for (int y = 0; y < height; ++y) std::memset(target.ptr(y), 255, static_cast<std::size_t>(width) * 3);
  image_ = target;
}

cv::Point Canvas::ToPixel(cv::Point2d p) const {
  // pygame draws at pixel (x, y) then flips rows: y-up pixel y lands in row height-1-y
  const double row = static_cast<double>(image_.rows - 1) - p.y;
  return cv::Point(static_cast<int>(std::lround(p.x * kSubpixel)), static_cast<int>(std::lround(row * kSubpixel)));
}

void Canvas::FillPolygon(std::span<const cv::Point2d> points, const cv::Scalar& rgb) {
  std::vector<cv::Point> px;
  px.reserve(points.size());
  for (const cv::Point2d& p : points) px.push_back(ToPixel(p));
  cv::fillConvexPoly(image_, px.data(), static_cast<int>(px.size()), rgb, cv::LINE_AA, kShift);
}

void Canvas::FillCircle(cv::Point2d center, double radius, const cv::Scalar& rgb) {
  cv::circle(image_, ToPixel(center), static_cast<int>(std::lround(radius * kSubpixel)), rgb, cv::FILLED, cv::LINE_AA,
             kShift);
}

void Canvas::Line(cv::Point2d a, cv::Point2d b, const cv::Scalar& rgb) {
  cv::line(image_, ToPixel(a), ToPixel(b), rgb, 1, cv::LINE_AA, kShift);
}

void Canvas::Polyline(std::span<const cv::Point2d> points, const cv::Scalar& rgb) {
  std::vector<cv::Point> px;
  px.reserve(points.size());
  for (const cv::Point2d& p : points) px.push_back(ToPixel(p));
  const cv::Point* pts = px.data();
  const int n = static_cast<int>(px.size());
  cv::polylines(image_, &pts, &n, 1, false, rgb, 1, cv::LINE_AA, kShift);
}

}  // namespace asyncrl::env::detail
