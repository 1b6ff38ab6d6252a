// MinAtar Freeway's state (../shared/reference/minatar.md 4.2) and its byte layout: what the
// game's SaveState writes, and how tests script a state (encode one, RestoreState it).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "asyncrl/env/minatar/game.h"

namespace asyncrl::env::minatar {

struct FreewayCar {
  int col = 0;
  int speed = 1;  // s in 1..5: moves every s + 1 steps
  bool right = false;
  int timer = 1;  // style E with period s
};

struct FreewayState {
  int row = 9;                       // the chicken (column 4)
  int cooldown = 3;                  // reloaded by u and d only
  int clock = 2500;                  // the game ends once it is negative
  std::array<FreewayCar, 8> cars{};  // car k in row k + 1
  bool terminal = false;
};

std::vector<uint8_t> EncodeFreeway(const FreewayState& s);
FreewayState DecodeFreeway(std::span<const uint8_t> bytes);

// Freeway with the 2501-step clock switched off: the game never ends by itself. asyncrl
// registers this one under a time limit of 2501 steps, so the same end is reported as a
// truncation (the clock is not in the observation; minatar.md's decision for asyncrl).
std::unique_ptr<Game> MakeFreewayWithoutClock();

}  // namespace asyncrl::env::minatar
