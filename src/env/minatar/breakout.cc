// MinAtar Breakout, from ../shared/reference/minatar.md section 3: a paddle in the bottom row,
// a ball moving only diagonally and three rows of bricks; +1 a brick, a missed ball ends it.
#include "asyncrl/env/minatar/breakout.h"

#include <memory>

#include "asyncrl/env/minatar/game.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env::minatar {
namespace {

constexpr int kDCol[4] = {-1, 1, 1, -1};  // table 3.1
constexpr int kDRow[4] = {-1, -1, 1, 1};
constexpr int kHFlip[4] = {kUpRight, kUpLeft, kDownLeft, kDownRight};
constexpr int kVFlip[4] = {kDownLeft, kDownRight, kUpRight, kUpLeft};
constexpr int kReverse[4] = {kDownRight, kDownLeft, kUpLeft, kUpRight};
constexpr uint16_t kFullRow = (1u << kGrid) - 1;

bool Brick(const BreakoutState& s, int r, int c) { return (s.bricks[r] >> c) & 1u; }

class Breakout final : public Game {
 public:
  const char* name() const override { return "Breakout"; }
  int channels() const override { return 4; }
  std::vector<std::string> channel_names() const override { return {"paddle", "ball", "trail", "brick"}; }

  // 3.2: one integer in {0, 1} picks the ball's start
  void Reset(Stream& rng) override {
    s_ = BreakoutState{};
    s_.bricks = BreakoutBricks();
    if (rng.Integer(0, 1) == 0) {
      s_.ball_col = 0, s_.dir = kDownRight;
    } else {
      s_.ball_col = kGrid - 1, s_.dir = kDownLeft;
    }
    s_.last_row = s_.ball_row, s_.last_col = s_.ball_col;
  }

  int Act(int action, Stream&) override {
    if (s_.terminal) return 0;
    int reward = 0;
    // 3.3 steps 2-4
    if (action == kLeft && s_.paddle > 0) --s_.paddle;
    if (action == kRight && s_.paddle < kGrid - 1) ++s_.paddle;
    s_.last_row = s_.ball_row, s_.last_col = s_.ball_col;
    int row = s_.ball_row + kDRow[s_.dir];
    int col = s_.ball_col + kDCol[s_.dir];
    // step 5: side walls pull the column back to the ball's own
    if (col < 0 || col >= kGrid) {
      col = s_.ball_col;
      s_.dir = kHFlip[s_.dir];
    }
    // step 6: exactly one of ceiling, brick, paddle row
    bool touched = false;
    if (row < 0) {
      row = 0;
      s_.dir = kVFlip[s_.dir];
    } else if (Brick(s_, row, col)) {
      touched = true;
      if (!s_.strike) {
        reward = 1;
        s_.strike = true;
        s_.bricks[row] &= static_cast<uint16_t>(~(1u << col));
        row = s_.ball_row;
        s_.dir = kVFlip[s_.dir];
      }  // else the ball passes into the brick's cell and the brick survives
    } else if (row == kGrid - 1) {
      bool empty = true;
      for (uint16_t bits : s_.bricks) empty = empty && bits == 0;
      if (empty) s_.bricks = BreakoutBricks();
      if (s_.paddle == s_.ball_col) {
        s_.dir = kVFlip[s_.dir];
        row = s_.ball_row;
      } else if (s_.paddle == col) {
        s_.dir = kReverse[s_.dir];
        row = s_.ball_row;
      } else {
        s_.terminal = true;
      }
    }
    // steps 7-8
    if (!touched) s_.strike = false;
    s_.ball_row = row, s_.ball_col = col;
    return reward;
  }

  bool terminal() const override { return s_.terminal; }

  void Observe(std::span<float> chw) const override {
    chw[0 * 100 + 9 * kGrid + s_.paddle] = 1.0f;
    chw[1 * 100 + s_.ball_row * kGrid + s_.ball_col] = 1.0f;
    chw[2 * 100 + s_.last_row * kGrid + s_.last_col] = 1.0f;
    for (int r = 1; r <= 3; ++r) {  // bricks live only in rows 1-3
      for (int c = 0; c < kGrid; ++c) chw[3 * 100 + r * kGrid + c] = static_cast<float>((s_.bricks[r] >> c) & 1u);
    }
  }

  std::vector<uint8_t> SaveState() const override { return EncodeBreakout(s_); }
  void RestoreState(std::span<const uint8_t> bytes) override { s_ = DecodeBreakout(bytes); }

 private:
  BreakoutState s_;
};

}  // namespace

std::array<uint16_t, 10> BreakoutBricks() {
  std::array<uint16_t, 10> bricks{};
  for (int r = 1; r <= 3; ++r) bricks[r] = kFullRow;
  return bricks;
}

std::vector<uint8_t> EncodeBreakout(const BreakoutState& s) {
  ByteWriter w;
  for (int v : {s.paddle, s.ball_row, s.ball_col, s.dir, s.last_row, s.last_col}) w.WriteI32(v);
  for (uint16_t bits : s.bricks) w.WriteU32(bits);
  w.WriteBool(s.strike);
  w.WriteBool(s.terminal);
  return w.Take();
}

BreakoutState DecodeBreakout(std::span<const uint8_t> bytes) {
  ByteReader r(bytes, "MinAtar Breakout state");
  const auto in = [&](const char* what, int lo, int hi) {
    const int v = r.ReadI32();
    if (v < lo || v > hi) r.Fail(Format(what, " ", v, " outside [", lo, ", ", hi, "]"));
    return v;
  };
  BreakoutState s;
  s.paddle = in("paddle column", 0, kGrid - 1);
  s.ball_row = in("ball row", 0, kGrid - 1);
  s.ball_col = in("ball column", 0, kGrid - 1);
  s.dir = in("ball direction", 0, 3);
  s.last_row = in("previous ball row", 0, kGrid - 1);
  s.last_col = in("previous ball column", 0, kGrid - 1);
  for (int k = 0; k < kGrid; ++k) {
    const uint32_t bits = r.ReadU32();
    // bricks only ever occupy rows 1-3 (3.4)
    if (bits > ((k >= 1 && k <= 3) ? kFullRow : 0u)) r.Fail(Format("brick row ", k, " holds bits ", bits));
    s.bricks[k] = static_cast<uint16_t>(bits);
  }
  s.strike = r.ReadBool();
  s.terminal = r.ReadBool();
  r.ExpectEnd();
  return s;
}

std::unique_ptr<Game> MakeBreakout() { return std::make_unique<Breakout>(); }

}  // namespace asyncrl::env::minatar
