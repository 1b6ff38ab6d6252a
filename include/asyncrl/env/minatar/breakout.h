// MinAtar Breakout's state (../shared/reference/minatar.md 3.2) and its byte layout: what the
// game's SaveState writes, and how tests script a state (encode one, RestoreState it).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace asyncrl::env::minatar {

// Ball directions of table 3.1.
enum BallDir : int { kUpLeft = 0, kUpRight = 1, kDownRight = 2, kDownLeft = 3 };

struct BreakoutState {
  int paddle = 4;  // column of the paddle (row 9)
  int ball_row = 3, ball_col = 0;
  int dir = kDownRight;
  int last_row = 3, last_col = 0;     // the previous ball cell (the trail)
  std::array<uint16_t, 10> bricks{};  // row r, bit c = column c
  bool strike = false;
  bool terminal = false;
};

// Rows 1-3 full.
std::array<uint16_t, 10> BreakoutBricks();

std::vector<uint8_t> EncodeBreakout(const BreakoutState& s);
BreakoutState DecodeBreakout(std::span<const uint8_t> bytes);

}  // namespace asyncrl::env::minatar
