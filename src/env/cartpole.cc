#include "asyncrl/env/cartpole.h"

#include <cmath>
#include <limits>

#include "asyncrl/env/state_io.h"
#include "common.h"

namespace asyncrl::env {

namespace {
const Space& ObservationSpace() {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // theta bound is twice the threshold so a terminal observation is still inside
  static const Space space = [] {
    const float x = static_cast<float>(CartPole::kXThreshold * 2);
    const float th = static_cast<float>(CartPole::kThetaThreshold * 2);
    return Space::Box({4}, {-x, -kInf, -th, -kInf}, {x, kInf, th, kInf});
  }();
  return space;
}

// the observation of state s (a file-local function so that Step inlines it)
void WriteObs(const CartPole::State& s, std::span<float> obs) {
  obs[0] = static_cast<float>(s.x);
  obs[1] = static_cast<float>(s.x_dot);
  obs[2] = static_cast<float>(s.theta);
  obs[3] = static_cast<float>(s.theta_dot);
}

}  // namespace

const EnvSpec& CartPole::Spec() {
  static const EnvSpec spec{.id = "CartPole-v1",
                            .max_episode_steps = 500,
                            .reward_threshold = 475.0,
                            .has_reward_threshold = true,
                            .render_fps = 50.0};  // no no-op: both actions push
  return spec;
}

CartPole::CartPole() : rng_(detail::EnvSeed(0, Spec().id)) {}

const Space& CartPole::observation_space() const { return ObservationSpace(); }

const Space& CartPole::action_space() const {
  static const Space space = Space::Discrete(kNumActions);
  return space;
}

void CartPole::Observe(std::span<float> obs) const {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  WriteObs(state_, obs);
}

void CartPole::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  if (seed) rng_.Seed(detail::EnvSeed(*seed, Spec().id));
  state_.x = rng_.Uniform(-kResetBound, kResetBound);
  state_.x_dot = rng_.Uniform(-kResetBound, kResetBound);
  state_.theta = rng_.Uniform(-kResetBound, kResetBound);
  state_.theta_dot = rng_.Uniform(-kResetBound, kResetBound);
  needs_reset_ = false;
  WriteObs(state_, obs);
}

void CartPole::set_state(const State& s) {
  state_ = s;
  needs_reset_ = false;
}

StepResult CartPole::Step(const Action& action, std::span<float> obs) {
  if (needs_reset_) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  const int a = detail::CheckedDiscreteAction(action, kNumActions, *this);
  detail::CheckObsBuffer(obs, kObsSize, *this);

  // the operations in Gymnasium's order (bit-for-bit agreement with it would also need
  // the same libm and no FMA contraction)
  const double force = a == 1 ? kForceMag : -kForceMag;
  const double cos_th = std::cos(state_.theta);
  const double sin_th = std::sin(state_.theta);
  const double temp = (force + kPoleMassLength * (state_.theta_dot * state_.theta_dot) * sin_th) / kTotalMass;
  const double theta_acc =
      (kGravity * sin_th - cos_th * temp) / (kLength * (4.0 / 3.0 - kMassPole * (cos_th * cos_th) / kTotalMass));
  const double x_acc = temp - kPoleMassLength * theta_acc * cos_th / kTotalMass;

  // explicit Euler: positions advance with the old velocities
  state_.x = state_.x + kTau * state_.x_dot;
  state_.x_dot = state_.x_dot + kTau * x_acc;
  state_.theta = state_.theta + kTau * state_.theta_dot;
  state_.theta_dot = state_.theta_dot + kTau * theta_acc;

  StepResult r;
  r.reward = 1.0;
  r.terminated = state_.x < -kXThreshold || state_.x > kXThreshold || state_.theta < -kThetaThreshold ||
                 state_.theta > kThetaThreshold;
  needs_reset_ = r.terminated;
  WriteObs(state_, obs);
  return r;
}

cv::Mat CartPole::Render() const {
  cv::Mat image;
  RenderInto(image);
  return image;
}

void CartPole::RenderInto(cv::Mat& out) const {
  // Gymnasium's drawing: 600x400, 125 px per metre, cart 50x30 with its top at y=100
  constexpr int kWidth = 600;
  constexpr int kHeight = 400;
  constexpr double kScale = kWidth / (kXThreshold * 2);
  constexpr double kPoleWidth = 10.0;
  constexpr double kPoleLen = kScale * (2 * kLength);
  constexpr double kCartWidth = 50.0;
  constexpr double kCartHeight = 30.0;
  constexpr double kCartY = 100.0;
  constexpr double kAxleOffset = kCartHeight / 4.0;

  detail::Canvas canvas(out, kWidth, kHeight);
  const double cart_x = state_.x * kScale + kWidth / 2.0;
  const double l = -kCartWidth / 2, r = kCartWidth / 2, t = kCartHeight / 2, b = -kCartHeight / 2;
  const cv::Point2d cart[] = {
      {cart_x + l, kCartY + b}, {cart_x + l, kCartY + t}, {cart_x + r, kCartY + t}, {cart_x + r, kCartY + b}};
  canvas.FillPolygon(cart, cv::Scalar(0, 0, 0));

  // the pole rectangle rotated by -theta about the axle
  const double pl = -kPoleWidth / 2, pr = kPoleWidth / 2, pt = kPoleLen - kPoleWidth / 2, pb = -kPoleWidth / 2;
  const double c = std::cos(-state_.theta), s = std::sin(-state_.theta);
  const double axle_y = kCartY + kAxleOffset;
  cv::Point2d pole[4];
  const cv::Point2d corners[] = {{pl, pb}, {pl, pt}, {pr, pt}, {pr, pb}};
  for (int i = 0; i < 4; ++i) {
    pole[i] = {corners[i].x * c - corners[i].y * s + cart_x, corners[i].x * s + corners[i].y * c + axle_y};
  }
  canvas.FillPolygon(pole, cv::Scalar(202, 152, 101));
  canvas.FillCircle({cart_x, axle_y}, kPoleWidth / 2, cv::Scalar(129, 132, 203));
  canvas.Line({0, kCartY}, {kWidth, kCartY}, cv::Scalar(0, 0, 0));
}

std::vector<uint8_t> CartPole::SaveState() const {
  StateWriter w(Spec().id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteF64(state_.x);
  p.WriteF64(state_.x_dot);
  p.WriteF64(state_.theta);
  p.WriteF64(state_.theta_dot);
  WriteRng(p, rng_);
  p.WriteBool(needs_reset_);
  return w.Finish();
}

void CartPole::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, Spec().id, kStateVersion);
  State s;
  s.x = r.ReadF64();
  s.x_dot = r.ReadF64();
  s.theta = r.ReadF64();
  s.theta_dot = r.ReadF64();
  if (!std::isfinite(s.x) || !std::isfinite(s.x_dot) || !std::isfinite(s.theta) || !std::isfinite(s.theta_dot)) {
    r.Fail("physics state is not finite");
  }
  const Rng::State rng = ReadRng(r);
  const bool needs_reset = r.ReadBool();
  r.ExpectEnd();
  state_ = s;
  rng_.set_state(rng);
  needs_reset_ = needs_reset;
}

}  // namespace asyncrl::env
