// Helpers for testing a MinAtar game through the Game interface alone (no env wrapper):
// reading the grid through Observe, the sticky-action rule of spec 1.4 emulated over the
// shared Stream, random-policy statistics and the spec's bit-exact protocol (section 7).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <random>
#include <utility>
#include <vector>

#include "asyncrl/env/minatar/game.h"

namespace asyncrl::env::minatar::testing {

using Cell = std::pair<int, int>;  // (row, column)
using CellList = std::vector<Cell>;

inline std::vector<float> Observation(const Game& game) {
  std::vector<float> chw(static_cast<std::size_t>(game.channels()) * 100, 0.0f);
  game.Observe(chw);
  return chw;
}

// The set cells of channel k, in row-major order; fails on a value other than 0 or 1.
inline CellList Cells(const std::vector<float>& chw, int k) {
  CellList cells;
  for (int r = 0; r < kGrid; ++r) {
    for (int c = 0; c < kGrid; ++c) {
      const float v = chw[static_cast<std::size_t>(k * 100 + r * 10 + c)];
      EXPECT_TRUE(v == 0.0f || v == 1.0f) << "channel " << k << " cell (" << r << "," << c << ") = " << v;
      if (v == 1.0f) cells.emplace_back(r, c);
    }
  }
  return cells;
}

inline CellList Cells(const Game& game, int k) { return Cells(Observation(game), k); }

// Every cell of rows [r0, r1] x columns [c0, c1], row-major.
inline CellList Block(int r0, int r1, int c0, int c1) {
  CellList cells;
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) cells.emplace_back(r, c);
  }
  return cells;
}

// Spec 1.4: one U per act from the shared stream, before the game's draws.
struct Sticky {
  double p = 0.1;
  int last = kNoop;  // survives resets
  int Apply(int requested, Stream& rng) {
    if (rng.Uniform() < p) requested = last;
    last = requested;
    return requested;
  }
};

struct EpisodeStats {
  int episodes = 0;
  double mean_return = 0, se_return = 0, mean_length = 0, se_length = 0;
};

// Random full-set policy (its own mt19937), sticky 0.1, ramping on, until `episodes` end.
// `on_observation` sees every observation (after each reset and each step); a cap of
// `max_steps` per episode stops a run that never ends (counted as failed by the caller).
template <typename OnObservation>
EpisodeStats RandomPolicy(Game& game, uint32_t env_seed, uint32_t policy_seed, int episodes, int max_steps,
                          OnObservation&& on_observation) {
  Stream rng(env_seed);
  std::mt19937 policy(policy_seed);
  Sticky sticky;
  std::vector<float> chw(static_cast<std::size_t>(game.channels()) * 100);
  double sum_r = 0, sum_r2 = 0, sum_l = 0, sum_l2 = 0;
  for (int e = 0; e < episodes; ++e) {
    game.Reset(rng);
    std::fill(chw.begin(), chw.end(), 0.0f);
    game.Observe(chw);
    on_observation(chw, game);
    int ret = 0, len = 0;
    while (!game.terminal() && len < max_steps) {
      ret += game.Act(sticky.Apply(static_cast<int>(policy() % kNumActions), rng), rng);
      ++len;
      std::fill(chw.begin(), chw.end(), 0.0f);
      game.Observe(chw);
      on_observation(chw, game);
    }
    sum_r += ret, sum_r2 += double(ret) * ret, sum_l += len, sum_l2 += double(len) * len;
  }
  EpisodeStats s;
  const double n = episodes;
  s.episodes = episodes;
  s.mean_return = sum_r / n;
  s.mean_length = sum_l / n;
  s.se_return = std::sqrt((sum_r2 / n - s.mean_return * s.mean_return) / (n - 1));
  s.se_length = std::sqrt((sum_l2 / n - s.mean_length * s.mean_length) / (n - 1));
  return s;
}

// Spec 7's optional bit-exact protocol: env stream mt19937(seed), policy mt19937(1000 + seed)
// with action = output mod 6, sticky 0.1 carried across episodes, E episodes; totals of steps,
// return and set cells per channel over every observation (after reset and after each step).
struct BitExact {
  long steps = 0, total_return = 0;
  std::vector<long> cells;
};

inline BitExact RunBitExact(Game& game, uint32_t seed, int episodes) {
  Stream rng(seed);
  std::mt19937 policy(1000 + seed);
  Sticky sticky;
  BitExact out;
  out.cells.assign(static_cast<std::size_t>(game.channels()), 0);
  std::vector<float> chw(static_cast<std::size_t>(game.channels()) * 100);
  auto count = [&] {
    std::fill(chw.begin(), chw.end(), 0.0f);
    game.Observe(chw);
    for (std::size_t i = 0; i < chw.size(); ++i) out.cells[i / 100] += chw[i] != 0.0f;
  };
  for (int e = 0; e < episodes; ++e) {
    game.Reset(rng);
    count();
    for (long guard = 0; !game.terminal() && guard < 1000000; ++guard) {
      const int a = static_cast<int>(policy() % kNumActions);
      out.total_return += game.Act(sticky.Apply(a, rng), rng);
      ++out.steps;
      count();
    }
  }
  return out;
}

// |ours - reference| within 3 combined standard errors.
inline void ExpectWithin3Se(const char* what, double ours, double se_ours, double reference, double se_reference) {
  const double combined = std::sqrt(se_ours * se_ours + se_reference * se_reference);
  EXPECT_LE(std::abs(ours - reference), 3 * combined)
      << what << ": ours " << ours << " +- " << se_ours << ", reference " << reference << " +- " << se_reference;
  std::cout << "[ stats    ] " << what << ": ours " << ours << " +- " << se_ours << ", reference " << reference
            << " +- " << se_reference << "\n";
}

}  // namespace asyncrl::env::minatar::testing
