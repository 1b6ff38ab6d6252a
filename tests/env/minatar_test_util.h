// Helpers of the MinAtar tests: envs by game name, and the per-observation invariants of
// minatar.md section 7 for all five games.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "asyncrl/env/minatar/minatar_env.h"
#include "env/env_test_util.h"

namespace asyncrl::env::testing {

// The -v0 env of `game` (a name of minatar::Games()).
inline std::unique_ptr<minatar::MinAtarEnv> MinAtar(const std::string& game, const minatar::MinAtarOptions& o = {}) {
  std::unique_ptr<Env> env = minatar::MakeMinAtar("MinAtar/" + game + "-v0", o);
  return std::unique_ptr<minatar::MinAtarEnv>(dynamic_cast<minatar::MinAtarEnv*>(env.release()));
}

inline std::vector<float> ObsOf(const Env& env) {
  return std::vector<float>(static_cast<std::size_t>(env.observation_space().Size()));
}

// Reset into a scratch observation.
inline void Restart(Env& env, std::optional<uint64_t> seed) {
  std::vector<float> obs = ObsOf(env);
  env.Reset(seed, obs);
}

inline const minatar::GameEntry* Find(const std::string& game) {
  for (const minatar::GameEntry& g : minatar::Games()) {
    if (g.name == game) return &g;
  }
  return nullptr;
}

// One observation (channels first) as a grid query.
struct Grid {
  const std::vector<float>& obs;
  bool at(int k, int r, int c) const { return obs[static_cast<std::size_t>(k * 100 + r * 10 + c)] != 0.0f; }
  int count(int k, int r0 = 0, int r1 = 9) const {
    int n = 0;
    for (int r = r0; r <= r1; ++r) {
      for (int c = 0; c < 10; ++c) n += at(k, r, c);
    }
    return n;
  }
  int row_count(int k, int r) const { return count(k, r, r); }
};

// The invariants of minatar.md section 7 that hold on every observation of `game`.
inline void ExpectInvariants(const std::string& game, const std::vector<float>& obs, bool terminal) {
  const Grid g{obs};
  for (float v : obs) ASSERT_TRUE(v == 0.0f || v == 1.0f);
  if (game == "Breakout") {
    ASSERT_EQ(g.count(0), 1);
    ASSERT_EQ(g.row_count(0, 9), 1);
    ASSERT_EQ(g.count(1), 1);
    ASSERT_EQ(g.count(2), 1);
    ASSERT_EQ(g.count(3), g.count(3, 1, 3)) << "a brick outside rows 1-3";
    ASSERT_EQ(g.row_count(1, 9), terminal ? 1 : 0) << "the ball is in row 9 exactly in the terminal state";
  } else if (game == "Freeway") {
    ASSERT_EQ(g.count(0), 1);
    int chicken_col4 = 0;
    for (int r = 0; r < 10; ++r) chicken_col4 += g.at(0, r, 4);
    ASSERT_EQ(chicken_col4, 1);
    ASSERT_EQ(g.row_count(0, 0), 0) << "row 0 never holds the chicken";
    ASSERT_EQ(g.count(1), 8);
    ASSERT_EQ(g.row_count(1, 0) + g.row_count(1, 9), 0);
    for (int r = 1; r <= 8; ++r) {
      ASSERT_EQ(g.row_count(1, r), 1) << "row " << r;
      int trails = 0;
      for (int k = 2; k <= 6; ++k) trails += g.row_count(k, r);
      ASSERT_EQ(trails, 1) << "row " << r;
    }
  } else if (game == "Asterix") {
    ASSERT_EQ(g.count(0), 1);
    ASSERT_EQ(g.count(0, 1, 8), 1);
    for (int k = 0; k < 4; ++k) ASSERT_EQ(g.row_count(k, 0) + g.row_count(k, 9), 0) << "channel " << k;
    for (int r = 1; r <= 8; ++r) ASSERT_LE(g.row_count(1, r) + g.row_count(3, r), 1) << "row " << r;
  } else if (game == "Seaquest") {
    ASSERT_EQ(g.count(0), 1);
    ASSERT_EQ(g.count(1), 1);
    ASSERT_EQ(g.count(0, 0, 8), 1);
    for (int r = 0; r <= 8; ++r) {
      for (int c = 0; c < 10; ++c) {
        if (!g.at(0, r, c)) continue;
        ASSERT_TRUE((c > 0 && g.at(1, r, c - 1)) || (c < 9 && g.at(1, r, c + 1))) << "front and back side by side";
      }
    }
    const int oxygen = g.count(7);
    ASSERT_EQ(g.row_count(7, 9), oxygen);
    for (int c = 0; c < oxygen; ++c) ASSERT_TRUE(g.at(7, 9, c)) << "the oxygen gauge is a prefix of row 9";
    const int divers = g.count(8);
    ASSERT_EQ(g.row_count(8, 9), divers);
    ASSERT_LE(divers, 6);
    for (int c = 9 - divers; c <= 8 && divers > 0; ++c) ASSERT_TRUE(g.at(8, 9, c)) << "the diver gauge ends at 8";
    for (int k : {5, 6, 9}) ASSERT_EQ(g.row_count(k, 0) + g.row_count(k, 9), 0) << "channel " << k;
  } else if (game == "SpaceInvaders") {
    ASSERT_EQ(g.count(0), 1);
    ASSERT_EQ(g.row_count(0, 9), 1);
    const int left = g.count(2), right = g.count(3);
    ASSERT_TRUE((left == 0) != (right == 0)) << "exactly one of alien_left and alien_right is empty";
    for (int r = 0; r < 10; ++r) {
      for (int c = 0; c < 10; ++c) ASSERT_EQ(g.at(1, r, c), g.at(2, r, c) || g.at(3, r, c));
    }
  } else {
    FAIL() << "no invariants for " << game;
  }
}

}  // namespace asyncrl::env::testing

namespace asyncrl::env::testing {

// The observation of `game` as one picture per channel: ten rows of '.' and '#'.
inline std::vector<std::string> Picture(const minatar::Game& game, int channel) {
  std::vector<float> chw(static_cast<std::size_t>(game.channels() * 100), 0.0f);
  game.Observe(chw);
  std::vector<std::string> rows(10, std::string(10, '.'));
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      if (chw[static_cast<std::size_t>(channel * 100 + r * 10 + c)] != 0.0f) rows[r][c] = '#';
    }
  }
  return rows;
}

// A picture with '#' at the given cells.
inline std::vector<std::string> Cells(std::initializer_list<std::pair<int, int>> cells) {
  std::vector<std::string> rows(10, std::string(10, '.'));
  for (const auto& [r, c] : cells) rows[r][c] = '#';
  return rows;
}

}  // namespace asyncrl::env::testing
