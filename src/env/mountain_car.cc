#include "asyncrl/env/mountain_car.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "common.h"

namespace asyncrl::env {

namespace {

const Space& ObservationSpace() {
  static const Space space = [] {
    using M = MountainCar;
    return Space::Box({2}, {static_cast<float>(M::kMinPosition), static_cast<float>(-M::kMaxSpeed)},
                      {static_cast<float>(M::kMaxPosition), static_cast<float>(M::kMaxSpeed)});
  }();
  return space;
}

bool ValidState(const MountainCar::State& s) {
  return s.position >= MountainCar::kMinPosition && s.position <= MountainCar::kMaxPosition &&
         std::abs(s.velocity) <= MountainCar::kMaxSpeed;
}

// the height of the hills at x, used only for drawing
double Height(double x) { return std::sin(3 * x) * 0.45 + 0.55; }

// the observation of state s (a file-local function so that Step inlines it)
void WriteObs(const MountainCar::State& s, std::span<float> obs) {
  obs[0] = static_cast<float>(s.position);
  obs[1] = static_cast<float>(s.velocity);
}

}  // namespace

const EnvSpec& MountainCar::Spec() {
  static const EnvSpec spec{.id = "MountainCar-v0",
                            .max_episode_steps = 200,
                            .reward_threshold = -110.0,
                            .has_reward_threshold = true,
                            .render_fps = 30.0,
                            .has_noop = true,
                            .noop_index = 1};  // no push
  return spec;
}

MountainCar::MountainCar() : rng_(detail::EnvSeed(0, Spec().id)) {}

const Space& MountainCar::observation_space() const { return ObservationSpace(); }

const Space& MountainCar::action_space() const {
  static const Space space = Space::Discrete(kNumActions);
  return space;
}

void MountainCar::Observe(std::span<float> obs) const {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  WriteObs(state_, obs);
}

void MountainCar::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  if (seed) rng_.Seed(detail::EnvSeed(*seed, Spec().id));
  state_.position = rng_.Uniform(kResetLow, kResetHigh);
  state_.velocity = 0.0;
  needs_reset_ = false;
  WriteObs(state_, obs);
}

void MountainCar::set_state(const State& s) {
  ASYNCRL_CHECK(ValidState(s), "MountainCar state out of range: ", s.position, ", ", s.velocity);
  state_ = s;
  needs_reset_ = false;
}

StepResult MountainCar::Step(const Action& action, std::span<float> obs) {
  if (needs_reset_) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  const int a = detail::CheckedDiscreteAction(action, kNumActions, *this);
  detail::CheckObsBuffer(obs, kObsSize, *this);

  double position = state_.position;
  double velocity = state_.velocity;
  velocity += (a - 1) * kForce + std::cos(3 * position) * (-kGravity);
  velocity = std::clamp(velocity, -kMaxSpeed, kMaxSpeed);
  position += velocity;
  position = std::clamp(position, kMinPosition, kMaxPosition);
  if (position == kMinPosition && velocity < 0) velocity = 0;  // inelastic wall on the left
  state_.position = position;
  state_.velocity = velocity;

  StepResult r;
  r.reward = -1.0;
  r.terminated = position >= kGoalPosition && velocity >= kGoalVelocity;
  needs_reset_ = r.terminated;
  WriteObs(state_, obs);
  return r;
}

cv::Mat MountainCar::Render() const {
  // Gymnasium's drawing: 600x400, the hill curve, a car 40x20 tilted by cos(3x) riding
  // 10 px above the curve, two wheels, the goal flag
  constexpr int kWidth = 600;
  constexpr int kHeight = 400;
  constexpr double kScale = kWidth / (kMaxPosition - kMinPosition);
  constexpr double kCarWidth = 40.0;
  constexpr double kCarHeight = 20.0;
  constexpr double kClearance = 10.0;
  constexpr int kCurvePoints = 100;

  detail::Canvas canvas(kWidth, kHeight);
  cv::Point2d curve[kCurvePoints];
  for (int i = 0; i < kCurvePoints; ++i) {
    const double x = kMinPosition + (kMaxPosition - kMinPosition) * i / (kCurvePoints - 1);
    curve[i] = {(x - kMinPosition) * kScale, Height(x) * kScale};
  }
  canvas.Polyline(curve, cv::Scalar(0, 0, 0));

  const double pos = state_.position;
  const double c = std::cos(std::cos(3 * pos)), s = std::sin(std::cos(3 * pos));
  const double tx = (pos - kMinPosition) * kScale, ty = kClearance + Height(pos) * kScale;
  auto place = [&](double x, double y) { return cv::Point2d(x * c - y * s + tx, x * s + y * c + ty); };
  const double l = -kCarWidth / 2, r = kCarWidth / 2, t = kCarHeight, b = 0;
  const cv::Point2d car[] = {place(l, b), place(l, t), place(r, t), place(r, b)};
  canvas.FillPolygon(car, cv::Scalar(0, 0, 0));
  for (double wx : {kCarWidth / 4, -kCarWidth / 4}) {
    canvas.FillCircle(place(wx, 0), static_cast<int>(kCarHeight / 2.5), cv::Scalar(128, 128, 128));
  }

  const double flag_x = static_cast<int>((kGoalPosition - kMinPosition) * kScale);
  const double flag_y1 = static_cast<int>(Height(kGoalPosition) * kScale);
  const double flag_y2 = flag_y1 + 50;
  canvas.Line({flag_x, flag_y1}, {flag_x, flag_y2}, cv::Scalar(0, 0, 0));
  const cv::Point2d flag[] = {{flag_x, flag_y2}, {flag_x, flag_y2 - 10}, {flag_x + 25, flag_y2 - 5}};
  canvas.FillPolygon(flag, cv::Scalar(204, 204, 0));
  return canvas.Finish();
}

std::vector<uint8_t> MountainCar::SaveState() const {
  StateWriter w(Spec().id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteF64(state_.position);
  p.WriteF64(state_.velocity);
  WriteRng(p, rng_);
  p.WriteBool(needs_reset_);
  return w.Finish();
}

void MountainCar::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, Spec().id, kStateVersion);
  State s;
  s.position = r.ReadF64();
  s.velocity = r.ReadF64();
  if (!ValidState(s)) {
    r.Fail(Format("physics state (", s.position, ", ", s.velocity, ") is outside the position and speed limits"));
  }
  const Rng::State rng = ReadRng(r);
  const bool needs_reset = r.ReadBool();
  r.ExpectEnd();
  state_ = s;
  rng_.set_state(rng);
  needs_reset_ = needs_reset;
}

}  // namespace asyncrl::env
