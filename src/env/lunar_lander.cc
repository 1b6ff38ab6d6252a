#include "asyncrl/env/lunar_lander.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "common.h"

namespace asyncrl::env {

namespace {

using LL = LunarLander;

// the lander outline in pixels (divided by kScale for the polygon)
constexpr double kLanderPoly[6][2] = {{-14, 17}, {-17, 0}, {-17, -10}, {17, -10}, {17, 0}, {14, 17}};
constexpr uint16_t kGroundCategory = 0x0001;
constexpr uint16_t kLanderCategory = 0x0010;
constexpr uint16_t kLegCategory = 0x0020;
constexpr std::size_t kActionLogReserve = 1024;  // covers a TimeLimit(1000) episode

// One action of the episode as Step received it: the discrete index in a0, or the two
// unclipped continuous values. Replaying these reproduces the episode.
// main, lateral engine; or the discrete index in [0]
using LoggedAction = std::array<float, 2>;

struct Sim;

// Gymnasium's ContactDetector: the lander body touching anything ends the game; the legs
// report ground contact (they collide with nothing else).
class ContactDetector final : public b2ContactListener {
 public:
  explicit ContactDetector(Sim& sim) : sim_(sim) {}
  void BeginContact(b2Contact* contact) override;
  void EndContact(b2Contact* contact) override;

 private:
  Sim& sim_;
};

// One episode's Box2D world and the bodies in it.
struct Sim {
  explicit Sim(double gravity) : world(b2Vec2(0.0f, static_cast<float>(gravity))) {
    world.SetContactListener(&listener);
  }
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

  ContactDetector listener{*this};  // before the world, which keeps a pointer to it
  b2World world;
  b2Body* moon = nullptr;
  b2Body* lander = nullptr;
  b2Body* legs[2] = {nullptr, nullptr};
  bool game_over = false;
  bool ground_contact[2] = {false, false};
  std::array<double, LL::kChunks> chunk_x{};
  std::array<double, LL::kChunks> smooth_y{};  // terrain heights at chunk_x
};

void ContactDetector::BeginContact(b2Contact* contact) {
  const b2Body* a = contact->GetFixtureA()->GetBody();
  const b2Body* b = contact->GetFixtureB()->GetBody();
  if (a == sim_.lander || b == sim_.lander) sim_.game_over = true;
  for (int i = 0; i < 2; ++i) {
    if (a == sim_.legs[i] || b == sim_.legs[i]) sim_.ground_contact[i] = true;
  }
}

void ContactDetector::EndContact(b2Contact* contact) {
  const b2Body* a = contact->GetFixtureA()->GetBody();
  const b2Body* b = contact->GetFixtureB()->GetBody();
  for (int i = 0; i < 2; ++i) {
    if (a == sim_.legs[i] || b == sim_.legs[i]) sim_.ground_contact[i] = false;
  }
}

b2Vec2 Vec(double x, double y) { return b2Vec2(static_cast<float>(x), static_cast<float>(y)); }

const Space& ObservationSpace() {
  static const Space space = [] {
    const float two_pi = static_cast<float>(2 * std::numbers::pi);
    return Space::Box({8}, {-2.5f, -2.5f, -10.0f, -10.0f, -two_pi, -10.0f, -0.0f, -0.0f},
                      {2.5f, 2.5f, 10.0f, 10.0f, two_pi, 10.0f, 1.0f, 1.0f});
  }();
  return space;
}

[[noreturn]] void ThrowBadBoxAction(const Action& action, const Env& env) {
  std::string values;
  for (std::size_t i = 0; i < action.values.size(); ++i) values += (i == 0 ? "" : ", ") + Format(action.values[i]);
  throw InputError(Format("action [", values, "] is not valid for the action space ", env.action_space().ToString(),
                          " of ", env.spec().id, " (2 finite values; they are clipped to [-1, 1])"));
}

// The 8 observation values in double (Gymnasium computes them in float64 from Box2D's
// float state and casts to float32 only for the returned array; the reward uses these).
std::array<double, 8> Observe(const Sim& sim) {
  const b2Vec2& pos = sim.lander->GetPosition();
  const b2Vec2& vel = sim.lander->GetLinearVelocity();
  const double x = pos.x, y = pos.y, vx = vel.x, vy = vel.y;
  return {(x - LL::kW / 2) / (LL::kW / 2),
          (y - (LL::kHelipadY + LL::kLegDown / LL::kScale)) / (LL::kH / 2),
          vx * (LL::kW / 2) / LL::kFps,
          vy * (LL::kH / 2) / LL::kFps,
          static_cast<double>(sim.lander->GetAngle()),
          20.0 * static_cast<double>(sim.lander->GetAngularVelocity()) / LL::kFps,
          sim.ground_contact[0] ? 1.0 : 0.0,
          sim.ground_contact[1] ? 1.0 : 0.0};
}

double Shaping(const std::array<double, 8>& s) {
  return -100 * std::sqrt(s[0] * s[0] + s[1] * s[1]) - 100 * std::sqrt(s[2] * s[2] + s[3] * s[3]) -
         100 * std::abs(s[4]) + 10 * s[6] + 10 * s[7];
}

// Gymnasium's wind and turbulence profile: a smooth non-periodic signal of the index.
double WindProfile(int64_t idx) {
  const double t = static_cast<double>(idx);
  return std::tanh(std::sin(0.02 * t) + std::sin(std::numbers::pi * 0.01 * t));
}

}  // namespace

struct LunarLander::Episode {
  Episode() { actions.reserve(kActionLogReserve); }

  std::unique_ptr<Sim> sim;  // null before the first Reset
  Rng rng;
  Rng::State start_rng{};  // rng before the current episode's Reset drew anything
  std::vector<LoggedAction> actions;
  double prev_shaping = 0.0;
  int64_t wind_idx = 0;
  int64_t torque_idx = 0;
  std::array<float, kObsSize> obs{};  // the last observation written
  bool needs_reset = true;

  // Gymnasium's reset from the current RNG state: world, terrain, lander with its
  // initial push, wind indices, legs, then one noop step whose reward is dropped.
  void Begin(const LunarLanderOptions& o);
  // One step of Gymnasium's step(); `first` is the step inside Reset (no prior shaping).
  StepResult Advance(const LunarLanderOptions& o, LoggedAction a, bool first);
};

void LunarLander::Episode::Begin(const LunarLanderOptions& o) {
  start_rng = rng.state();
  sim.reset();
  sim = std::make_unique<Sim>(o.gravity);
  Sim& s = *sim;

  // terrain: 12 heights, the 5 around the pad flattened, smoothed with weights 0.33
  // (not 1/3: the pad sits at 0.99 of the helipad height), index -1 wrapping around
  double height[kChunks + 1];
  for (double& h : height) h = rng.Uniform(0.0, kH / 2);
  for (int i = 0; i < kChunks; ++i) s.chunk_x[i] = kW / (kChunks - 1) * i;
  for (int i = kChunks / 2 - 2; i <= kChunks / 2 + 2; ++i) height[i] = kHelipadY;
  for (int i = 0; i < kChunks; ++i) {
    const double prev = height[i == 0 ? kChunks : i - 1];
    s.smooth_y[i] = 0.33 * (prev + height[i] + height[i + 1]);
  }

  b2BodyDef moon_def;  // static
  s.moon = s.world.CreateBody(&moon_def);
  {
    b2EdgeShape bottom;
    bottom.SetTwoSided(Vec(0, 0), Vec(kW, 0));
    b2FixtureDef fd;  // Box2D defaults: density 0, friction 0.2
    fd.shape = &bottom;
    s.moon->CreateFixture(&fd);
  }
  for (int i = 0; i < kChunks - 1; ++i) {
    b2EdgeShape edge;
    edge.SetTwoSided(Vec(s.chunk_x[i], s.smooth_y[i]), Vec(s.chunk_x[i + 1], s.smooth_y[i + 1]));
    b2FixtureDef fd;
    fd.shape = &edge;
    fd.density = 0.0f;
    fd.friction = 0.1f;
    s.moon->CreateFixture(&fd);
  }

  const double initial_x = kW / 2, initial_y = kH;
  {
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position = Vec(initial_x, initial_y);
    bd.angle = 0.0f;
    s.lander = s.world.CreateBody(&bd);
    b2Vec2 points[6];
    for (int i = 0; i < 6; ++i) points[i] = Vec(kLanderPoly[i][0] / kScale, kLanderPoly[i][1] / kScale);
    b2PolygonShape poly;
    poly.Set(points, 6);
    b2FixtureDef fd;
    fd.shape = &poly;
    fd.density = 5.0f;
    fd.friction = 0.1f;
    fd.restitution = 0.0f;
    fd.filter.categoryBits = kLanderCategory;
    fd.filter.maskBits = kGroundCategory;
    s.lander->CreateFixture(&fd);
  }
  const double fx = rng.Uniform(-kInitialRandom, kInitialRandom);
  const double fy = rng.Uniform(-kInitialRandom, kInitialRandom);
  s.lander->ApplyForceToCenter(Vec(fx, fy), true);

  if (o.enable_wind) {  // numpy integers(-9999, 9999): the high end is exclusive
    wind_idx = static_cast<int64_t>(rng.Below(19998)) - 9999;
    torque_idx = static_cast<int64_t>(rng.Below(19998)) - 9999;
  }

  for (int k = 0; k < 2; ++k) {
    const int i = k == 0 ? -1 : 1;
    b2BodyDef bd;
    bd.type = b2_dynamicBody;
    bd.position = Vec(initial_x - i * kLegAway / kScale, initial_y);
    bd.angle = static_cast<float>(i * 0.05);
    b2Body* leg = s.world.CreateBody(&bd);
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(kLegW / kScale), static_cast<float>(kLegH / kScale));
    b2FixtureDef fd;
    fd.shape = &box;
    fd.density = 1.0f;
    fd.restitution = 0.0f;
    fd.filter.categoryBits = kLegCategory;
    fd.filter.maskBits = kGroundCategory;
    leg->CreateFixture(&fd);

    b2RevoluteJointDef rjd;
    rjd.bodyA = s.lander;
    rjd.bodyB = leg;
    rjd.localAnchorA.Set(0.0f, 0.0f);
    rjd.localAnchorB = Vec(i * kLegAway / kScale, kLegDown / kScale);
    // pybox2d sets this implicitly to bodyB.angle - bodyA.angle; C++ Box2D leaves it 0
    rjd.referenceAngle = static_cast<float>(i * 0.05);
    rjd.enableMotor = true;
    rjd.enableLimit = true;
    rjd.maxMotorTorque = static_cast<float>(kLegSpringTorque);
    rjd.motorSpeed = static_cast<float>(0.3 * i);
    if (i == -1) {
      rjd.lowerAngle = static_cast<float>(0.9 - 0.5);
      rjd.upperAngle = 0.9f;
    } else {
      rjd.lowerAngle = -0.9f;
      rjd.upperAngle = static_cast<float>(-0.9 + 0.5);
    }
    s.world.CreateJoint(&rjd);
    s.legs[k] = leg;
  }

  actions.clear();
  needs_reset = false;
  Advance(o, LoggedAction{}, /*first=*/true);
  needs_reset = false;  // Gymnasium ignores the end flags of the step inside reset
}

StepResult LunarLander::Episode::Advance(const LunarLanderOptions& o, LoggedAction a, bool first) {
  Sim& s = *sim;
  b2Body* lander = s.lander;

  if (o.enable_wind && !(s.ground_contact[0] || s.ground_contact[1])) {
    const double wind_mag = WindProfile(wind_idx) * o.wind_power;
    ++wind_idx;
    lander->ApplyForceToCenter(Vec(wind_mag, 0.0), true);
    const double torque_mag = WindProfile(torque_idx) * o.turbulence_power;
    ++torque_idx;
    lander->ApplyTorque(static_cast<float>(torque_mag), true);
  }

  // engine commands: m_power in {0} u [0.5, 1], s_power in {0} u [0.5, 1], direction +-1
  double m_power = 0.0, s_power = 0.0, direction = 0.0;
  if (o.continuous) {
    const double a0 = std::clamp(static_cast<double>(a[0]), -1.0, 1.0);
    const double a1 = std::clamp(static_cast<double>(a[1]), -1.0, 1.0);
    if (a0 > 0.0) m_power = (std::clamp(a0, 0.0, 1.0) + 1.0) * 0.5;
    if (std::abs(a1) > 0.5) {
      direction = a1 > 0.0 ? 1.0 : -1.0;
      s_power = std::clamp(std::abs(a1), 0.5, 1.0);
    }
  } else {
    const int index = static_cast<int>(a[0]);
    if (index == 2) m_power = 1.0;
    if (index == 1 || index == 3) {
      direction = index - 2;
      s_power = 1.0;
    }
  }

  // two dispersion draws every step, fired or not
  const double angle = lander->GetAngle();
  const double tip[2] = {std::sin(angle), std::cos(angle)};
  const double side[2] = {-tip[1], tip[0]};
  const double disp0 = rng.Uniform(-1.0, 1.0) / kScale;
  const double disp1 = rng.Uniform(-1.0, 1.0) / kScale;

  if (m_power > 0.0) {
    const double ox = tip[0] * (kMainEngineYLocation / kScale + 2 * disp0) + side[0] * disp1;
    const double oy = -tip[1] * (kMainEngineYLocation / kScale + 2 * disp0) - side[1] * disp1;
    const b2Vec2& pos = lander->GetPosition();
    const double px = pos.x + ox, py = pos.y + oy;
    lander->ApplyLinearImpulse(Vec(-ox * kMainEnginePower * m_power, -oy * kMainEnginePower * m_power), Vec(px, py),
                               true);
  }
  if (s_power > 0.0) {
    const double ox = tip[0] * disp0 + side[0] * (3 * disp1 + direction * kSideEngineAway / kScale);
    const double oy = -tip[1] * disp0 - side[1] * (3 * disp1 + direction * kSideEngineAway / kScale);
    const b2Vec2& pos = lander->GetPosition();
    // 17 across but 14 up: the asymmetry is Gymnasium's
    const double px = pos.x + ox - tip[0] * 17 / kScale;
    const double py = pos.y + oy + tip[1] * kSideEngineHeight / kScale;
    lander->ApplyLinearImpulse(Vec(-ox * kSideEnginePower * s_power, -oy * kSideEnginePower * s_power), Vec(px, py),
                               true);
  }

  s.world.Step(static_cast<float>(1.0 / kFps), kVelocityIterations, kPositionIterations);

  const std::array<double, 8> state = Observe(s);
  for (std::size_t i = 0; i < kObsSize; ++i) obs[i] = static_cast<float>(state[i]);
  StepResult r;
  const double shaping = Shaping(state);
  r.reward = first ? 0.0 : shaping - prev_shaping;
  prev_shaping = shaping;
  r.reward -= m_power * kMainFuel;
  r.reward -= s_power * kSideFuel;
  if (s.game_over || std::abs(state[0]) >= 1.0) {
    r.terminated = true;
    r.reward = -100;
  }
  if (!lander->IsAwake()) {
    r.terminated = true;
    r.reward = +100;
  }
  needs_reset = r.terminated;
  return r;
}

// The angle (observation element 4) is not wrapped, as in Gymnasium: a lander that spins
// past a full turn leaves its nominal [-2 pi, 2 pi] (about 1 % of random-play episodes).
constexpr int kUnwrappedAngle = 4;

const EnvSpec& LunarLander::Spec() {
  static const EnvSpec spec{.id = "LunarLander-v3",
                            .max_episode_steps = 1000,
                            .reward_threshold = 200.0,
                            .has_reward_threshold = true,
                            .render_fps = 50.0,
                            .has_noop = true,
                            .noop_index = 0,  // do nothing
                            .nominal_bound_elements = {kUnwrappedAngle}};
  return spec;
}

const EnvSpec& LunarLander::ContinuousSpec() {
  static const EnvSpec spec{.id = "LunarLanderContinuous-v3",
                            .max_episode_steps = 1000,
                            .reward_threshold = 200.0,
                            .has_reward_threshold = true,
                            .render_fps = 50.0,
                            .has_noop = true,
                            // main engine off (<= 0), side engines off (|x| <= 0.5)
                            .noop_values = {0.0f, 0.0f},
                            .nominal_bound_elements = {kUnwrappedAngle}};
  return spec;
}

LunarLander::LunarLander(const LunarLanderOptions& options) : options_(options), episode_(std::make_unique<Episode>()) {
  if (!(options.gravity > -12.0 && options.gravity < 0.0)) {
    throw InputError(Format(spec().id, ": gravity must lie in (-12, 0), got ", options.gravity));
  }
  if (!std::isfinite(options.wind_power) || !std::isfinite(options.turbulence_power)) {
    throw InputError(Format(spec().id, ": wind_power and turbulence_power must be finite, got ", options.wind_power,
                            " and ", options.turbulence_power));
  }
  episode_->rng.Seed(detail::EnvSeed(0, spec().id));
}

LunarLander::~LunarLander() = default;

const EnvSpec& LunarLander::spec() const { return options_.continuous ? ContinuousSpec() : Spec(); }

const Space& LunarLander::observation_space() const { return ObservationSpace(); }

const Space& LunarLander::action_space() const {
  static const Space discrete = Space::Discrete(kNumActions);
  static const Space box = Space::Box({2}, {-1.0f, -1.0f}, {1.0f, 1.0f});
  return options_.continuous ? box : discrete;
}

void LunarLander::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  Episode& e = *episode_;
  if (seed) e.rng.Seed(detail::EnvSeed(*seed, spec().id));
  e.Begin(options_);
  std::copy(e.obs.begin(), e.obs.end(), obs.begin());
}

StepResult LunarLander::Step(const Action& action, std::span<float> obs) {
  Episode& e = *episode_;
  if (e.needs_reset) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  LoggedAction a{};
  if (options_.continuous) {
    if (action.values.size() != 2 || !std::isfinite(action.values[0]) || !std::isfinite(action.values[1])) [[unlikely]]
      ThrowBadBoxAction(action, *this);
    a = {action.values[0], action.values[1]};
  } else {
    a[0] = static_cast<float>(detail::CheckedDiscreteAction(action, kNumActions, *this));
  }
  detail::CheckObsBuffer(obs, kObsSize, *this);
  e.actions.push_back(a);  // within the reserved capacity for episodes up to 1024 steps
  const StepResult r = e.Advance(options_, a, /*first=*/false);
  std::copy(e.obs.begin(), e.obs.end(), obs.begin());
  return r;
}

namespace {

// Gymnasium's pygame drawing, y up from the bottom edge then flipped, at 4 bits of subpixel
constexpr int kShift = 4;

cv::Point ToPixel(double x, double y) {
  const double row = (LL::kViewportH - 1) - y;
  return cv::Point(static_cast<int>(std::lround(x * (1 << kShift))),
                   static_cast<int>(std::lround(row * (1 << kShift))));
}

void FillPoly(cv::Mat& image, const std::vector<cv::Point>& points, const cv::Scalar& rgb) {
  const cv::Point* pts = points.data();
  const int n = static_cast<int>(points.size());
  cv::fillPoly(image, &pts, &n, 1, rgb, cv::LINE_AA, kShift);
}

void Outline(cv::Mat& image, const std::vector<cv::Point>& points, const cv::Scalar& rgb) {
  const cv::Point* pts = points.data();
  const int n = static_cast<int>(points.size());
  cv::polylines(image, &pts, &n, 1, /*isClosed=*/true, rgb, 1, cv::LINE_AA, kShift);
}

}  // namespace

cv::Mat LunarLander::Render() const {
  const cv::Scalar black(0, 0, 0), white(255, 255, 255);
  const cv::Scalar body_fill(128, 102, 230), body_outline(77, 77, 128), flag(204, 204, 0);
  if (!episode_->sim) return cv::Mat(kViewportH, kViewportW, CV_8UC3, black);
  const Sim& s = *episode_->sim;

  // white ground below the terrain line, black sky above (one polygon, so no seams)
  cv::Mat image(kViewportH, kViewportW, CV_8UC3, white);
  std::vector<cv::Point> sky;
  sky.reserve(kChunks + 2);
  for (int i = 0; i < kChunks; ++i) sky.push_back(ToPixel(s.chunk_x[i] * kScale, s.smooth_y[i] * kScale));
  sky.push_back(ToPixel(kW * kScale, kH * kScale));
  sky.push_back(ToPixel(0.0, kH * kScale));
  FillPoly(image, sky, black);

  // lander, then legs on top
  std::vector<cv::Point> path;
  for (const b2Body* body : {s.lander, s.legs[0], s.legs[1]}) {
    const b2Transform& t = body->GetTransform();
    for (const b2Fixture* f = body->GetFixtureList(); f != nullptr; f = f->GetNext()) {
      const auto* poly = static_cast<const b2PolygonShape*>(f->GetShape());
      path.clear();
      for (int i = 0; i < poly->m_count; ++i) {
        const b2Vec2 v = b2Mul(t, poly->m_vertices[i]);
        path.push_back(ToPixel(v.x * kScale, v.y * kScale));
      }
      FillPoly(image, path, body_fill);
      Outline(image, path, body_outline);
    }
  }

  // the flags: a white pole 50 px up from the pad height, a yellow pennant at its top
  for (const double fx : {s.chunk_x[kChunks / 2 - 1], s.chunk_x[kChunks / 2 + 1]}) {
    const double x = fx * kScale;
    const double y1 = kHelipadY * kScale, y2 = y1 + 50;
    cv::line(image, ToPixel(x, y1), ToPixel(x, y2), white, 1, cv::LINE_AA, kShift);
    FillPoly(image, {ToPixel(x, y2), ToPixel(x, y2 - 10), ToPixel(x + 25, y2 - 5)}, flag);
  }
  return image;
}

LunarLander::BodyState LunarLander::lander_state() const {
  ASYNCRL_CHECK(episode_->sim != nullptr, "LunarLander: no episode yet (call Reset)");
  const b2Body* b = episode_->sim->lander;
  return {
      b->GetPosition().x,      b->GetPosition().y, b->GetLinearVelocity().x, b->GetLinearVelocity().y, b->GetAngle(),
      b->GetAngularVelocity(), b->IsAwake()};
}

bool LunarLander::leg_contact(int leg) const {
  ASYNCRL_CHECK(episode_->sim != nullptr, "LunarLander: no episode yet (call Reset)");
  ASYNCRL_CHECK(leg == 0 || leg == 1, "leg ", leg);
  return episode_->sim->ground_contact[leg];
}

bool LunarLander::game_over() const {
  ASYNCRL_CHECK(episode_->sim != nullptr, "LunarLander: no episode yet (call Reset)");
  return episode_->sim->game_over;
}

std::span<const double> LunarLander::terrain_heights() const {
  ASYNCRL_CHECK(episode_->sim != nullptr, "LunarLander: no episode yet (call Reset)");
  return episode_->sim->smooth_y;
}

double LunarLander::prev_shaping() const { return episode_->prev_shaping; }

int64_t LunarLander::episode_steps() const { return static_cast<int64_t>(episode_->actions.size()); }

// Payload: options (continuous, gravity, enable_wind, wind_power, turbulence_power);
// started; the RNG at the episode's start; u64 n and n actions (u8 index, or 2 f32);
// the current RNG; needs_reset; the current observation (8 f32).
std::vector<uint8_t> LunarLander::SaveState() const {
  const Episode& e = *episode_;
  StateWriter w(spec().id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteBool(options_.continuous);
  p.WriteF64(options_.gravity);
  p.WriteBool(options_.enable_wind);
  p.WriteF64(options_.wind_power);
  p.WriteF64(options_.turbulence_power);
  const bool started = e.sim != nullptr;
  WriteEpisodeLog(p, options_.continuous, started, started ? e.start_rng : e.rng.state(), e.actions, e.rng.state(),
                  e.needs_reset);
  for (float v : e.obs) p.WriteF32(v);
  return w.Finish();
}

void LunarLander::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, spec().id, kStateVersion);
  LunarLanderOptions saved;
  saved.continuous = r.ReadBool();
  saved.gravity = r.ReadF64();
  saved.enable_wind = r.ReadBool();
  saved.wind_power = r.ReadF64();
  saved.turbulence_power = r.ReadF64();
  if (saved.continuous != options_.continuous || saved.gravity != options_.gravity ||
      saved.enable_wind != options_.enable_wind || saved.wind_power != options_.wind_power ||
      saved.turbulence_power != options_.turbulence_power) {
    r.Fail(Format("the state was saved with gravity ", saved.gravity, ", enable_wind ", saved.enable_wind,
                  ", wind_power ", saved.wind_power, ", turbulence_power ", saved.turbulence_power,
                  "; this env has gravity ", options_.gravity, ", enable_wind ", options_.enable_wind, ", wind_power ",
                  options_.wind_power, ", turbulence_power ", options_.turbulence_power));
  }
  EpisodeLog<2> episode = ReadEpisodeLog<2>(r, options_.continuous, kNumActions);
  const bool started = episode.started;
  const Rng::State start = episode.start, current = episode.current;
  const bool needs_reset = episode.needs_reset;
  const std::vector<LoggedAction>& log = episode.actions;
  auto fresh = std::make_unique<Episode>();
  fresh->actions.reserve(std::max<std::size_t>(log.size(), kActionLogReserve));
  std::array<float, kObsSize> obs;
  for (float& v : obs) v = r.ReadF32();
  r.ExpectEnd();

  if (!started) {
    if (start != current || !needs_reset) r.Fail("inconsistent state of an env that was never reset");
    fresh->rng.set_state(current);
  } else {
    // replay the episode into a new world
    fresh->rng.set_state(start);
    fresh->Begin(options_);
    for (std::size_t i = 0; i < log.size(); ++i) {
      if (fresh->needs_reset) r.Fail(Format("the episode ends at step ", i, " of the ", log.size(), " logged"));
      fresh->actions.push_back(log[i]);
      fresh->Advance(options_, log[i], /*first=*/false);
    }
    if (fresh->rng.state() != current || fresh->needs_reset != needs_reset || fresh->obs != obs) {
      r.Fail(
          "replaying the logged episode does not reach the saved state (corrupt bytes, or saved by another build "
          "of asyncrl or Box2D)");
    }
  }
  episode_ = std::move(fresh);
}

}  // namespace asyncrl::env
