#include "asyncrl/env/car_racing.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>

#include "asyncrl/env/raster.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "car_dynamics.h"
#include "common.h"

namespace asyncrl::env {

// --- lap bookkeeping ------------------------------------------------------------------

void LapProgress::Start(int n, double lap_complete_percent) {
  n_ = n;
  lap_complete_percent_ = lap_complete_percent;
  visited_.assign(static_cast<std::size_t>(n), 0);
  visited_count_ = 0;
  new_lap_ = false;
}

bool LapProgress::Touch(int idx) {
  uint8_t& v = visited_[static_cast<std::size_t>(idx)];
  if (v != 0) return false;
  v = 1;
  ++visited_count_;
  if (idx == 0 && static_cast<double>(visited_count_) / n_ > lap_complete_percent_) new_lap_ = true;
  return true;
}

namespace {

using CR = CarRacing;
using detail::Car;
using TrackPoint = CarRacing::TrackPoint;

constexpr double kPi = std::numbers::pi;
constexpr double kDt = 1.0 / CR::kFps;
constexpr int kNoFreeze = 2500;                   // track generation steps at most
constexpr std::size_t kMaxTrack = kNoFreeze + 8;  // reserve: no track is longer
constexpr std::size_t kActionLogReserve = 1024;   // covers a TimeLimit(1000) episode
constexpr int kMaxTrackAttempts = 10000;          // Gymnasium retries forever; a failure this often is a bug
constexpr uintptr_t kTileTag = 0x1000;            // body userData of tile i: kTileTag + i

// One action as Step received it: three continuous values, or the discrete index in a[0].
// steer, gas, brake; or the discrete index in [0]
using LoggedAction = std::array<float, 3>;

// A road polygon to draw: a tile (tile >= 0, coloured by its state) or a border piece.
struct RoadPoly {
  double x[4], y[4];
  int tile = -1;
  bool red = false;  // border colour: red, else white
};

b2Vec2 Vec(double x, double y) { return b2Vec2(static_cast<float>(x), static_cast<float>(y)); }
double Sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }  // np.sign

// Gymnasium's _create_track from the current RNG state: 24 draws, then the track walk.
// Fills `raw` with the whole walk and `track` with the closed lap; false when the walk
// found no lap or its ends do not meet (the caller retries with the next draws).
// RNG use: per checkpoint the angle noise, then the radius, both drawn even for the first
// and last checkpoints, which overwrite them (as Gymnasium does); numpy's
// uniform(low, high) becomes Rng::Uniform(low, high) on asyncrl's xoshiro stream, so the
// draws match Gymnasium's in number and order but not in value.
bool CreateTrack(Rng& rng, std::vector<TrackPoint>& raw, std::vector<TrackPoint>& track) {
  struct Checkpoint {
    double alpha, x, y;
  };
  std::array<Checkpoint, CR::kCheckpoints> checkpoints;
  double start_alpha = 0.0;
  for (int c = 0; c < CR::kCheckpoints; ++c) {
    const double noise = rng.Uniform(0.0, 2 * kPi * 1 / CR::kCheckpoints);
    double alpha = 2 * kPi * c / CR::kCheckpoints + noise;
    double rad = rng.Uniform(CR::kTrackRad / 3, CR::kTrackRad);
    if (c == 0) {
      alpha = 0;
      rad = 1.5 * CR::kTrackRad;
    }
    if (c == CR::kCheckpoints - 1) {
      alpha = 2 * kPi * c / CR::kCheckpoints;
      start_alpha = 2 * kPi * (-0.5) / CR::kCheckpoints;
      rad = 1.5 * CR::kTrackRad;
    }
    checkpoints[static_cast<std::size_t>(c)] = {alpha, rad * std::cos(alpha), rad * std::sin(alpha)};
  }

  // walk from checkpoint to checkpoint, turning at most kTrackTurnRate per step
  double x = 1.5 * CR::kTrackRad, y = 0.0, beta = 0.0;
  int dest_i = 0, laps = 0, no_freeze = kNoFreeze;
  bool visited_other_side = false;
  raw.clear();
  while (true) {
    double alpha = std::atan2(y, x);
    if (visited_other_side && alpha > 0) {
      ++laps;
      visited_other_side = false;
    }
    if (alpha < 0) {
      visited_other_side = true;
      alpha += 2 * kPi;
    }
    double dest_x = 0.0, dest_y = 0.0;
    while (true) {  // the first checkpoint ahead (a literal port of Gymnasium's nested loops)
      bool failed = true;
      while (true) {
        const Checkpoint& cp = checkpoints[static_cast<std::size_t>(dest_i % CR::kCheckpoints)];
        dest_x = cp.x;
        dest_y = cp.y;
        if (alpha <= cp.alpha) {
          failed = false;
          break;
        }
        ++dest_i;
        if (dest_i % CR::kCheckpoints == 0) break;
      }
      if (!failed) break;
      alpha -= 2 * kPi;
    }
    const double r1x = std::cos(beta), r1y = std::sin(beta);
    const double p1x = -r1y, p1y = r1x;
    const double dest_dx = dest_x - x, dest_dy = dest_y - y;
    double proj = r1x * dest_dx + r1y * dest_dy;  // destination along the radial direction
    while (beta - alpha > 1.5 * kPi) beta -= 2 * kPi;
    while (beta - alpha < -1.5 * kPi) beta += 2 * kPi;
    const double prev_beta = beta;
    proj *= CR::kScale;
    if (proj > 0.3) beta -= std::min(CR::kTrackTurnRate, std::abs(0.001 * proj));
    if (proj < -0.3) beta += std::min(CR::kTrackTurnRate, std::abs(0.001 * proj));
    x += p1x * CR::kTrackDetailStep;
    y += p1y * CR::kTrackDetailStep;
    raw.push_back({alpha, prev_beta * 0.5 + beta * 0.5, x, y});
    if (laps > 4) break;
    if (--no_freeze == 0) break;
  }

  // the closed loop: between the last two passes through start_alpha, scanning backwards
  int i1 = -1, i2 = -1;
  for (int i = static_cast<int>(raw.size()) - 1;; --i) {
    if (i <= 0) return false;
    const bool pass = raw[static_cast<std::size_t>(i)].alpha > start_alpha &&
                      raw[static_cast<std::size_t>(i) - 1].alpha <= start_alpha;
    if (pass && i2 == -1) {
      i2 = i;
    } else if (pass && i1 == -1) {
      i1 = i;
      break;
    }
  }
  // Python's track[i1 : i2 - 1]; a lap this short (never seen) would make Gymnasium fail
  // with an IndexError, here it is a failed attempt
  if (i2 - 1 - i1 < 3) return false;
  track.assign(raw.begin() + i1, raw.begin() + (i2 - 1));

  // the ends must meet: the jump between them across the first heading at most one step
  const double first_perp_x = std::cos(track.front().beta), first_perp_y = std::sin(track.front().beta);
  const double gx = first_perp_x * (track.front().x - track.back().x);
  const double gy = first_perp_y * (track.front().y - track.back().y);
  return std::sqrt(gx * gx + gy * gy) <= CR::kTrackDetailStep;
}

// Gymnasium's red-white border flags: tiles ending 4 turning steps in one direction, each
// turning more than 20 % of the turn rate, and the 3 tiles before each of them (indices
// wrap as Python's negative indices do).
void BorderFlags(const std::vector<TrackPoint>& track, std::vector<uint8_t>& border) {
  const int n = static_cast<int>(track.size());
  auto at = [n](int k) { return static_cast<std::size_t>(k < 0 ? k + n : k); };
  border.assign(track.size(), 0);
  for (int i = 0; i < n; ++i) {
    bool good = true;
    double oneside = 0.0;
    for (int neg = 0; neg < CR::kBorderMinCount; ++neg) {
      const double beta1 = track[at(i - neg)].beta, beta2 = track[at(i - neg - 1)].beta;
      good = good && std::abs(beta1 - beta2) > CR::kTrackTurnRate * 0.2;
      oneside += Sign(beta1 - beta2);
    }
    good = good && std::abs(oneside) == CR::kBorderMinCount;
    border[static_cast<std::size_t>(i)] = good ? 1 : 0;
  }
  for (int i = 0; i < n; ++i) {
    for (int neg = 0; neg < CR::kBorderMinCount; ++neg) border[at(i - neg)] |= border[static_cast<std::size_t>(i)];
  }
}

const Space& ObservationSpace() {
  static const Space space = Space::Box({3, CR::kStateH, CR::kStateW}, std::vector<float>(CR::kObsSize, 0.0f),
                                        std::vector<float>(CR::kObsSize, 1.0f));
  return space;
}

[[noreturn]] void ThrowBadBoxAction(const Action& action, const Env& env) {
  std::string values;
  for (std::size_t i = 0; i < action.values.size(); ++i) values += (i == 0 ? "" : ", ") + Format(action.values[i]);
  throw InputError(Format("action [", values, "] is not valid for the action space ", env.action_space().ToString(),
                          " of ", env.spec().id, " (3 finite values: steer, gas, brake)"));
}

struct Sim;

// Gymnasium's FrictionDetector: a tile touched by anything gets its plain road colour;
// a wheel touching a tile counts it (grip) and, the first time, scores it.
class FrictionDetector final : public b2ContactListener {
 public:
  explicit FrictionDetector(Sim& sim) : sim_(sim) {}
  void BeginContact(b2Contact* contact) override { OnContact(contact, true); }
  void EndContact(b2Contact* contact) override { OnContact(contact, false); }

 private:
  void OnContact(b2Contact* contact, bool begin);
  Sim& sim_;
};

// One episode's Box2D world and the bodies in it; the per-tile state lives in the
// Episode (reused between episodes) and is reached through the pointers.
struct Sim {
  Sim() : world(b2Vec2(0.0f, 0.0f)) { world.SetContactListener(&listener); }
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

  FrictionDetector listener{*this};  // before the world, which keeps a pointer to it
  b2World world;
  std::optional<Car> car;
  LapProgress* progress = nullptr;
  std::vector<uint8_t>* touched = nullptr;  // tiles drawn in the plain road colour
  double* reward = nullptr;
};

void FrictionDetector::OnContact(b2Contact* contact, bool begin) {
  const uintptr_t u1 = contact->GetFixtureA()->GetBody()->GetUserData().pointer;
  const uintptr_t u2 = contact->GetFixtureB()->GetBody()->GetUserData().pointer;
  uintptr_t tile = 0, other = 0;
  if (u1 >= kTileTag) {
    tile = u1;
    other = u2;
  }
  if (u2 >= kTileTag) {
    tile = u2;
    other = u1;
  }
  if (tile == 0) return;
  const std::size_t idx = tile - kTileTag;
  (*sim_.touched)[idx] = 1;
  if (other < Car::kWheelTag || other >= Car::kWheelTag + 4) return;
  detail::CarWheel& wheel = sim_.car->wheels()[other - Car::kWheelTag];
  if (begin) {
    ++wheel.tiles;
    if (sim_.progress->Touch(static_cast<int>(idx))) *sim_.reward += 1000.0 / sim_.progress->tiles();
  } else {
    --wheel.tiles;
  }
}

}  // namespace

struct CarRacing::Episode {
  Episode() {
    raw_track.reserve(kMaxTrack);
    track.reserve(kMaxTrack);
    border.reserve(kMaxTrack);
    touched.reserve(kMaxTrack);
    road_polys.reserve(2 * kMaxTrack);
    progress.Reserve(static_cast<int>(kMaxTrack));
    actions.reserve(kActionLogReserve);
    frame = cv::Mat(kStateH, kStateW, CV_8UC3, cv::Scalar(0, 0, 0));
    state_raster.Begin(kStateW, kStateH, 0, 0, 0);
  }

  std::unique_ptr<Sim> sim;  // null before the first Reset
  Rng rng;
  Rng::State start_rng{};  // rng before the current episode's Reset drew anything
  std::vector<LoggedAction> actions;
  std::vector<TrackPoint> raw_track, track;
  std::vector<uint8_t> border, touched;
  std::vector<RoadPoly> road_polys;
  LapProgress progress;
  int attempts = 0;
  double road[3] = {102, 102, 102}, bg[3] = {102, 204, 102}, grass[3] = {102, 230, 102};
  double reward = 0.0, prev_reward = 0.0;
  double score = 0.0;  // the reward shown in the current frame (before its step's -0.1)
  double t = 0.0;
  bool needs_reset = true;
  cv::Mat frame;  // the current observation, 96x96 RGB
  Raster state_raster;
  mutable Raster video_raster;

  // Gymnasium's reset from the current RNG state; `render` draws the first frame.
  void Begin(const CarRacingOptions& o, bool render);
  // One step of Gymnasium's step(); a null action is the step inside Reset.
  StepResult Advance(const CarRacingOptions& o, const LoggedAction* a, bool render);
  // The scene into `raster` at width x height, showing `score`.
  void Draw(Raster& raster, int width, int height, double shown_score, cv::Mat& out) const;
};

void CarRacing::Episode::Begin(const CarRacingOptions& o, bool render) {
  start_rng = rng.state();
  sim.reset();
  sim = std::make_unique<Sim>();
  Sim& s = *sim;
  s.progress = &progress;
  s.touched = &touched;
  s.reward = &reward;
  reward = prev_reward = score = 0.0;
  t = 0.0;
  actions.clear();

  // _reinit_colors(randomize=True): road, background, one grass channel +20. numpy's
  // uniform(0, 210, size=3) is taken as three draws in channel order and integers(3) as
  // Rng::Below(3); the reference facts do not state numpy's internal order, this is ours.
  if (o.domain_randomize) {
    for (double& c : road) c = rng.Uniform(0.0, 210.0);
    for (double& c : bg) c = rng.Uniform(0.0, 210.0);
    std::copy(std::begin(bg), std::end(bg), std::begin(grass));
    grass[rng.Below(3)] += 20.0;
  }

  attempts = 0;
  while (true) {
    ++attempts;
    if (CreateTrack(rng, raw_track, track)) break;
    ASYNCRL_CHECK(attempts < kMaxTrackAttempts, "CarRacing: no track after ", attempts, " attempts");
  }
  BorderFlags(track, border);
  const int n = static_cast<int>(track.size());
  progress.Start(n, o.lap_complete_percent);
  touched.assign(track.size(), 0);

  // the tiles: sensor quads between consecutive track points, and the border pieces
  road_polys.clear();
  const double w = kTrackWidth;
  for (int i = 0; i < n; ++i) {
    const TrackPoint& p1 = track[static_cast<std::size_t>(i)];
    const TrackPoint& p2 = track[static_cast<std::size_t>(i == 0 ? n - 1 : i - 1)];
    const double c1 = std::cos(p1.beta), s1 = std::sin(p1.beta), c2 = std::cos(p2.beta), s2 = std::sin(p2.beta);
    RoadPoly tile;
    tile.tile = i;
    const double xs[4] = {p1.x - w * c1, p1.x + w * c1, p2.x + w * c2, p2.x - w * c2};
    const double ys[4] = {p1.y - w * s1, p1.y + w * s1, p2.y + w * s2, p2.y - w * s2};
    b2Vec2 vertices[4];
    for (int k = 0; k < 4; ++k) {
      tile.x[k] = xs[k];
      tile.y[k] = ys[k];
      vertices[k] = Vec(xs[k], ys[k]);
    }
    b2BodyDef bd;  // static
    bd.userData.pointer = kTileTag + static_cast<uintptr_t>(i);
    b2Body* body = s.world.CreateBody(&bd);
    b2PolygonShape shape;
    shape.Set(vertices, 4);
    b2FixtureDef fd;  // default density 0, friction 0.2
    fd.shape = &shape;
    fd.isSensor = true;
    body->CreateFixture(&fd);
    road_polys.push_back(tile);
    if (border[static_cast<std::size_t>(i)] != 0) {
      const double side = Sign(p2.beta - p1.beta);
      const double in = side * w, out = side * (w + kBorder);
      RoadPoly b;
      const double bx[4] = {p1.x + in * c1, p1.x + out * c1, p2.x + out * c2, p2.x + in * c2};
      const double by[4] = {p1.y + in * s1, p1.y + out * s1, p2.y + out * s2, p2.y + in * s2};
      std::copy(bx, bx + 4, b.x);
      std::copy(by, by + 4, b.y);
      b.red = i % 2 != 0;
      road_polys.push_back(b);
    }
  }

  s.car.emplace(s.world, track[0].beta, track[0].x, track[0].y);
  needs_reset = false;
  Advance(o, nullptr, render);
}

StepResult CarRacing::Episode::Advance(const CarRacingOptions& o, const LoggedAction* a, bool render) {
  Sim& s = *sim;
  Car& car = *s.car;
  if (a != nullptr) {
    if (o.continuous) {
      car.Steer(-static_cast<double>((*a)[0]));
      car.Gas((*a)[1]);
      car.Brake((*a)[2]);
    } else {
      const int index = static_cast<int>((*a)[0]);
      car.Steer(-0.6 * (index == 1) + 0.6 * (index == 2));
      car.Gas(0.2 * (index == 3));
      car.Brake(0.8 * (index == 4));
    }
  }
  car.Step(kDt);
  s.world.Step(static_cast<float>(kDt), kVelocityIterations, kPositionIterations);
  t += kDt;
  score = reward;
  if (render) Draw(state_raster, kStateW, kStateH, score, frame);

  StepResult r;
  if (a == nullptr) return r;  // Reset's step: no reward, no end
  reward -= 0.1;               // per frame; fuel is not charged
  r.reward = reward - prev_reward;
  prev_reward = reward;
  if (progress.finished()) r.terminated = true;
  const b2Vec2& pos = car.hull()->GetPosition();
  if (std::abs(static_cast<double>(pos.x)) > kPlayfield || std::abs(static_cast<double>(pos.y)) > kPlayfield) {
    r.terminated = true;
    r.reward = -100;
  }
  needs_reset = r.terminated;
  return r;
}

// --- drawing ----------------------------------------------------------------------------

namespace {

// Gymnasium's picture geometry: world -> the 1000x800 window (rotated so that the car
// faces up, the car at (500, 600) after pygame's vertical flip) -> the target size.
struct View {
  double zoom, ca, sa, px, py, sx, sy;
  RasterPoint World(double x, double y) const {
    const double dx = x - px, dy = y - py;
    const double wx = (dx * ca - dy * sa) * zoom + CR::kWindowW / 2.0;
    const double wy = (dx * sa + dy * ca) * zoom + CR::kWindowH / 4.0;
    return {wx * sx, (CR::kWindowH - wy) * sy};
  }
  // window coordinates after the flip (the indicators and the score)
  RasterPoint Screen(double x, double y) const { return {x * sx, y * sy}; }
};

// Seven-segment digits for the score: segments a..g as rectangles of a digit whose box is
// (x, y, x + w, y + h) in window pixels; masks bit 0 = a (top) ... bit 6 = g (middle).
constexpr uint8_t kDigitMasks[10] = {0x3f, 0x06, 0x5b, 0x4f, 0x66, 0x6d, 0x7d, 0x07, 0x7f, 0x6f};
constexpr uint8_t kMinusMask = 0x40;

void DrawDigit(Raster& raster, const View& v, uint8_t mask, double x, double y) {
  constexpr double kW = 18.0, kH = 30.0, kT = 4.5;  // about pygame's 42-px default font
  const double mid = y + kH / 2;
  const double rects[7][4] = {
      {x, y, x + kW, y + kT},                   // a
      {x + kW - kT, y, x + kW, mid},            // b
      {x + kW - kT, mid, x + kW, y + kH},       // c
      {x, y + kH - kT, x + kW, y + kH},         // d
      {x, mid, x + kT, y + kH},                 // e
      {x, y, x + kT, mid},                      // f
      {x, mid - kT / 2, x + kW, mid + kT / 2},  // g
  };
  for (int k = 0; k < 7; ++k) {
    if ((mask & (1 << k)) == 0) continue;
    const double* q = rects[k];
    const RasterPoint p[4] = {v.Screen(q[0], q[1]), v.Screen(q[2], q[1]), v.Screen(q[2], q[3]), v.Screen(q[0], q[3])};
    raster.Fill(p, 255, 255, 255);
  }
}

}  // namespace

void CarRacing::Episode::Draw(Raster& raster, int width, int height, double shown_score, cv::Mat& out) const {
  const Sim& s = *sim;
  const Car& car = *s.car;
  const b2Body* hull = car.hull();
  const double zoom = 0.1 * kScale * std::max(1.0 - t, 0.0) + kZoom * kScale * std::min(t, 1.0);
  const double angle = -static_cast<double>(hull->GetAngle());
  const View v{zoom,
               std::cos(angle),
               std::sin(angle),
               hull->GetPosition().x,
               hull->GetPosition().y,
               static_cast<double>(width) / kWindowW,
               static_cast<double>(height) / kWindowH};
  raster.Begin(width, height, 0, 0, 0);  // pygame's new surface is black
  RasterPoint q[8];
  // a quad of q in colour c + add, truncated to integers as Gymnasium's int(c)
  auto fill_quad = [&](const double(&c)[3], double add) {
    raster.Fill(std::span(q, 4), static_cast<float>(std::floor(c[0] + add)), static_cast<float>(std::floor(c[1] + add)),
                static_cast<float>(std::floor(c[2] + add)));
  };
  auto quad = [&](const double* xs, const double* ys) {
    for (int k = 0; k < 4; ++k) q[k] = v.World(xs[k], ys[k]);
  };
  // the field (not culled), then the grass squares: every other square of a 40x40 grid
  {
    const double b = kPlayfield;
    const double xs[4] = {b, b, -b, -b}, ys[4] = {b, -b, -b, b};
    quad(xs, ys);
    fill_quad(bg, 0.0);
    raster.EndLayer();
  }
  for (int gx = -20; gx < 20; gx += 2) {
    for (int gy = -20; gy < 20; gy += 2) {
      const double x0 = kGrassDim * gx, y0 = kGrassDim * gy;
      const double xs[4] = {x0 + kGrassDim, x0, x0, x0 + kGrassDim}, ys[4] = {y0, y0, y0 + kGrassDim, y0 + kGrassDim};
      quad(xs, ys);
      fill_quad(grass, 0.0);
    }
  }
  raster.EndLayer();
  // road tiles (shaded by index until touched) and borders, one layer so they abut cleanly
  for (const RoadPoly& p : road_polys) {
    quad(p.x, p.y);
    if (p.tile >= 0) {
      const bool plain = touched[static_cast<std::size_t>(p.tile)] != 0;
      const double shade = plain ? 0.0 : 0.01 * (p.tile % 3) * 255;
      fill_quad(road, shade);
    } else if (p.red) {
      raster.Fill(std::span(q, 4), 255, 0, 0);
    } else {
      raster.Fill(std::span(q, 4), 255, 255, 255);
    }
  }
  raster.EndLayer();

  // the car: wheels, their rotating stripes, then the hull
  auto body_fixtures = [&](const b2Body* body, float r, float g, float b) {
    const b2Transform& xf = body->GetTransform();
    for (const b2Fixture* f = body->GetFixtureList(); f != nullptr; f = f->GetNext()) {
      const auto* poly = static_cast<const b2PolygonShape*>(f->GetShape());
      for (int k = 0; k < poly->m_count; ++k) {
        const b2Vec2 p = b2Mul(xf, poly->m_vertices[k]);
        q[k] = v.World(p.x, p.y);
      }
      raster.Fill(std::span(q, static_cast<std::size_t>(poly->m_count)), r, g, b);
    }
  };
  for (const detail::CarWheel& w : car.wheels()) body_fixtures(w.body, 0, 0, 0);
  raster.EndLayer();
  for (const detail::CarWheel& w : car.wheels()) {
    const double a1 = w.phase, a2 = w.phase + 1.2;
    const double s1 = std::sin(a1), s2 = std::sin(a2);
    double c1 = std::cos(a1), c2 = std::cos(a2);
    if (s1 > 0 && s2 > 0) continue;
    if (s1 > 0) c1 = Sign(c1);
    if (s2 > 0) c2 = Sign(c2);
    const double hw = Car::kWheelW * Car::kSize, hr = Car::kWheelR * Car::kSize;
    const double lx[4] = {-hw, hw, hw, -hw}, ly[4] = {hr * c1, hr * c1, hr * c2, hr * c2};
    const b2Transform& xf = w.body->GetTransform();
    for (int k = 0; k < 4; ++k) {
      const b2Vec2 p = b2Mul(xf, Vec(lx[k], ly[k]));
      q[k] = v.World(p.x, p.y);
    }
    raster.Fill(std::span(q, 4), 77, 77, 77);
  }
  raster.EndLayer();
  body_fixtures(hull, 204, 0, 0);
  raster.EndLayer();

  // the indicator bar, in window coordinates after the flip
  const double win_w = kWindowW, win_h = kWindowH, sw = win_w / 40.0, sh = win_h / 40.0;
  auto rect = [&](double x0, double y0, double x1, double y1, float r, float g, float b) {
    q[0] = v.Screen(x0, y0), q[1] = v.Screen(x1, y0), q[2] = v.Screen(x1, y1), q[3] = v.Screen(x0, y1);
    raster.Fill(std::span(q, 4), r, g, b);
  };
  rect(0, win_h - 5 * sh, win_w, win_h, 0, 0, 0);
  raster.EndLayer();
  auto vertical = [&](int place, double value, double shown, float r, float g, float b) {
    if (std::abs(value) > 1e-4) rect(place * sw, win_h - (sh + sh * shown), (place + 1) * sw, win_h - sh, r, g, b);
  };
  auto horizontal = [&](int place, double value, double shown, float r, float g, float b) {
    if (std::abs(value) > 1e-4) rect(place * sw, win_h - 4 * sh, (place + shown) * sw, win_h - 2 * sh, r, g, b);
  };
  const b2Vec2 vel = hull->GetLinearVelocity();
  const double speed = std::sqrt(static_cast<double>(vel.x) * vel.x + static_cast<double>(vel.y) * vel.y);
  vertical(5, speed, 0.02 * speed, 255, 255, 255);
  const auto& wheels = car.wheels();
  for (int i = 0; i < 4; ++i) {
    const double omega = wheels[static_cast<std::size_t>(i)].omega;
    vertical(7 + i, omega, 0.01 * omega, i < 2 ? 0 : 51, 0, 255);  // ABS sensors
  }
  const double steer = wheels[0].joint->GetJointAngle();
  horizontal(20, steer, -10.0 * steer, 0, 255, 0);
  const double gyro = hull->GetAngularVelocity();
  horizontal(30, gyro, -0.8 * gyro, 255, 0, 0);
  raster.EndLayer();

  // the score, f"{reward:04.0f}", centred at (60, H - H * 2.5 / 40) of the window
  char text[32];
  const int len = std::snprintf(text, sizeof text, "%04.0f", shown_score);
  constexpr double kAdvance = 23.5, kDigitH = 30.0;
  const double x0 = 60.0 - kAdvance * len / 2 + (kAdvance - 18.0) / 2, y0 = win_h - win_h * 2.5 / 40 - kDigitH / 2;
  for (int i = 0; i < len && i < static_cast<int>(sizeof text); ++i) {
    const char c = text[i];
    const uint8_t mask = c == '-' ? kMinusMask : (c >= '0' && c <= '9' ? kDigitMasks[c - '0'] : 0);
    DrawDigit(raster, v, mask, x0 + kAdvance * i, y0);
  }
  raster.EndLayer();
  raster.Finish(out);
}

// --- the Env ------------------------------------------------------------------------------

namespace {

void FrameToChw(const cv::Mat& frame, std::span<float> obs) {
  const std::size_t plane = static_cast<std::size_t>(CR::kStateW) * CR::kStateH;
  for (int y = 0; y < CR::kStateH; ++y) {
    const uint8_t* p = frame.ptr<uint8_t>(y);
    const std::size_t row = static_cast<std::size_t>(y) * CR::kStateW;
    for (int x = 0; x < CR::kStateW; ++x) {
      for (std::size_t c = 0; c < 3; ++c)
        obs[c * plane + row + static_cast<std::size_t>(x)] =
            static_cast<float>(p[3 * x + static_cast<int>(c)]) / 255.0f;
    }
  }
}

}  // namespace

const EnvSpec& CarRacing::Spec() {
  static const EnvSpec spec{.id = "CarRacing-v3",
                            .max_episode_steps = 1000,
                            .reward_threshold = 900.0,
                            .has_reward_threshold = true,
                            .render_fps = 50.0,
                            .has_noop = true,
                            .noop_values = {0.0f, 0.0f, 0.0f}};  // no steering, gas or brake
  return spec;
}

const EnvSpec& CarRacing::DiscreteSpec() {
  static const EnvSpec spec{.id = "CarRacingDiscrete-v3",
                            .max_episode_steps = 1000,
                            .reward_threshold = 900.0,
                            .has_reward_threshold = true,
                            .render_fps = 50.0,
                            .has_noop = true,
                            .noop_index = 0};  // do nothing
  return spec;
}

CarRacing::CarRacing(const CarRacingOptions& options) : options_(options), episode_(std::make_unique<Episode>()) {
  if (!(options.lap_complete_percent > 0.0 && options.lap_complete_percent <= 1.0)) {
    throw InputError(
        Format(spec().id, ": lap_complete_percent must lie in (0, 1], got ", options.lap_complete_percent));
  }
  episode_->rng.Seed(detail::EnvSeed(0, spec().id));
}

CarRacing::~CarRacing() = default;

const EnvSpec& CarRacing::spec() const { return options_.continuous ? Spec() : DiscreteSpec(); }

const Space& CarRacing::observation_space() const { return ObservationSpace(); }

const Space& CarRacing::action_space() const {
  static const Space discrete = Space::Discrete(kNumActions);
  static const Space box = Space::Box({3}, {-1.0f, 0.0f, 0.0f}, {1.0f, 1.0f, 1.0f});
  return options_.continuous ? box : discrete;
}

void CarRacing::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, kObsSize, *this);
  Episode& e = *episode_;
  if (seed) e.rng.Seed(detail::EnvSeed(*seed, spec().id));
  e.Begin(options_, /*render=*/true);
  FrameToChw(e.frame, obs);
}

StepResult CarRacing::Step(const Action& action, std::span<float> obs) {
  Episode& e = *episode_;
  if (e.needs_reset) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  LoggedAction a{};
  if (options_.continuous) {
    if (action.values.size() != 3 || !std::isfinite(action.values[0]) || !std::isfinite(action.values[1]) ||
        !std::isfinite(action.values[2])) [[unlikely]]
      ThrowBadBoxAction(action, *this);
    a[0] = action.values[0];
    a[1] = action.values[1];
    a[2] = action.values[2];
  } else {
    a[0] = static_cast<float>(detail::CheckedDiscreteAction(action, kNumActions, *this));
  }
  detail::CheckObsBuffer(obs, kObsSize, *this);
  e.actions.push_back(a);  // within the reserved capacity for episodes up to 1024 steps
  const StepResult r = e.Advance(options_, &a, /*render=*/true);
  FrameToChw(e.frame, obs);
  return r;
}

cv::Mat CarRacing::Render() const {
  cv::Mat out;
  RenderInto(out);
  return out;
}

void CarRacing::RenderInto(cv::Mat& out) const {
  const Episode& e = *episode_;
  if (!e.sim) {
    out.create(kVideoH, kVideoW, CV_8UC3);
    out.setTo(cv::Scalar(0, 0, 0));
    return;
  }
  e.Draw(e.video_raster, kVideoW, kVideoH, e.reward, out);
}

void CarRacing::RenderObservationInto(cv::Mat& out) const {
  const Episode& e = *episode_;
  if (!e.sim || e.frame.empty()) {
    out.create(kStateH, kStateW, CV_8UC3);
    out.setTo(cv::Scalar(0, 0, 0));
    return;
  }
  e.frame.copyTo(out);
}

namespace {
void RequireStarted(const std::unique_ptr<Sim>& sim) {
  ASYNCRL_CHECK(sim != nullptr, "CarRacing: no episode yet (call Reset)");
}
}  // namespace

std::span<const CarRacing::TrackPoint> CarRacing::track() const {
  RequireStarted(episode_->sim);
  return episode_->track;
}

bool CarRacing::border(int tile) const {
  RequireStarted(episode_->sim);
  ASYNCRL_CHECK(tile >= 0 && tile < static_cast<int>(episode_->border.size()), "tile ", tile);
  return episode_->border[static_cast<std::size_t>(tile)] != 0;
}

int CarRacing::track_attempts() const { return episode_->attempts; }

const LapProgress& CarRacing::progress() const { return episode_->progress; }

CarRacing::BodyState CarRacing::hull_state() const {
  RequireStarted(episode_->sim);
  const b2Body* b = episode_->sim->car->hull();
  return {b->GetPosition().x,       b->GetPosition().y,       b->GetAngle(),
          b->GetLinearVelocity().x, b->GetLinearVelocity().y, b->GetAngularVelocity()};
}

CarRacing::WheelState CarRacing::wheel_state(int wheel) const {
  RequireStarted(episode_->sim);
  ASYNCRL_CHECK(wheel >= 0 && wheel < 4, "wheel ", wheel);
  const detail::CarWheel& w = episode_->sim->car->wheels()[static_cast<std::size_t>(wheel)];
  return {w.gas,
          w.brake,
          w.steer,
          w.phase,
          w.omega,
          w.joint->GetJointAngle(),
          w.tiles,
          w.body->GetPosition().x,
          w.body->GetPosition().y};
}

double CarRacing::total_reward() const { return episode_->reward; }

double CarRacing::time() const { return episode_->t; }

int64_t CarRacing::episode_steps() const { return static_cast<int64_t>(episode_->actions.size()); }

const cv::Mat& CarRacing::state_frame() const { return episode_->frame; }

CarRacing::Colors CarRacing::colors() const {
  const Episode& e = *episode_;
  Colors c;
  std::copy(std::begin(e.road), std::end(e.road), c.road);
  std::copy(std::begin(e.bg), std::end(e.bg), c.bg);
  std::copy(std::begin(e.grass), std::end(e.grass), c.grass);
  return c;
}

// Payload: options (continuous, lap_complete_percent, domain_randomize); started; the RNG
// at the episode's start; u64 n and n actions (3 f32, or u8 index); the current RNG;
// needs_reset; the checks the replay must reach: reward (f64), time (f64), hull x, y,
// angle (f32).
std::vector<uint8_t> CarRacing::SaveState() const {
  const Episode& e = *episode_;
  StateWriter w(spec().id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteBool(options_.continuous);
  p.WriteF64(options_.lap_complete_percent);
  p.WriteBool(options_.domain_randomize);
  const bool started = e.sim != nullptr;
  WriteEpisodeLog(p, options_.continuous, started, started ? e.start_rng : e.rng.state(), e.actions, e.rng.state(),
                  e.needs_reset);
  p.WriteF64(e.reward);
  p.WriteF64(e.t);
  const b2Body* hull = started ? e.sim->car->hull() : nullptr;
  p.WriteF32(hull ? hull->GetPosition().x : 0.0f);
  p.WriteF32(hull ? hull->GetPosition().y : 0.0f);
  p.WriteF32(hull ? hull->GetAngle() : 0.0f);
  return w.Finish();
}

void CarRacing::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, spec().id, kStateVersion);
  CarRacingOptions saved;
  saved.continuous = r.ReadBool();
  saved.lap_complete_percent = r.ReadF64();
  saved.domain_randomize = r.ReadBool();
  if (saved.continuous != options_.continuous || saved.lap_complete_percent != options_.lap_complete_percent ||
      saved.domain_randomize != options_.domain_randomize) {
    r.Fail(Format("the state was saved with lap_complete_percent ", saved.lap_complete_percent, ", domain_randomize ",
                  saved.domain_randomize, "; this env has lap_complete_percent ", options_.lap_complete_percent,
                  ", domain_randomize ", options_.domain_randomize));
  }
  EpisodeLog<3> episode = ReadEpisodeLog<3>(r, options_.continuous, kNumActions);
  const bool started = episode.started;
  const Rng::State start = episode.start, current = episode.current;
  const bool needs_reset = episode.needs_reset;
  const std::vector<LoggedAction>& log = episode.actions;
  const uint64_t n = log.size();
  const double reward = r.ReadF64();
  const double t = r.ReadF64();
  const float hx = r.ReadF32(), hy = r.ReadF32(), ha = r.ReadF32();
  r.ExpectEnd();

  auto fresh = std::make_unique<Episode>();
  fresh->actions.reserve(std::max<std::size_t>(static_cast<std::size_t>(n), kActionLogReserve));
  if (!started) {
    if (start != current || !needs_reset || reward != 0.0 || t != 0.0) {
      r.Fail("inconsistent state of an env that was never reset");
    }
    fresh->rng.set_state(current);
  } else {
    // replay the episode into a new world, drawing only its last frame
    fresh->rng.set_state(start);
    fresh->Begin(options_, /*render=*/log.empty());
    for (std::size_t i = 0; i < log.size(); ++i) {
      if (fresh->needs_reset) r.Fail(Format("the episode ends at step ", i, " of the ", log.size(), " logged"));
      fresh->actions.push_back(log[i]);
      fresh->Advance(options_, &log[i], /*render=*/i + 1 == log.size());
    }
    const b2Body* hull = fresh->sim->car->hull();
    if (fresh->rng.state() != current || fresh->needs_reset != needs_reset || fresh->reward != reward ||
        fresh->t != t || hull->GetPosition().x != hx || hull->GetPosition().y != hy || hull->GetAngle() != ha) {
      r.Fail(
          "replaying the logged episode does not reach the saved state (corrupt bytes, or saved by another build "
          "of asyncrl or Box2D)");
    }
  }
  episode_ = std::move(fresh);
}

}  // namespace asyncrl::env
