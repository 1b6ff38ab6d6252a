#include "pendulum.h"

#include <asyncrl/env/registry.h>
#include <asyncrl/env/state_io.h>
#include <asyncrl/util/error.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace custom_env {

namespace {

constexpr uint32_t kStateVersion = 1;
constexpr double kPi = std::numbers::pi;

// th wrapped to [-pi, pi), as Gymnasium's angle_normalize ((x + pi) % (2 pi)) - pi
double Normalize(double x) {
  double y = std::fmod(x + kPi, 2.0 * kPi);
  if (y < 0.0) y += 2.0 * kPi;
  return y - kPi;
}

}  // namespace

const asyncrl::env::EnvSpec& Pendulum::Spec() {
  static const asyncrl::env::EnvSpec spec{.id = "Pendulum-v1",
                                          .max_episode_steps = 200,
                                          .render_fps = 30.0,
                                          .has_noop = true,
                                          .noop_values = {0.0f},  // no torque
                                          .render_height = 500,
                                          .render_width = 500};
  return spec;
}

Pendulum::Pendulum()
    : observation_space_(asyncrl::env::Space::Box({3}, {-1.0f, -1.0f, -8.0f}, {1.0f, 1.0f, 8.0f})),
      action_space_(asyncrl::env::Space::Box({1}, {-2.0f}, {2.0f})) {}

void Pendulum::Observe(std::span<float> obs) const {
  obs[0] = static_cast<float>(std::cos(theta_));
  obs[1] = static_cast<float>(std::sin(theta_));
  obs[2] = static_cast<float>(theta_dot_);
}

void Pendulum::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  if (seed) rng_.Seed(*seed);
  theta_ = rng_.Uniform(-kPi, kPi);
  theta_dot_ = rng_.Uniform(-1.0, 1.0);
  needs_reset_ = false;
  Observe(obs);
}

asyncrl::env::StepResult Pendulum::Step(const asyncrl::env::Action& action, std::span<float> obs) {
  if (needs_reset_) throw asyncrl::InternalError("Pendulum-v1: Step before Reset");
  if (action.values.size() != 1 || !std::isfinite(action.values[0])) {
    throw asyncrl::InputError(
        asyncrl::Format("Pendulum-v1: an action is one finite torque, got ", action.values.size(), " values"));
  }
  const double u = std::clamp(static_cast<double>(action.values[0]), -kMaxTorque, kMaxTorque);
  const double th = Normalize(theta_);
  const double cost = th * th + 0.1 * theta_dot_ * theta_dot_ + 0.001 * u * u;
  theta_dot_ = std::clamp(theta_dot_ + (3.0 * kG / (2.0 * kL) * std::sin(theta_) + 3.0 / (kM * kL * kL) * u) * kDt,
                          -kMaxSpeed, kMaxSpeed);
  theta_ += theta_dot_ * kDt;
  Observe(obs);
  return {.reward = -cost};  // never terminates; the 200-step TimeLimit truncates
}

cv::Mat Pendulum::Render() const {
  cv::Mat image(500, 500, CV_8UC3, cv::Scalar(255, 255, 255));
  // theta 0 points up; image rows grow downwards
  const cv::Point centre(250, 250);
  const cv::Point tip(250 + static_cast<int>(std::lround(200.0 * std::sin(theta_))),
                      250 - static_cast<int>(std::lround(200.0 * std::cos(theta_))));
  cv::line(image, centre, tip, cv::Scalar(204, 77, 77), 20, cv::LINE_AA);
  cv::circle(image, centre, 10, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
  return image;
}

std::vector<uint8_t> Pendulum::SaveState() const {
  asyncrl::env::StateWriter w(Spec().id, kStateVersion);
  asyncrl::ByteWriter& p = w.payload();
  p.WriteF64(theta_);
  p.WriteF64(theta_dot_);
  asyncrl::env::WriteRng(p, rng_);
  p.WriteBool(needs_reset_);
  return w.Finish();
}

void Pendulum::RestoreState(std::span<const uint8_t> bytes) {
  asyncrl::ByteReader r = asyncrl::env::OpenState(bytes, Spec().id, kStateVersion);
  const double theta = r.ReadF64();
  const double theta_dot = r.ReadF64();
  if (!std::isfinite(theta) || !(std::abs(theta_dot) <= kMaxSpeed)) r.Fail("pendulum state out of range");
  const asyncrl::Rng::State rng = asyncrl::env::ReadRng(r);
  const bool needs_reset = r.ReadBool();
  r.ExpectEnd();
  theta_ = theta;
  theta_dot_ = theta_dot;
  rng_.set_state(rng);
  needs_reset_ = needs_reset;
}

void Pendulum::set_state(double theta, double theta_dot) {
  theta_ = theta;
  theta_dot_ = theta_dot;
  needs_reset_ = false;
}

void RegisterPendulum() {
  asyncrl::env::Register(Pendulum::Spec(), [] { return std::make_unique<Pendulum>(); });
}

}  // namespace custom_env
