#include "asyncrl/env/acrobot.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "common.h"

namespace asyncrl::env {

namespace {

const Space& ObservationSpace() {
  static const Space space = [] {
    const float v1 = static_cast<float>(Acrobot::kMaxVel1);
    const float v2 = static_cast<float>(Acrobot::kMaxVel2);
    return Space::Box({6}, {-1, -1, -1, -1, -v1, -v2}, {1, 1, 1, 1, v1, v2});
  }();
  return space;
}

// d/dt of (th1, th2, dth1, dth2) under torque a at the joint: the "book" equations, with
// the operations in Gymnasium's order.
void Derivs(const double y[4], double a, double out[4]) {
  constexpr double m1 = Acrobot::kLinkMass1, m2 = Acrobot::kLinkMass2;
  constexpr double l1 = Acrobot::kLinkLength1;
  constexpr double lc1 = Acrobot::kLinkComPos1, lc2 = Acrobot::kLinkComPos2;
  constexpr double i1 = Acrobot::kLinkMoi, i2 = Acrobot::kLinkMoi;
  constexpr double g = Acrobot::kGravity;
  constexpr double pi = Acrobot::kPi;
  const double theta1 = y[0], theta2 = y[1], dtheta1 = y[2], dtheta2 = y[3];
  const double cos2 = std::cos(theta2), sin2 = std::sin(theta2);
  const double d1 = m1 * (lc1 * lc1) + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * cos2) + i1 + i2;
  const double d2 = m2 * (lc2 * lc2 + l1 * lc2 * cos2) + i2;
  const double phi2 = m2 * lc2 * g * std::cos(theta1 + theta2 - pi / 2.0);
  const double phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * sin2 - 2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin2 +
                      (m1 * lc1 + m2 * l1) * g * std::cos(theta1 - pi / 2) + phi2;
  const double ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * sin2 - phi2) /
                          (m2 * (lc2 * lc2) + i2 - (d2 * d2) / d1);
  const double ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
  out[0] = dtheta1;
  out[1] = dtheta2;
  out[2] = ddtheta1;
  out[3] = ddtheta2;
}

// x shifted by multiples of 2 pi into [-pi, pi], as Gymnasium's wrap() does
double Wrap(double x) {
  constexpr double lo = -Acrobot::kPi, hi = Acrobot::kPi, diff = hi - lo;
  while (x > hi) x = x - diff;
  while (x < lo) x = x + diff;
  return x;
}

bool ValidState(const Acrobot::State& s) {
  return std::abs(s.theta1) <= Acrobot::kPi && std::abs(s.theta2) <= Acrobot::kPi &&
         std::abs(s.dtheta1) <= Acrobot::kMaxVel1 && std::abs(s.dtheta2) <= Acrobot::kMaxVel2;
}

// the observation of state s (a file-local function so that Step inlines it)
void WriteObs(const Acrobot::State& s, std::span<float> obs) {
  obs[0] = static_cast<float>(std::cos(s.theta1));
  obs[1] = static_cast<float>(std::sin(s.theta1));
  obs[2] = static_cast<float>(std::cos(s.theta2));
  obs[3] = static_cast<float>(std::sin(s.theta2));
  obs[4] = static_cast<float>(s.dtheta1);
  obs[5] = static_cast<float>(s.dtheta2);
}

}  // namespace

const EnvSpec& Acrobot::Spec() {
  static const EnvSpec spec{.id = "Acrobot-v1",
                            .max_episode_steps = 500,
                            .reward_threshold = -100.0,
                            .has_reward_threshold = true,
                            .render_fps = 15.0,
                            .has_noop = true,
                            .noop_index = 1};  // zero torque
  return spec;
}

Acrobot::Acrobot() : rng_(detail::EnvSeed(0, Spec().id)) {}

const Space& Acrobot::observation_space() const { return ObservationSpace(); }

const Space& Acrobot::action_space() const {
  static const Space space = Space::Discrete(kNumActions);
  return space;
}

void Acrobot::Observe(std::span<float> obs) const {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  WriteObs(state_, obs);
}

void Acrobot::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  if (seed) rng_.Seed(detail::EnvSeed(*seed, Spec().id));
  // Gymnasium draws in float64 and stores the reset state as float32. The float goes
  // through a volatile: GCC 12 at -O3 with AVX2 vectorises these four draws and drops
  // the double -> float -> double round trip (a miscompile; the test catches it).
  auto draw = [this] {
    volatile float f = static_cast<float>(rng_.Uniform(-kResetBound, kResetBound));
    return static_cast<double>(f);
  };
  state_.theta1 = draw();
  state_.theta2 = draw();
  state_.dtheta1 = draw();
  state_.dtheta2 = draw();
  needs_reset_ = false;
  WriteObs(state_, obs);
}

void Acrobot::set_state(const State& s) {
  ASYNCRL_CHECK(ValidState(s), "Acrobot state out of range: ", s.theta1, ", ", s.theta2, ", ", s.dtheta1, ", ",
                s.dtheta2);
  state_ = s;
  needs_reset_ = false;
}

StepResult Acrobot::Step(const Action& action, std::span<float> obs) {
  if (needs_reset_) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  const int a = detail::CheckedDiscreteAction(action, kNumActions, *this);
  detail::CheckObsBuffer(obs, kObsSize, *this);
  const double torque = kTorques[a];

  // one classic Runge-Kutta step of kDt; the torque is constant over it
  const double y0[4] = {state_.theta1, state_.theta2, state_.dtheta1, state_.dtheta2};
  constexpr double dt = kDt, dt2 = kDt / 2.0;
  double k1[4], k2[4], k3[4], k4[4], y[4];
  Derivs(y0, torque, k1);
  for (int i = 0; i < 4; ++i) y[i] = y0[i] + dt2 * k1[i];
  Derivs(y, torque, k2);
  for (int i = 0; i < 4; ++i) y[i] = y0[i] + dt2 * k2[i];
  Derivs(y, torque, k3);
  for (int i = 0; i < 4; ++i) y[i] = y0[i] + dt * k3[i];
  Derivs(y, torque, k4);
  double ns[4];
  for (int i = 0; i < 4; ++i) ns[i] = y0[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);

  state_.theta1 = Wrap(ns[0]);
  state_.theta2 = Wrap(ns[1]);
  state_.dtheta1 = std::min(std::max(ns[2], -kMaxVel1), kMaxVel1);
  state_.dtheta2 = std::min(std::max(ns[3], -kMaxVel2), kMaxVel2);

  StepResult r;
  r.terminated = -std::cos(state_.theta1) - std::cos(state_.theta2 + state_.theta1) > 1.0;
  r.reward = r.terminated ? 0.0 : -1.0;
  needs_reset_ = r.terminated;
  WriteObs(state_, obs);
  return r;
}

cv::Mat Acrobot::Render() const {
  // Gymnasium's drawing (a 500x500 square there) fitted to 600x400: pivot in the centre,
  // links 0.2 wide, joints as circles, the goal height as a line
  constexpr int kWidth = 600;
  constexpr int kHeight = 400;
  constexpr double kBound = kLinkLength1 + kLinkLength2 + 0.2;
  constexpr double kScale = kHeight / (kBound * 2);
  constexpr double kOffsetX = kWidth / 2.0;
  constexpr double kOffsetY = kHeight / 2.0;

  detail::Canvas canvas(kWidth, kHeight);
  const double s0 = state_.theta1, s1 = state_.theta2;
  const cv::Point2d p1(kLinkLength1 * std::sin(s0) * kScale, -kLinkLength1 * std::cos(s0) * kScale);
  const cv::Point2d joints[2] = {{0.0, 0.0}, p1};
  const double thetas[2] = {s0 - kPi / 2, s0 + s1 - kPi / 2};
  const double lengths[2] = {kLinkLength1 * kScale, kLinkLength2 * kScale};

  canvas.Line({-kBound * kScale + kOffsetX, 1 * kScale + kOffsetY}, {kBound * kScale + kOffsetX, 1 * kScale + kOffsetY},
              cv::Scalar(0, 0, 0));
  for (int k = 0; k < 2; ++k) {
    const double x = joints[k].x + kOffsetX, y = joints[k].y + kOffsetY;
    const double l = 0, r = lengths[k], t = 0.1 * kScale, b = -0.1 * kScale;
    const double c = std::cos(thetas[k]), s = std::sin(thetas[k]);
    const cv::Point2d corners[] = {{l, b}, {l, t}, {r, t}, {r, b}};
    cv::Point2d link[4];
    for (int i = 0; i < 4; ++i) {
      link[i] = {corners[i].x * c - corners[i].y * s + x, corners[i].x * s + corners[i].y * c + y};
    }
    canvas.FillPolygon(link, cv::Scalar(0, 204, 204));
    canvas.FillCircle({x, y}, 0.1 * kScale, cv::Scalar(204, 204, 0));
  }
  return canvas.Finish();
}

std::vector<uint8_t> Acrobot::SaveState() const {
  StateWriter w(Spec().id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteF64(state_.theta1);
  p.WriteF64(state_.theta2);
  p.WriteF64(state_.dtheta1);
  p.WriteF64(state_.dtheta2);
  WriteRng(p, rng_);
  p.WriteBool(needs_reset_);
  return w.Finish();
}

void Acrobot::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, Spec().id, kStateVersion);
  State s;
  s.theta1 = r.ReadF64();
  s.theta2 = r.ReadF64();
  s.dtheta1 = r.ReadF64();
  s.dtheta2 = r.ReadF64();
  if (!ValidState(s)) {
    r.Fail(Format("physics state (", s.theta1, ", ", s.theta2, ", ", s.dtheta1, ", ", s.dtheta2,
                  ") is outside the angle and velocity limits"));
  }
  const Rng::State rng = ReadRng(r);
  const bool needs_reset = r.ReadBool();
  r.ExpectEnd();
  state_ = s;
  rng_.set_state(rng);
  needs_reset_ = needs_reset;
}

}  // namespace asyncrl::env
