// Helpers shared by the env implementations (not part of the public API).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string_view>

#include "asyncrl/env/env.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env::detail {

// A stable 64-bit id of an env id string (FNV-1a), the RNG stream of that env.
constexpr uint64_t StreamId(std::string_view id) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : id) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The seed an env of `id` reseeds its Rng with on Reset(seed).
constexpr uint64_t EnvSeed(uint64_t seed, std::string_view id) { return DeriveSeed(seed, StreamId(id)); }

// The cold paths of the checks below; they ask `env` for its id and spaces.
[[noreturn]] void ThrowBadAction(const Action& action, const Env& env);
[[noreturn]] void ThrowStepAfterEnd(const Env& env);
[[noreturn]] void ThrowBadObsBuffer(std::size_t got, std::size_t expected, const Env& env);

// The index of an action of a Discrete(n) space, or InputError naming it and the space.
inline int CheckedDiscreteAction(const Action& action, int n, const Env& env) {
  if (action.index < 0 || action.index >= n) [[unlikely]]
    ThrowBadAction(action, env);
  return action.index;
}

// `expected` is the env's observation size as a constant, keeping Space::Size() out of Step.
inline void CheckObsBuffer(std::span<float> obs, std::size_t expected, const Env& env) {
  if (obs.size() != expected) [[unlikely]]
    ThrowBadObsBuffer(obs.size(), expected, env);
}

// Drawing in Gymnasium's convention: draw with y pointing up from the bottom edge, as
// pygame's classic-control renderers do before their vertical flip. Coordinates are
// doubles, drawn with 4 bits of subpixel precision and antialiasing.
class Canvas {
 public:
  Canvas(int width, int height);  // white
  // Draws into `target`, made height x width RGB (its buffer reused when it already is)
  // and cleared to white.
  Canvas(cv::Mat& target, int width, int height);
  void FillPolygon(std::span<const cv::Point2d> points, const cv::Scalar& rgb);
  void FillCircle(cv::Point2d center, double radius, const cv::Scalar& rgb);
  void Line(cv::Point2d a, cv::Point2d b, const cv::Scalar& rgb);
  void Polyline(std::span<const cv::Point2d> points, const cv::Scalar& rgb);
  // The finished RGB image (CV_8UC3, height x width).
  cv::Mat Finish() { return image_; }

 private:
  cv::Point ToPixel(cv::Point2d p) const;
  cv::Mat image_;
};

}  // namespace asyncrl::env::detail
