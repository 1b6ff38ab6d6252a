// MinAtar Asterix's state (../shared/reference/minatar.md 2.2) and its byte layout: what the
// game's SaveState writes, and how tests script a state (encode one, RestoreState it).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace asyncrl::env::minatar {

struct AsterixObject {
  bool present = false;
  int col = 0;
  bool right = false;  // moving right (spawned in column 0) or left (column 9)
  bool gold = false;   // gold (+1 on contact) or an enemy (ends the game)
};

struct AsterixState {
  int row = 5, col = 5;                     // the player, rows 1..8
  std::array<AsterixObject, 8> lanes{};     // lane k is row k + 1
  int spawn_period = 10, spawn_timer = 10;  // style R
  int move_period = 5, move_timer = 5;      // style R
  int ramp_timer = 100, ramp_level = 0;
  bool terminal = false;
};

// Fields in declaration order (i32 numbers, u8 flags); Decode throws InputError naming the
// game on bytes that are not such a state.
std::vector<uint8_t> EncodeAsterix(const AsterixState& s);
AsterixState DecodeAsterix(std::span<const uint8_t> bytes);

}  // namespace asyncrl::env::minatar
