// MinAtar Asterix, from ../shared/reference/minatar.md section 2: the player walks the middle
// eight rows; gold and enemies cross them, one lane per row. Gold scores +1, an enemy ends it.
#include "asyncrl/env/minatar/asterix.h"

#include <memory>

#include "asyncrl/env/minatar/game.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env::minatar {
namespace {

constexpr int kLanes = 8;
constexpr int kSpawnPeriod = 10;
constexpr int kMovePeriod = 5;
constexpr int kRampInterval = 100;
constexpr int kMaxRampLevel = 9;  // both periods reach 1 at the ninth event (table 2.5)

class Asterix final : public Game {
 public:
  const char* name() const override { return "Asterix"; }
  int channels() const override { return 4; }
  std::vector<std::string> channel_names() const override { return {"player", "enemy", "trail", "gold"}; }

  void Reset(Stream&) override { s_ = AsterixState{}; }  // 2.2: no draws

  int Act(int action, Stream& rng) override {
    if (s_.terminal) return 0;
    int reward = 0;
    // 2.3 step 2: the attempt counts even when it placed nothing
    if (s_.spawn_timer == 0) {
      Spawn(rng);
      s_.spawn_timer = s_.spawn_period;
    }
    // step 3
    if (action == kLeft && s_.col > 0) --s_.col;
    if (action == kRight && s_.col < kGrid - 1) ++s_.col;
    if (action == kUp && s_.row > 1) --s_.row;
    if (action == kDown && s_.row < kGrid - 2) ++s_.row;
    // step 4: contact check A (the player's row is lane row - 1)
    reward += Contact(s_.lanes[s_.row - 1]);
    // step 5: all objects move together, a fresh spawn too
    if (s_.move_timer == 0) {
      s_.move_timer = s_.move_period;
      for (int k = 0; k < kLanes; ++k) {
        AsterixObject& o = s_.lanes[k];
        if (!o.present) continue;
        o.col += o.right ? 1 : -1;
        if (o.col < 0 || o.col >= kGrid) {
          o = AsterixObject{};
        } else if (k + 1 == s_.row) {
          reward += Contact(o);
        }
      }
    }
    // step 6
    --s_.spawn_timer;
    --s_.move_timer;
    // step 7: the time ramp (2.5)
    if (ramping_ && (s_.spawn_period > 1 || s_.move_period > 1)) {
      if (s_.ramp_timer >= 0) {
        --s_.ramp_timer;
      } else {
        if (s_.move_period > 1 && s_.ramp_level % 2 == 1) --s_.move_period;
        if (s_.spawn_period > 1) --s_.spawn_period;
        ++s_.ramp_level;
        s_.ramp_timer = kRampInterval;
      }
    }
    return reward;
  }

  bool terminal() const override { return s_.terminal; }

  void Observe(std::span<float> chw) const override {
    const auto at = [&](int k, int r, int c) -> float& { return chw[k * 100 + r * kGrid + c]; };
    at(0, s_.row, s_.col) = 1.0f;
    for (int k = 0; k < kLanes; ++k) {
      const AsterixObject& o = s_.lanes[k];
      if (!o.present) continue;
      at(o.gold ? 3 : 1, k + 1, o.col) = 1.0f;
      // the trail is on the side the object came from, omitted off the grid
      const int behind = o.col + (o.right ? -1 : 1);
      if (behind >= 0 && behind < kGrid) at(2, k + 1, behind) = 1.0f;
    }
  }

  std::vector<uint8_t> SaveState() const override { return EncodeAsterix(s_); }
  void RestoreState(std::span<const uint8_t> bytes) override { s_ = DecodeAsterix(bytes); }

 private:
  // the contact rule of 2.3 step 4 for the object of the player's lane
  int Contact(AsterixObject& o) {
    if (!o.present || o.col != s_.col) return 0;
    if (o.gold) {
      o = AsterixObject{};
      return 1;
    }
    s_.terminal = true;  // the enemy stays where it is
    return 0;
  }

  // 2.4: U (direction), U (kind), then the lane among the free ones (both U are spent even
  // when no lane is free)
  void Spawn(Stream& rng) {
    const bool right = rng.Uniform() < 0.5;
    const bool gold = rng.Uniform() < 1.0 / 3.0;
    int free[kLanes];
    int n = 0;
    for (int k = 0; k < kLanes; ++k) {
      if (!s_.lanes[k].present) free[n++] = k;
    }
    if (n == 0) return;
    s_.lanes[free[rng.Integer(0, n - 1)]] = {
        .present = true, .col = right ? 0 : kGrid - 1, .right = right, .gold = gold};
  }

  AsterixState s_;
};

}  // namespace

std::vector<uint8_t> EncodeAsterix(const AsterixState& s) {
  ByteWriter w;
  w.WriteI32(s.row);
  w.WriteI32(s.col);
  for (const AsterixObject& o : s.lanes) {
    w.WriteBool(o.present);
    w.WriteI32(o.col);
    w.WriteBool(o.right);
    w.WriteBool(o.gold);
  }
  for (int v : {s.spawn_period, s.spawn_timer, s.move_period, s.move_timer, s.ramp_timer, s.ramp_level}) w.WriteI32(v);
  w.WriteBool(s.terminal);
  return w.Take();
}

AsterixState DecodeAsterix(std::span<const uint8_t> bytes) {
  ByteReader r(bytes, "MinAtar Asterix state");
  const auto in = [&](const char* what, int lo, int hi) {
    const int v = r.ReadI32();
    if (v < lo || v > hi) r.Fail(Format(what, " ", v, " outside [", lo, ", ", hi, "]"));
    return v;
  };
  AsterixState s;
  s.row = in("player row", 1, kGrid - 2);
  s.col = in("player column", 0, kGrid - 1);
  for (AsterixObject& o : s.lanes) {
    o.present = r.ReadBool();
    o.col = in("object column", 0, kGrid - 1);
    o.right = r.ReadBool();
    o.gold = r.ReadBool();
  }
  s.spawn_period = in("spawn period", 1, kSpawnPeriod);
  s.spawn_timer = in("spawn countdown", 0, kSpawnPeriod);
  s.move_period = in("move period", 1, kMovePeriod);
  s.move_timer = in("move countdown", 0, kMovePeriod);
  s.ramp_timer = in("ramp countdown", -1, kRampInterval);
  s.ramp_level = in("ramp level", 0, kMaxRampLevel);
  s.terminal = r.ReadBool();
  r.ExpectEnd();
  return s;
}

std::unique_ptr<Game> MakeAsterix() { return std::make_unique<Asterix>(); }

}  // namespace asyncrl::env::minatar
