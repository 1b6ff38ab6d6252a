// MinAtar Asterix: every rule of minatar.md section 2 on a scripted state, and the timing
// facts of section 7.
#include <gtest/gtest.h>

#include "asyncrl/env/minatar/asterix.h"
#include "asyncrl/env/minatar/game.h"
#include "asyncrl/util/error.h"
#include "env/minatar_test_util.h"

namespace asyncrl::env::minatar {
namespace {

using testing::Cells;
using testing::Picture;

struct Scripted {
  std::unique_ptr<Game> game = MakeAsterix();
  Stream rng;
  explicit Scripted(const AsterixState& s, bool ramping = true) {
    game->set_ramping(ramping);
    game->RestoreState(EncodeAsterix(s));
  }
  int Act(int a) { return game->Act(a, rng); }
  // Act, then clear the board and hold both countdowns off zero (nothing spawns or moves)
  int ActCalm(int a) {
    const int r = Act(a);
    AsterixState s = State();
    s.lanes = {};
    s.spawn_timer = 10, s.move_timer = 5;
    game->RestoreState(EncodeAsterix(s));
    return r;
  }
  AsterixState State() const { return DecodeAsterix(game->SaveState()); }
};

TEST(MinAtarAsterix, ResetDrawsNothingAndStartsThePlayerAt55) {
  Stream rng(1), twin(1);
  std::unique_ptr<Game> g = MakeAsterix();
  g->Reset(rng);
  EXPECT_EQ(rng.engine(), twin.engine());
  EXPECT_EQ(Picture(*g, 0), Cells({{5, 5}}));
  for (int k = 1; k < 4; ++k) EXPECT_EQ(Picture(*g, k), Cells({}));
}

TEST(MinAtarAsterix, ThePlayerMovesWithinRows1To8AndFireDoesNothing) {
  Scripted g(AsterixState{});
  for (int i = 0; i < 6; ++i) g.ActCalm(kUp);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{1, 5}}));
  for (int i = 0; i < 9; ++i) g.ActCalm(kDown);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{8, 5}}));
  for (int i = 0; i < 7; ++i) g.ActCalm(kLeft);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{8, 0}}));
  for (int i = 0; i < 12; ++i) g.ActCalm(kRight);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{8, 9}}));
  g.ActCalm(kFire), g.ActCalm(kNoop);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{8, 9}}));
}

TEST(MinAtarAsterix, ASpawnDrawsDirectionKindAndAFreeLane) {
  Scripted g(AsterixState{.spawn_timer = 0, .move_timer = 3});
  Stream twin = g.rng;
  const bool right = twin.Uniform() < 0.5;
  const bool gold = twin.Uniform() < 1.0 / 3.0;
  const int lane = twin.Integer(0, 7);
  g.Act(kNoop);
  EXPECT_EQ(g.rng.engine(), twin.engine());
  const AsterixState s = g.State();
  EXPECT_TRUE(s.lanes[lane].present);
  EXPECT_EQ(s.lanes[lane].col, right ? 0 : 9);
  EXPECT_EQ(s.lanes[lane].gold, gold);
  EXPECT_EQ(Picture(*g.game, gold ? 3 : 1), Cells({{lane + 1, right ? 0 : 9}}));
  EXPECT_EQ(Picture(*g.game, 2), Cells({})) << "a fresh object in its edge column has no trail";
  EXPECT_EQ(s.spawn_timer, 9) << "reloaded with the period, then ticked";
}

TEST(MinAtarAsterix, ASpawnWithNoFreeLaneSpendsBothUAndWithOneFreeLaneDrawsNoInteger) {
  AsterixState full{.spawn_timer = 0, .move_timer = 3};
  for (int k = 0; k < 8; ++k) full.lanes[k] = {.present = true, .col = 2, .right = true, .gold = false};
  full.row = 1, full.col = 7;
  Scripted g(full);
  Stream twin = g.rng;
  twin.Uniform(), twin.Uniform();
  g.Act(kNoop);
  EXPECT_EQ(g.rng.engine(), twin.engine());
  AsterixState one = full;
  one.lanes[3] = {};
  Scripted h(one);
  Stream twin2 = h.rng;
  twin2.Uniform(), twin2.Uniform();
  h.Act(kNoop);
  EXPECT_EQ(h.rng.engine(), twin2.engine());
  EXPECT_TRUE(h.State().lanes[3].present);
}

TEST(MinAtarAsterix, ContactWithGoldScoresAndRemovesItWithAnEnemyEndsTheGame) {
  AsterixState s{.row = 3, .col = 4, .spawn_timer = 10, .move_timer = 5};
  s.lanes[2] = {.present = true, .col = 5, .right = false, .gold = true};  // row 3
  Scripted g(s);
  EXPECT_EQ(g.Act(kRight), 1) << "check A, after the player's move";
  EXPECT_EQ(Picture(*g.game, 3), Cells({}));
  AsterixState e = s;
  e.lanes[2].gold = false;
  Scripted h(e);
  EXPECT_EQ(h.Act(kRight), 0);
  EXPECT_TRUE(h.game->terminal());
  EXPECT_EQ(Picture(*h.game, 1), Picture(*h.game, 0)) << "the enemy stays on the player's cell";
  const std::vector<uint8_t> end = h.game->SaveState();
  EXPECT_EQ(h.Act(kLeft), 0);
  EXPECT_EQ(h.game->SaveState(), end) << "after the end nothing changes";
}

TEST(MinAtarAsterix, ObjectsMoveTogetherOnTheMoveCountdownLeaveAtTheEdgeAndHitAfterMoving) {
  AsterixState s{.row = 2, .col = 5, .spawn_timer = 10, .move_timer = 0};
  s.lanes[1] = {.present = true, .col = 4, .right = true, .gold = true};    // row 2, onto the player
  s.lanes[4] = {.present = true, .col = 0, .right = false, .gold = false};  // row 5, leaves
  s.lanes[6] = {.present = true, .col = 6, .right = false, .gold = false};  // row 7
  Scripted g(s);
  EXPECT_EQ(g.Act(kNoop), 1);
  const AsterixState a = g.State();
  EXPECT_FALSE(a.lanes[1].present);
  EXPECT_FALSE(a.lanes[4].present);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{7, 5}}));
  EXPECT_EQ(Picture(*g.game, 2), Cells({{7, 6}})) << "the trail on the side it came from";
  EXPECT_EQ(a.move_timer, 4);
  g.Act(kNoop);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{7, 5}})) << "objects rest between moves, trails too";
  EXPECT_EQ(Picture(*g.game, 2), Cells({{7, 6}}));
}

TEST(MinAtarAsterix, SpawnAttemptsAt11And21MovesAt6And11And16) {
  Stream rng(5);
  std::unique_ptr<Game> g = MakeAsterix();
  g->Reset(rng);
  std::vector<int> spawns, moves;
  for (int t = 1; t <= 26; ++t) {
    const AsterixState before = DecodeAsterix(g->SaveState());
    g->Act(kNoop, rng);
    const AsterixState after = DecodeAsterix(g->SaveState());
    if (after.spawn_timer > before.spawn_timer) spawns.push_back(t);
    if (after.move_timer > before.move_timer) moves.push_back(t);
    if (g->terminal()) break;
  }
  EXPECT_EQ(spawns, (std::vector<int>{11, 21}));
  EXPECT_EQ(moves, (std::vector<int>{6, 11, 16, 21, 26}));
}

TEST(MinAtarAsterix, TheRampFollowsTable25AndStopsWithRampingOff) {
  struct Event {
    int step, level, spawn, move;
  };
  const std::vector<Event> table = {{102, 1, 9, 5}, {204, 2, 8, 4}, {306, 3, 7, 4}, {408, 4, 6, 3}, {510, 5, 5, 3},
                                    {612, 6, 4, 2}, {714, 7, 3, 2}, {816, 8, 2, 1}, {918, 9, 1, 1}};
  for (const bool ramping : {true, false}) {
    Scripted g(AsterixState{}, ramping);
    std::vector<Event> events;
    for (int t = 1; t <= 1200; ++t) {
      g.Act(kNoop);
      AsterixState s = g.State();
      if (!events.empty() ? s.ramp_level != events.back().level : s.ramp_level != 0) {
        events.push_back({t, s.ramp_level, s.spawn_period, s.move_period});
      }
      // keep the board empty so the player lives; the ramp does not look at it
      s.lanes = {};
      s.terminal = false;
      g.game->RestoreState(EncodeAsterix(s));
    }
    ASSERT_EQ(events.size(), ramping ? table.size() : 0u);
    for (std::size_t i = 0; i < events.size(); ++i) {
      EXPECT_EQ(events[i].step, table[i].step);
      EXPECT_EQ(events[i].level, table[i].level);
      EXPECT_EQ(events[i].spawn, table[i].spawn);
      EXPECT_EQ(events[i].move, table[i].move);
    }
  }
}

TEST(MinAtarAsterix, ANewSpawnMovesInItsOwnStepAndCanLandOnThePlayer) {
  // spawn and move in one step: the object spawned in column 0 or 9 moves one column at once
  Scripted g(AsterixState{.spawn_timer = 0, .move_timer = 0});
  Stream twin = g.rng;
  const bool right = twin.Uniform() < 0.5;
  twin.Uniform();
  const int lane = twin.Integer(0, 7);
  g.Act(kNoop);
  EXPECT_EQ(g.State().lanes[lane].col, right ? 1 : 8);
}

}  // namespace
}  // namespace asyncrl::env::minatar
