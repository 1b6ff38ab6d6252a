// Space Invaders' state (spec section 6.2) and its byte layout, shared by the game and its
// tests (which script a state by encoding one and restoring it).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace asyncrl::env::minatar {

// A boolean 10x10 grid: row r, bit c = column c.
using Rows = std::array<uint16_t, 10>;

struct SpaceInvadersState {
  int cannon = 5;         // column of the cannon (row 9)
  int cooldown = 0;       // player fire cooldown, saturating, 0..5
  Rows player_bullets{};  // row 9 is always empty between steps
  Rows enemy_bullets{};   // row 0 is always empty between steps
  Rows aliens{};          // never empty between steps (a cleared wave is refilled)
  bool moving_right = false;
  int move_period = 12;     // 6..12
  int move_countdown = 12;  // style R
  int fire_countdown = 10;  // style R
  int ramp_level = 0;       // 0..6
  bool terminal = false;
};

// The 24-alien wave layout: rows 0-3, columns 2-7.
Rows SpaceInvadersWave();
SpaceInvadersState SpaceInvadersStart();

// Fields in declaration order, grids as ten u16 rows; Decode throws InputError naming
// the game on bytes that are not such a state (wrong game, truncated, out of range).
std::vector<uint8_t> EncodeSpaceInvaders(const SpaceInvadersState& s);
SpaceInvadersState DecodeSpaceInvaders(std::span<const uint8_t> bytes);

}  // namespace asyncrl::env::minatar
