// MinAtar Space Invaders, from ../shared/reference/minatar.md section 6 (the spec's step
// numbers are cited as 6.3.N). Deterministic: it draws nothing from the stream. The three
// boolean grids are ten 10-bit rows each, so a shift of the block or of the bullets is a
// handful of integer operations.
#include <bit>
#include <string>
#include <vector>

#include "asyncrl/env/minatar/game.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "space_invaders_internal.h"

namespace asyncrl::env::minatar {
namespace {

constexpr char kName[] = "SpaceInvaders";
constexpr uint32_t kStateVersion = 1;
constexpr uint16_t kRowMask = 0x3ff;
constexpr uint16_t kColumn0 = 1u << 0;
constexpr uint16_t kColumn9 = 1u << 9;
constexpr int kCooldown = 5;
constexpr int kFirePeriod = 10;
constexpr int kInitialMovePeriod = 12;
constexpr int kLowestMovePeriod = 6;

bool Has(const Rows& g, int r, int c) { return (g[r] >> c) & 1u; }

int Count(const Rows& g) {
  int n = 0;
  for (uint16_t row : g) n += std::popcount(row);
  return n;
}

uint16_t AnyRow(const Rows& g) {
  uint16_t any = 0;
  for (uint16_t row : g) any |= row;
  return any;
}

class SpaceInvaders final : public Game {
 public:
  SpaceInvaders() : s_(SpaceInvadersStart()) {}
  const char* name() const override { return kName; }
  int channels() const override { return 6; }
  std::vector<std::string> channel_names() const override {
    return {"cannon", "alien", "alien_left", "alien_right", "friendly_bullet", "enemy_bullet"};
  }
  void Reset(Stream&) override { s_ = SpaceInvadersStart(); }
  bool terminal() const override { return s_.terminal; }
  int Act(int action, Stream& rng) override;
  void Observe(std::span<float> chw) const override;
  std::vector<uint8_t> SaveState() const override { return EncodeSpaceInvaders(s_); }
  void RestoreState(std::span<const uint8_t> bytes) override { s_ = DecodeSpaceInvaders(bytes); }

 private:
  SpaceInvadersState s_;
};

int SpaceInvaders::Act(int action, Stream&) {
  SpaceInvadersState& s = s_;
  if (s.terminal) return 0;  // 6.3.1
  // 6.3.2: fire takes precedence; l/r move only when not firing
  if (action == kFire && s.cooldown == 0) {
    s.player_bullets[9] |= static_cast<uint16_t>(1u << s.cannon);
    s.cooldown = kCooldown;
  } else if (action == kLeft) {
    if (s.cannon > 0) --s.cannon;
  } else if (action == kRight) {
    if (s.cannon < 9) ++s.cannon;
  }
  const uint16_t cannon = static_cast<uint16_t>(1u << s.cannon);
  // 6.3.3: player bullets up one row (row 0 drops off)
  for (int r = 0; r < 9; ++r) s.player_bullets[r] = s.player_bullets[r + 1];
  s.player_bullets[9] = 0;
  // 6.3.4: enemy bullets down one row (row 9 drops off), then the cannon test
  for (int r = 9; r > 0; --r) s.enemy_bullets[r] = s.enemy_bullets[r - 1];
  s.enemy_bullets[0] = 0;
  if (s.enemy_bullets[9] & cannon) s.terminal = true;
  // 6.3.5
  if (s.aliens[9] & cannon) s.terminal = true;
  // 6.3.6: the block moves
  if (s.move_countdown == 0) {
    const int alive = Count(s.aliens);  // before this step's hits
    s.move_countdown = alive < s.move_period ? alive : s.move_period;
    const uint16_t any = AnyRow(s.aliens);
    if ((!s.moving_right && (any & kColumn0)) || (s.moving_right && (any & kColumn9))) {
      s.moving_right = !s.moving_right;
      if (s.aliens[9]) s.terminal = true;
      // down one row; row 9 wraps round to row 0 (only in the terminal case)
      const uint16_t bottom = s.aliens[9];
      for (int r = 9; r > 0; --r) s.aliens[r] = s.aliens[r - 1];
      s.aliens[0] = bottom;
    } else if (s.moving_right) {
      for (uint16_t& row : s.aliens) row = static_cast<uint16_t>((row << 1) & kRowMask);
    } else {
      for (uint16_t& row : s.aliens) row = static_cast<uint16_t>(row >> 1);
    }
    if (s.aliens[9] & cannon) s.terminal = true;
  }
  // 6.3.7: the alien nearest the cannon's column (ties to the smaller column) fires from the
  // lowest alien of that column
  if (s.fire_countdown == 0) {
    s.fire_countdown = kFirePeriod;
    const uint16_t any = AnyRow(s.aliens);
    int column = -1;
    for (int d = 0; d < kGrid && column < 0; ++d) {
      if (s.cannon - d >= 0 && ((any >> (s.cannon - d)) & 1u)) {
        column = s.cannon - d;
      } else if (s.cannon + d <= 9 && ((any >> (s.cannon + d)) & 1u)) {
        column = s.cannon + d;
      }
    }
    if (column >= 0) {
      for (int r = 9; r >= 0; --r) {
        if (Has(s.aliens, r, column)) {
          s.enemy_bullets[r] |= static_cast<uint16_t>(1u << column);
          break;
        }
      }
    }
  }
  // 6.3.8: hits
  int reward = 0;
  for (int r = 0; r < kGrid; ++r) {
    const uint16_t hit = s.aliens[r] & s.player_bullets[r];
    if (hit) {
      reward += std::popcount(hit);
      s.aliens[r] &= static_cast<uint16_t>(~hit);
      s.player_bullets[r] &= static_cast<uint16_t>(~hit);
    }
  }
  // 6.3.9: countdowns
  if (s.cooldown > 0) --s.cooldown;
  --s.move_countdown;
  --s.fire_countdown;
  // 6.3.10: a cleared wave ramps and refills; direction, countdowns and bullets stay
  if (AnyRow(s.aliens) == 0) {
    if (ramping_ && s.move_period > kLowestMovePeriod) {
      --s.move_period;
      ++s.ramp_level;
    }
    s.aliens = SpaceInvadersWave();
  }
  return reward;
}

void SpaceInvaders::Observe(std::span<float> chw) const {
  chw[0 * 100 + 9 * 10 + s_.cannon] = 1.0f;
  // each set bit of a row is one cell; walking set bits only keeps this cheap
  auto put = [&](const Rows& g, int k) {
    for (int r = 0; r < kGrid; ++r) {
      for (uint32_t bits = g[r]; bits != 0; bits &= bits - 1) {
        const int i = k * 100 + r * 10 + std::countr_zero(bits);
        chw[static_cast<std::size_t>(i)] = 1.0f;
      }
    }
  };
  put(s_.aliens, 1);
  put(s_.aliens, s_.moving_right ? 3 : 2);
  put(s_.player_bullets, 4);
  put(s_.enemy_bullets, 5);
}

void WriteRows(ByteWriter& w, const Rows& g) {
  for (uint16_t row : g) w.WriteU32(row);
}

Rows ReadRows(ByteReader& r, const char* what) {
  Rows g{};
  for (int i = 0; i < kGrid; ++i) {
    const uint32_t row = r.ReadU32();
    if (row > kRowMask) r.Fail(Format(what, " row ", i, " is ", row, ", not a 10-bit row"));
    g[i] = static_cast<uint16_t>(row);
  }
  return g;
}

int ReadInt(ByteReader& r, const char* what, int lo, int hi) {
  const int32_t v = r.ReadI32();
  if (v < lo || v > hi) r.Fail(Format(what, " is ", v, ", outside ", lo, "..", hi));
  return v;
}

}  // namespace

Rows SpaceInvadersWave() {
  Rows g{};
  for (int r = 0; r < 4; ++r) g[r] = 0b0011111100;  // columns 2-7
  return g;
}

SpaceInvadersState SpaceInvadersStart() {
  SpaceInvadersState s;
  s.aliens = SpaceInvadersWave();
  return s;
}

std::vector<uint8_t> EncodeSpaceInvaders(const SpaceInvadersState& s) {
  StateWriter sw(kName, kStateVersion);
  ByteWriter& w = sw.payload();
  w.WriteI32(s.cannon);
  w.WriteI32(s.cooldown);
  WriteRows(w, s.player_bullets);
  WriteRows(w, s.enemy_bullets);
  WriteRows(w, s.aliens);
  w.WriteBool(s.moving_right);
  w.WriteI32(s.move_period);
  w.WriteI32(s.move_countdown);
  w.WriteI32(s.fire_countdown);
  w.WriteI32(s.ramp_level);
  w.WriteBool(s.terminal);
  return sw.Finish();
}

SpaceInvadersState DecodeSpaceInvaders(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, kName, kStateVersion);
  SpaceInvadersState s;
  s.cannon = ReadInt(r, "cannon column", 0, 9);
  s.cooldown = ReadInt(r, "fire cooldown", 0, kCooldown);
  s.player_bullets = ReadRows(r, "player bullets");
  s.enemy_bullets = ReadRows(r, "enemy bullets");
  s.aliens = ReadRows(r, "aliens");
  if (AnyRow(s.aliens) == 0) r.Fail("no aliens (a cleared wave is refilled)");
  s.moving_right = r.ReadBool();
  s.move_period = ReadInt(r, "alien move period", kLowestMovePeriod, kInitialMovePeriod);
  s.move_countdown = ReadInt(r, "alien move countdown", 0, kInitialMovePeriod);
  s.fire_countdown = ReadInt(r, "alien fire countdown", 0, kFirePeriod);
  s.ramp_level = ReadInt(r, "ramp level", 0, kInitialMovePeriod - kLowestMovePeriod);
  s.terminal = r.ReadBool();
  r.ExpectEnd();
  return s;
}

std::unique_ptr<Game> MakeSpaceInvaders() { return std::make_unique<SpaceInvaders>(); }

}  // namespace asyncrl::env::minatar
