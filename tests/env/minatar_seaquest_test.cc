// MinAtar Seaquest through the Game interface: one scripted test per rule of spec section 5
// (a state restored from bytes, an action sequence, the grid read through Observe), the
// deterministic facts and invariants of section 7, random-policy statistics against the
// 10,000-episode reference, and the bit-exact protocol of section 7.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../../src/env/minatar/seaquest_internal.h"
#include "asyncrl/env/minatar/game.h"
#include "asyncrl/util/error.h"
#include "minatar_game_test_util.h"

namespace asyncrl::env::minatar {
namespace {

using testing::CellList;
using testing::Cells;

enum Channel {
  kFront = 0,
  kBack = 1,
  kTorpedo = 2,
  kTrail = 3,
  kEnemyBullet = 4,
  kFish = 5,
  kSub = 6,
  kOxygen = 7,
  kDiverGauge = 8,
  kDiver = 9
};

// An object at (row, column); torpedoes and bullets keep both countdowns 0, fish and divers
// the fire countdown.
SeaquestObject At(int row, int col, bool right, int move_countdown = 0, int fire_countdown = 0) {
  return SeaquestObject{col, row, right, move_countdown, fire_countdown};
}

CellList Row9(int c0, int c1) {
  CellList cells;
  for (int c = c0; c <= c1; ++c) cells.emplace_back(9, c);
  return cells;
}

// The player submerged at (4, 5) facing left, nothing spawning for a while.
SeaquestState Quiet() {
  SeaquestState s = SeaquestStart();
  s.y = 4;
  s.at_surface = false;
  s.oxygen = 100;
  s.spawn_countdown = 10;
  s.diver_countdown = 10;
  return s;
}

class MinAtarSeaquestRules : public ::testing::Test {
 protected:
  void Load(const SeaquestState& s) { game_->RestoreState(EncodeSeaquest(s)); }
  SeaquestState Peek() const { return DecodeSeaquest(game_->SaveState()); }
  int Act(int a) { return game_->Act(a, rng_); }
  CellList Ch(int k) const { return Cells(*game_, k); }

  std::unique_ptr<Game> game_ = MakeSeaquest();
  Stream rng_{1};
};

TEST_F(MinAtarSeaquestRules, StartStateAndChannels) {
  EXPECT_STREQ(game_->name(), "Seaquest");
  ASSERT_EQ(game_->channels(), 10);
  EXPECT_EQ(game_->channel_names(),
            (std::vector<std::string>{"sub_front", "sub_back", "friendly_bullet", "trail", "enemy_bullet", "enemy_fish",
                                      "enemy_sub", "oxygen_guage", "diver_guage", "diver"}));
  Stream before = rng_;
  game_->Reset(rng_);
  EXPECT_EQ(before.engine(), rng_.engine()) << "reset draws nothing";
  EXPECT_EQ(Ch(kFront), (CellList{{0, 5}}));
  EXPECT_EQ(Ch(kBack), (CellList{{0, 6}}));
  EXPECT_EQ(Ch(kOxygen), Row9(0, 9));
  for (int k : {kTorpedo, kTrail, kEnemyBullet, kFish, kSub, kDiverGauge, kDiver}) EXPECT_TRUE(Ch(k).empty()) << k;
  const SeaquestState s = Peek();
  EXPECT_EQ(s.spawn_period, 20);
  EXPECT_EQ(s.spawn_countdown, 20);
  EXPECT_EQ(s.diver_countdown, 30);
  EXPECT_EQ(s.move_period, 5);
  EXPECT_TRUE(s.at_surface);
}

// 5.3.1
TEST_F(MinAtarSeaquestRules, ActAfterTerminalChangesNothing) {
  SeaquestState s = Quiet();
  s.terminal = true;
  s.fish = {At(4, 6, false, 0)};
  s.spawn_countdown = 0;
  Load(s);
  const std::vector<uint8_t> before = game_->SaveState();
  Stream rng_before = rng_;
  EXPECT_EQ(Act(kFire), 0);
  EXPECT_EQ(game_->SaveState(), before);
  EXPECT_EQ(rng_before.engine(), rng_.engine());
}

// 5.3.2: U1 direction, U2 kind, row in [1, 8]; countdowns of the new enemy; reload.
TEST_F(MinAtarSeaquestRules, AnEnemySpawnDrawsDirectionKindAndRow) {
  bool seen[2][2] = {};  // [sub][right]
  for (uint32_t seed = 1; seed <= 40; ++seed) {
    rng_.Seed(seed);
    SeaquestState s = Quiet();
    s.y = 0, s.at_surface = true;
    s.spawn_countdown = 0;
    s.spawn_period = 17;
    Load(s);
    Stream predict = rng_;
    const bool right = predict.Uniform() < 0.5;
    const bool sub = predict.Uniform() < 1.0 / 3.0;
    const int row = predict.Integer(1, 8);
    Act(kNoop);
    EXPECT_EQ(predict.engine(), rng_.engine()) << seed;
    seen[sub][right] = true;
    const CellList expected{{row, right ? 0 : 9}};
    EXPECT_EQ(Ch(sub ? kSub : kFish), expected) << seed;
    EXPECT_TRUE(Ch(sub ? kFish : kSub).empty()) << seed;
    EXPECT_TRUE(Ch(kTrail).empty()) << "the cell behind a new enemy is off the grid";
    const SeaquestState after = Peek();
    EXPECT_EQ(after.spawn_countdown, 17 - 1);
    const SeaquestObject& e = sub ? after.subs.at(0) : after.fish.at(0);
    EXPECT_EQ(e.move_countdown, 5 - 1) << "created holding the move period, ticked in its phase";
    if (sub) {
      EXPECT_EQ(e.fire_countdown, 10 - 1);
    }
  }
  EXPECT_TRUE(seen[0][0] && seen[0][1] && seen[1][0] && seen[1][1]);
}

TEST_F(MinAtarSeaquestRules, ASpawnIsDroppedOnlyAgainstAnOppositeEnemyInItsRow) {
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    rng_.Seed(seed);
    Stream predict = rng_;
    const bool right = predict.Uniform() < 0.5;
    predict.Uniform();
    const int row = predict.Integer(1, 8);
    SeaquestState s = Quiet();
    s.y = 0, s.at_surface = true;
    s.spawn_countdown = 0;
    // an opposite-moving sub in the row: dropped, draws still made
    s.subs = {At(row, 4, !right, 3, 5)};
    s.divers = {At(row, 5, right)};
    Load(s);
    Act(kNoop);
    EXPECT_EQ(predict.engine(), rng_.engine());
    EXPECT_EQ(Ch(kSub), (CellList{{row, 4}})) << seed;
    EXPECT_TRUE(Ch(kFish).empty()) << seed;
    // a same-direction fish there, and an opposite one in another row: appended
    rng_.Seed(seed);
    s.subs.clear();
    s.fish = {At(row, 4, right, 3), At(row % 8 + 1, 4, !right, 3)};
    Load(s);
    Act(kNoop);
    EXPECT_EQ(Peek().fish.size() + Peek().subs.size(), 3u) << seed;
  }
}

// 5.3.3
TEST_F(MinAtarSeaquestRules, ADiverSpawnDrawsDirectionAndRowAfterTheEnemyDraws) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    rng_.Seed(seed);
    SeaquestState s = Quiet();
    s.y = 0, s.at_surface = true;
    s.spawn_countdown = 0;
    s.diver_countdown = 0;
    Load(s);
    Stream predict = rng_;
    predict.Uniform(), predict.Uniform(), predict.Integer(1, 8);
    const bool right = predict.Uniform() < 0.5;
    const int row = predict.Integer(1, 8);
    Act(kNoop);
    EXPECT_EQ(predict.engine(), rng_.engine());
    EXPECT_EQ(Ch(kDiver), (CellList{{row, right ? 0 : 9}})) << seed;
    const SeaquestState after = Peek();
    EXPECT_EQ(after.diver_countdown, 30 - 1);
    EXPECT_EQ(after.divers.at(0).move_countdown, 5 - 1);
  }
}

// 5.5: an enemy spawned at step t moves at t + 5, then every 6 steps; a sub fires at t + 10,
// then every 11 steps.
TEST_F(MinAtarSeaquestRules, ASpawnedSubMovesAndFiresOnTheSpecsSchedule) {
  for (uint32_t seed = 1;; ++seed) {
    ASSERT_LT(seed, 100u) << "no seed spawned a sub";
    rng_.Seed(seed);
    SeaquestState s = Quiet();
    s.y = 0, s.at_surface = true, s.spawn_countdown = 0, s.diver_countdown = 30;
    Load(s);
    Act(kNoop);  // step 1: the spawn
    if (Peek().subs.empty()) continue;
    std::vector<int> moves, shots;
    int column = Peek().subs[0].x;
    for (int t = 2; t <= 23; ++t) {
      Act(kNoop);
      const SeaquestObject sub = Peek().subs.at(0);
      if (sub.x != column) moves.push_back(t);
      if (sub.fire_countdown == 10) shots.push_back(t);
      column = sub.x;
    }
    EXPECT_EQ(moves, (std::vector<int>{6, 12, 18})) << seed;
    EXPECT_EQ(shots, (std::vector<int>{11, 22})) << seed;
    return;
  }
}

// 5.3.4
TEST_F(MinAtarSeaquestRules, MovesStayInBoundsAndLeftRightSetTheFacing) {
  SeaquestState s = Quiet();
  Load(s);
  EXPECT_EQ(Ch(kBack), (CellList{{4, 6}}));
  Act(kRight);
  EXPECT_EQ(Ch(kFront), (CellList{{4, 6}}));
  EXPECT_EQ(Ch(kBack), (CellList{{4, 5}}));
  Act(kUp);
  EXPECT_EQ(Ch(kFront), (CellList{{3, 6}}));
  Act(kDown);
  Act(kDown);
  EXPECT_EQ(Ch(kFront), (CellList{{5, 6}}));
  Act(kLeft);
  EXPECT_EQ(Ch(kFront), (CellList{{5, 5}}));
  EXPECT_EQ(Ch(kBack), (CellList{{5, 6}}));
  s.x = 0, s.y = 8, s.facing_right = false;
  Load(s);
  Act(kDown);
  Act(kLeft);
  EXPECT_EQ(Ch(kFront), (CellList{{8, 0}}));
  EXPECT_EQ(Ch(kBack), (CellList{{8, 1}}));
  s.x = 9, s.y = 0, s.facing_right = true, s.at_surface = true;
  Load(s);
  Act(kUp);
  Act(kRight);  // blocked at both limits
  EXPECT_EQ(Ch(kFront), (CellList{{0, 9}}));
  EXPECT_EQ(Ch(kBack), (CellList{{0, 8}}));
  Act(kNoop);
  EXPECT_EQ(Ch(kFront), (CellList{{0, 9}}));
}

TEST_F(MinAtarSeaquestRules, FireLaunchesATorpedoThatMovesAtOnceAndStartsTheCooldown) {
  SeaquestState s = Quiet();
  s.facing_right = true;
  s.x = 5;
  Load(s);
  Act(kFire);
  EXPECT_EQ(Ch(kFront), (CellList{{4, 5}})) << "the player does not move";
  EXPECT_EQ(Ch(kTorpedo), (CellList{{4, 6}}));
  EXPECT_EQ(Peek().fire_cooldown, 4);
  for (int i = 0; i < 3; ++i) Act(kFire);  // cooldown: nothing fired, no move
  EXPECT_EQ(Ch(kTorpedo), (CellList{{4, 9}}));
  EXPECT_EQ(Ch(kFront), (CellList{{4, 5}}));
  Act(kFire);  // still cooling down; the torpedo leaves the grid
  EXPECT_TRUE(Ch(kTorpedo).empty());
  Act(kFire);  // step 6 = 1 + 5: fires again
  EXPECT_EQ(Ch(kTorpedo), (CellList{{4, 6}}));
  s.facing_right = false;
  Load(s);
  Act(kFire);
  EXPECT_EQ(Ch(kTorpedo), (CellList{{4, 4}}));
}

// 5.3.5
TEST_F(MinAtarSeaquestRules, ATorpedoTakesTheOldestFishBeforeAnySub) {
  SeaquestState s = Quiet();
  s.y = 7;
  s.torpedoes = {At(4, 2, true)};
  s.fish = {At(4, 3, false, 3), At(4, 3, false, 4)};
  s.subs = {At(4, 3, false, 3, 5)};
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_TRUE(Ch(kTorpedo).empty());
  const SeaquestState after = Peek();
  ASSERT_EQ(after.fish.size(), 1u);
  EXPECT_EQ(after.fish[0].move_countdown, 4 - 1) << "the older fish went";
  EXPECT_EQ(Ch(kFish), (CellList{{4, 3}}));
  EXPECT_EQ(Ch(kSub), (CellList{{4, 3}}));
  s.fish.clear();
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_TRUE(Ch(kSub).empty());
  EXPECT_TRUE(Ch(kTorpedo).empty());
}

TEST_F(MinAtarSeaquestRules, ATorpedoHitsTheEnemyAheadInTheFiringStep) {
  SeaquestState s = Quiet();
  s.facing_right = true;
  s.fish = {At(4, 6, false, 3)};
  Load(s);
  EXPECT_EQ(Act(kFire), 1);
  EXPECT_TRUE(Ch(kFish).empty());
  EXPECT_TRUE(Ch(kTorpedo).empty());
}

TEST_F(MinAtarSeaquestRules, TorpedoesLeaveTheGridAndPassThroughDiversAndBullets) {
  SeaquestState s = Quiet();
  s.y = 8;
  s.torpedoes = {At(2, 9, true), At(3, 2, true), At(0, 0, false)};
  s.divers = {At(3, 3, true, 3)};
  s.enemy_bullets = {At(3, 4, false)};
  Load(s);
  EXPECT_EQ(Act(kNoop), 0);
  EXPECT_EQ(Ch(kTorpedo), (CellList{{3, 3}}));
  EXPECT_EQ(Ch(kDiver), (CellList{{3, 3}}));
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{3, 3}}));
}

// 5.3.6
TEST_F(MinAtarSeaquestRules, DiversAreCollectedInThePlayersCellBelowSix) {
  SeaquestState s = Quiet();
  s.divers = {At(4, 6, true, 3)};
  Load(s);
  Act(kRight);  // onto the diver
  EXPECT_TRUE(Ch(kDiver).empty());
  EXPECT_EQ(Ch(kDiverGauge), (CellList{{9, 8}}));
  s.divers = {At(4, 6, false, 0)};  // moves onto the player
  s.carried = 2;
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(Ch(kDiver).empty());
  EXPECT_EQ(Ch(kDiverGauge), Row9(6, 8));
  s.carried = 6;  // full: it passes under the player
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kDiver), (CellList{{4, 5}}));
  EXPECT_EQ(Ch(kDiverGauge), Row9(3, 8));
  EXPECT_EQ(Ch(kTrail), (CellList{{4, 6}}));
}

TEST_F(MinAtarSeaquestRules, DiversMoveEverySixStepsAndLeaveTheGrid) {
  SeaquestState s = Quiet();
  s.y = 8;
  s.divers = {At(2, 3, true, 2), At(3, 0, false, 0)};
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kDiver), (CellList{{2, 3}}));
  EXPECT_EQ(Ch(kTrail), (CellList{{2, 2}}));
  EXPECT_EQ(Peek().divers.at(0).move_countdown, 1);
  std::vector<int> moves;
  for (int t = 2; t <= 16; ++t) {
    Act(kNoop);
    if (Ch(kDiver) != CellList{{2, 3}} && moves.empty()) moves.push_back(t);
    if (Ch(kDiver) == CellList{{2, 5}}) {
      moves.push_back(t);
      break;
    }
  }
  EXPECT_EQ(moves, (std::vector<int>{3, 9}));
}

// 5.3.7
TEST_F(MinAtarSeaquestRules, ASubInOrMovingIntoThePlayersCellEndsTheGame) {
  SeaquestState s = Quiet();
  s.subs = {At(4, 4, true, 3, 5)};
  Load(s);
  Act(kLeft);  // into the sub
  EXPECT_TRUE(game_->terminal());
  s.subs = {At(4, 6, false, 0, 5)};
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(Ch(kSub), (CellList{{4, 5}}));
  s.subs = {At(4, 7, false, 0, 5)};
  Load(s);
  Act(kNoop);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kSub), (CellList{{4, 6}}));
  EXPECT_EQ(Ch(kTrail), (CellList{{4, 7}}));
}

TEST_F(MinAtarSeaquestRules, SubsMoveWithTheCurrentPeriodAndLeaveTheGrid) {
  SeaquestState s = Quiet();
  s.move_period = 3;
  s.subs = {At(2, 4, true, 0, 5), At(3, 9, true, 0, 5), At(6, 1, false, 2, 5)};
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kSub), (CellList{{2, 5}, {6, 1}}));
  const SeaquestState after = Peek();
  ASSERT_EQ(after.subs.size(), 2u);
  EXPECT_EQ(after.subs[0].move_countdown, 3);
  EXPECT_EQ(after.subs[1].move_countdown, 1);
  EXPECT_EQ(after.subs[0].fire_countdown, 4);
}

TEST_F(MinAtarSeaquestRules, ASubMovingOntoATorpedoDiesAndStillFires) {
  SeaquestState s = Quiet();
  s.y = 8;
  s.torpedoes = {At(4, 3, true)};  // moves to (4, 4) first
  s.subs = {At(4, 5, false, 0, 0)};
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_TRUE(Ch(kSub).empty());
  EXPECT_TRUE(Ch(kTorpedo).empty());
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{4, 3}})) << "fired at (4,4) where it died, then moved";
}

TEST_F(MinAtarSeaquestRules, ASubFiresEvery11StepsAndItsBulletMovesAtOnce) {
  SeaquestState s = Quiet();
  s.y = 8;
  s.subs = {At(4, 5, false, 3, 0)};
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{4, 4}}));
  EXPECT_EQ(Peek().subs.at(0).fire_countdown, 10);
  s.subs = {At(4, 9, true, 0, 0)};  // leaves the grid: its off-grid bullet vanishes
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(Ch(kSub).empty());
  EXPECT_TRUE(Ch(kEnemyBullet).empty());
}

// 5.3.8
TEST_F(MinAtarSeaquestRules, EnemyBulletsKillInThePlayersCellBeforeOrAfterMoving) {
  SeaquestState s = Quiet();
  s.subs = {At(4, 7, false, 3, 0)};  // fires into the player in the firing step
  s.x = 6;
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  s = Quiet();
  s.enemy_bullets = {At(4, 4, true)};
  Load(s);
  Act(kLeft);  // onto the bullet
  EXPECT_TRUE(game_->terminal());
  s.enemy_bullets = {At(4, 2, true), At(3, 0, false), At(5, 9, true)};
  Load(s);
  Act(kNoop);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{4, 3}}));
}

// 5.3.9
TEST_F(MinAtarSeaquestRules, FishMoveKillAndDieLikeSubsWithoutFiring) {
  SeaquestState s = Quiet();
  s.fish = {At(4, 6, false, 0)};
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  s.fish = {At(4, 4, true, 2)};
  Load(s);
  Act(kLeft);
  EXPECT_TRUE(game_->terminal());
  s = Quiet();
  s.y = 8;
  s.torpedoes = {At(4, 3, true)};
  s.fish = {At(4, 5, false, 0), At(2, 0, false, 0), At(1, 2, true, 1)};
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kFish), (CellList{{1, 2}}));
  EXPECT_EQ(Ch(kTrail), (CellList{{1, 1}}));
  EXPECT_TRUE(Ch(kEnemyBullet).empty());
  EXPECT_EQ(Peek().fish.at(0).move_countdown, 0);
}

// 5.3.10
TEST_F(MinAtarSeaquestRules, SpawnCountdownsAndCooldownDropWhilePositive) {
  SeaquestState s = Quiet();
  s.spawn_countdown = 3, s.diver_countdown = 7, s.fire_cooldown = 2;
  Load(s);
  Act(kNoop);
  const SeaquestState after = Peek();
  EXPECT_EQ(after.spawn_countdown, 2);
  EXPECT_EQ(after.diver_countdown, 6);
  EXPECT_EQ(after.fire_cooldown, 1);
}

// 5.3.11 (a), (b) and the oxygen gauge
TEST_F(MinAtarSeaquestRules, OxygenDropsOnlySubmergedAndTheGaugeShowsItsTwentieths) {
  SeaquestState s = Quiet();
  s.oxygen = 200;
  Load(s);
  EXPECT_EQ(Ch(kOxygen), Row9(0, 9));
  Act(kNoop);
  EXPECT_EQ(Ch(kOxygen), Row9(0, 8)) << "199 shows 9";
  s.oxygen = 40;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kOxygen), Row9(0, 0));
  s.oxygen = 20;
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(Ch(kOxygen).empty());
  s.y = 0, s.at_surface = true, s.oxygen = 120;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Peek().oxygen, 120);
}

TEST_F(MinAtarSeaquestRules, OxygenAtZeroEndsTheNextStepWhateverThePlayerDoes) {
  SeaquestState s = Quiet();
  s.oxygen = 1;
  Load(s);
  Act(kNoop);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Peek().oxygen, 0);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  EXPECT_TRUE(Ch(kOxygen).empty());
  // surfacing with divers on that step still runs the event, but the game ends
  s.y = 1, s.oxygen = 0, s.carried = 2;
  Load(s);
  Act(kUp);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(Peek().oxygen, 200);
  EXPECT_EQ(Ch(kDiverGauge), (CellList{{9, 8}}));
}

// 5.3.11 (c)
TEST_F(MinAtarSeaquestRules, SurfacingWithoutDiversEndsTheGame) {
  SeaquestState s = Quiet();
  s.y = 1;
  Load(s);
  Act(kUp);
  EXPECT_TRUE(game_->terminal());
}

TEST_F(MinAtarSeaquestRules, SurfacingWithDiversRefillsOxygenAndCostsOneDiver) {
  SeaquestState s = Quiet();
  s.y = 1, s.carried = 3, s.oxygen = 57;
  Load(s);
  EXPECT_EQ(Act(kUp), 0);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kOxygen), Row9(0, 9));
  EXPECT_EQ(Ch(kDiverGauge), Row9(7, 8));
  Act(kNoop);  // at the surface already: nothing happens
  EXPECT_EQ(Ch(kDiverGauge), Row9(7, 8));
  EXPECT_EQ(Peek().ramp_level, 1);
}

TEST_F(MinAtarSeaquestRules, AFullLoadPaysTheOxygenGaugeAndLeavesMinusOne) {
  SeaquestState s = Quiet();
  s.y = 1, s.carried = 6, s.oxygen = 150;
  Load(s);
  EXPECT_EQ(Ch(kDiverGauge), Row9(3, 8));
  EXPECT_EQ(Act(kUp), 7);
  EXPECT_FALSE(game_->terminal());
  EXPECT_TRUE(Ch(kDiverGauge).empty());
  EXPECT_EQ(Peek().carried, -1);
  // -1: surfacing with nothing collected is not fatal and leaves -2
  Act(kDown);
  Act(kUp);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Peek().carried, -2);
  // one collection from -1 gives 0, and then surfacing is fatal
  s.carried = -1;
  s.divers = {At(1, 6, false, 0)};
  s.y = 1;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Peek().carried, 0);
  EXPECT_TRUE(Ch(kDiverGauge).empty());
  Act(kUp);
  EXPECT_TRUE(game_->terminal());
}

// 5.4: the ramp schedule, one surfacing at a time
TEST_F(MinAtarSeaquestRules, TheRampFollowsTheSpecsSchedule) {
  struct Row {
    int level, spawn, move;
  };
  const std::vector<Row> table = {{1, 19, 5}, {2, 18, 4}, {3, 17, 4}, {4, 16, 3}, {5, 15, 3}, {6, 14, 2}, {7, 13, 2}};
  SeaquestState s = Quiet();
  for (int surfacing = 1; surfacing <= 22; ++surfacing) {
    s.y = 1, s.at_surface = false, s.carried = 3, s.spawn_countdown = 10;
    Load(s);
    Act(kUp);
    ASSERT_FALSE(game_->terminal());
    s = Peek();
    if (surfacing <= static_cast<int>(table.size())) {
      const Row& r = table[static_cast<std::size_t>(surfacing - 1)];
      EXPECT_EQ(s.ramp_level, r.level) << surfacing;
      EXPECT_EQ(s.spawn_period, r.spawn) << surfacing;
      EXPECT_EQ(s.move_period, r.move) << surfacing;
    } else {
      EXPECT_EQ(s.ramp_level, std::min(surfacing, 19)) << surfacing;
      EXPECT_EQ(s.spawn_period, std::max(20 - surfacing, 1)) << surfacing;
      EXPECT_EQ(s.move_period, 2) << surfacing;
    }
  }
  game_->set_ramping(false);
  s = Quiet();
  s.y = 1, s.carried = 3;
  Load(s);
  Act(kUp);
  EXPECT_EQ(Peek().ramp_level, 0);
  EXPECT_EQ(Peek().spawn_period, 20);
  EXPECT_EQ(Peek().move_period, 5);
}

TEST_F(MinAtarSeaquestRules, TrailsAreBehindFishSubsAndDiversWhenOnTheGrid) {
  SeaquestState s = Quiet();
  s.y = 8;
  s.fish = {At(2, 3, true, 3), At(3, 0, true, 3)};
  s.subs = {At(5, 0, false, 3, 5)};
  s.divers = {At(6, 9, false, 3)};
  Load(s);
  EXPECT_EQ(Ch(kTrail), (CellList{{2, 2}, {5, 1}}));
  EXPECT_EQ(Ch(kFish), (CellList{{2, 3}, {3, 0}}));
  EXPECT_EQ(Ch(kSub), (CellList{{5, 0}}));
  EXPECT_EQ(Ch(kDiver), (CellList{{6, 9}}));
}

// Section 7: deterministic facts (sticky p = 0).
TEST(MinAtarSeaquestFacts, AlwaysNoopNeverEnds) {
  std::unique_ptr<Game> g = MakeSeaquest();
  Stream rng(11);
  g->Reset(rng);
  for (int t = 1; t <= 20000; ++t) {
    ASSERT_EQ(g->Act(kNoop, rng), 0);
    ASSERT_FALSE(g->terminal()) << t;
  }
}

TEST(MinAtarSeaquestFacts, FirstEnemyAtStep21AndFirstDiverAtStep31) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    std::unique_ptr<Game> g = MakeSeaquest();
    Stream rng(seed);
    g->Reset(rng);
    for (int t = 1; t <= 31; ++t) {
      Stream before = rng;
      g->Act(kNoop, rng);
      const auto enemies = Cells(*g, kFish).size() + Cells(*g, kSub).size();
      EXPECT_EQ(enemies, t >= 21 ? 1u : 0u) << seed << " step " << t;
      EXPECT_EQ(Cells(*g, kDiver).size(), t >= 31 ? 1u : 0u) << seed << " step " << t;
      EXPECT_EQ(before.engine() == rng.engine(), t != 21 && t != 31) << "draws only at 21 and 31, step " << t;
    }
  }
}

TEST(MinAtarSeaquestFacts, OxygenRunsOutOnThe201stSubmergedStep) {
  // dive once, then stay in row 1 and sweep left/right; seeds where an enemy gets the player
  // first are skipped (the death must then come from oxygen, on step 201 exactly)
  int checked = 0;
  for (uint32_t seed = 1; seed <= 60 && checked < 3; ++seed) {
    std::unique_ptr<Game> g = MakeSeaquest();
    Stream rng(seed);
    g->Reset(rng);
    int t = 0;
    bool early = false;
    while (!g->terminal()) {
      ++t;
      g->Act(t == 1 ? kDown : kNoop, rng);
      if (g->terminal() && t < 201) early = true;
      if (t == 200) {
        EXPECT_TRUE(Cells(*g, kOxygen).empty());
      }
    }
    if (early) continue;
    EXPECT_EQ(t, 201) << seed;
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(MinAtarSeaquestFacts, FullLoadWithOxygen150Pays7) {
  std::unique_ptr<Game> g = MakeSeaquest();
  SeaquestState s = SeaquestStart();
  s.y = 1, s.at_surface = false, s.carried = 6, s.oxygen = 150;
  g->RestoreState(EncodeSeaquest(s));
  Stream rng(1);
  EXPECT_EQ(g->Act(kUp, rng), 7);
  EXPECT_EQ(DecodeSeaquest(g->SaveState()).carried, -1);
}

// Section 7's per-observation invariants.
void CheckInvariants(const std::vector<float>& chw, const Game& game) {
  const CellList front = Cells(chw, kFront), back = Cells(chw, kBack);
  ASSERT_EQ(front.size(), 1u);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(front[0].first, back[0].first);
  EXPECT_EQ(std::abs(front[0].second - back[0].second), 1);
  EXPECT_LE(front[0].first, 8);
  const SeaquestState s = DecodeSeaquest(game.SaveState());
  const int g = std::max(0, s.oxygen) / 20;
  EXPECT_EQ(Cells(chw, kOxygen), Row9(0, g - 1));
  EXPECT_LE(s.carried, 6);
  EXPECT_EQ(Cells(chw, kDiverGauge), Row9(9 - std::max(0, s.carried), 8));
  for (int k : {kFish, kSub, kDiver, kEnemyBullet, kTrail}) {
    for (auto [r, c] : Cells(chw, k)) {
      EXPECT_GE(r, 1) << k;
      EXPECT_LE(r, 8) << k;
    }
  }
  for (auto [r, c] : Cells(chw, kTorpedo)) EXPECT_LE(r, 8);
}

TEST(MinAtarSeaquestFacts, InvariantsHoldOnEveryObservationOfRandomEpisodes) {
  std::unique_ptr<Game> g = MakeSeaquest();
  long observations = 0;
  testing::RandomPolicy(*g, 42, 43, 300, 100000, [&](const std::vector<float>& chw, const Game& game) {
    CheckInvariants(chw, game);
    ++observations;
  });
  EXPECT_GT(observations, 300 * 10);
}

// Act allocates nothing while every list stays within its reserved capacity: check the
// largest lists random play reaches, from reset and from the fully ramped state (an enemy
// spawn attempt every step, enemies moving every 3 steps).
TEST(MinAtarSeaquestFacts, ListsStayWithinTheReservedCapacity) {
  std::unique_ptr<Game> g = MakeSeaquest();
  std::size_t largest = 0;
  auto track = [&](const std::vector<float>&, const Game& game) {
    const SeaquestState s = DecodeSeaquest(game.SaveState());
    for (const auto* list : {&s.torpedoes, &s.enemy_bullets, &s.fish, &s.subs, &s.divers}) {
      largest = std::max(largest, list->size());
    }
  };
  testing::RandomPolicy(*g, 5, 6, 200, 100000, track);
  // fully ramped, the player parked at the surface (safe) firing now and then
  SeaquestState ramped = SeaquestStart();
  ramped.spawn_period = 1, ramped.spawn_countdown = 0, ramped.move_period = 2, ramped.ramp_level = 19;
  g->RestoreState(EncodeSeaquest(ramped));
  Stream rng(8);
  std::vector<float> chw(1000);
  for (int t = 0; t < 5000 && !g->terminal(); ++t) {
    g->Act(t % 7 == 0 ? kFire : kNoop, rng);
    track(chw, *g);
  }
  EXPECT_FALSE(g->terminal());
  std::cout << "[ lists    ] largest Seaquest list: " << largest << " of " << kSeaquestListCapacity << "\n";
  EXPECT_GE(largest, 8u) << "the ramped run should crowd the lists";
  EXPECT_LE(largest, static_cast<std::size_t>(kSeaquestListCapacity) / 2);
}

TEST(MinAtarSeaquestFacts, RandomPolicyMatchesThe10000EpisodeReference) {
  std::unique_ptr<Game> g = MakeSeaquest();
  const testing::EpisodeStats s =
      testing::RandomPolicy(*g, 12345, 777, 10000, 1000000, [](const std::vector<float>&, const Game&) {});
  testing::ExpectWithin3Se("Seaquest return", s.mean_return, s.se_return, 0.103, 0.004);
  testing::ExpectWithin3Se("Seaquest length", s.mean_length, s.se_length, 30.6, 0.4);
}

TEST(MinAtarSeaquestFacts, BitExactAgainstTheOriginal) {
  std::unique_ptr<Game> g = MakeSeaquest();
  testing::BitExact first = testing::RunBitExact(*g, 0, 1);
  EXPECT_EQ(first.steps, 10);
  EXPECT_EQ(first.total_return, 0);
  EXPECT_EQ(first.cells, (std::vector<long>{11, 11, 7, 0, 0, 0, 0, 106, 0, 0}));
  testing::BitExact e0 = testing::RunBitExact(*g, 0, 20);
  EXPECT_EQ(e0.steps, 615);
  EXPECT_EQ(e0.total_return, 2);
  EXPECT_EQ(e0.cells, (std::vector<long>{635, 635, 197, 869, 40, 540, 130, 4962, 84, 359}));
  testing::BitExact e1 = testing::RunBitExact(*g, 1, 20);
  EXPECT_EQ(e1.steps, 457);
  EXPECT_EQ(e1.total_return, 3);
  EXPECT_EQ(e1.cells, (std::vector<long>{477, 477, 145, 305, 30, 160, 85, 4174, 17, 143}));
}

// SaveState / RestoreState
TEST(MinAtarSeaquestState, SaveRestoreRoundTripsMidEpisode) {
  std::unique_ptr<Game> g = MakeSeaquest();
  Stream rng(3);
  g->Reset(rng);
  // a busy state: dive, sweep, fire, until enemies and a diver are around
  const std::vector<int> script = {kDown, kDown, kDown, kRight, kFire, kLeft, kLeft, kFire, kUp, kRight};
  for (int t = 0; t < 36; ++t) g->Act(script[static_cast<std::size_t>(t) % script.size()], rng);
  ASSERT_FALSE(g->terminal());
  const std::vector<uint8_t> saved = g->SaveState();
  const Stream stream_at_save = rng;
  auto run = [&](Game& game) {
    Stream copy = stream_at_save;
    std::vector<std::vector<float>> grids;
    std::vector<int> rewards;
    for (int t = 0; t < 40 && !game.terminal(); ++t) {
      rewards.push_back(game.Act(script[static_cast<std::size_t>(t) % script.size()], copy));
      grids.push_back(testing::Observation(game));
    }
    return std::make_pair(grids, rewards);
  };
  const auto first = run(*g);
  ASSERT_GT(first.first.size(), 5u);
  g->RestoreState(saved);
  EXPECT_EQ(g->SaveState(), saved);
  EXPECT_EQ(run(*g), first);
  std::unique_ptr<Game> other = MakeSeaquest();
  other->RestoreState(saved);
  EXPECT_EQ(run(*other), first);
}

TEST(MinAtarSeaquestState, BadBytesThrowInputErrorNamingTheGame) {
  std::unique_ptr<Game> g = MakeSeaquest();
  SeaquestState busy = Quiet();
  busy.fish = {At(2, 3, true)};
  busy.subs = {At(5, 0, false, 3, 5)};
  const std::vector<uint8_t> good = EncodeSeaquest(busy);
  auto expect_bad = [&](const std::vector<uint8_t>& bytes, const char* why) {
    try {
      g->RestoreState(bytes);
      ADD_FAILURE() << why << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("Seaquest"), std::string::npos) << why << ": " << e.what();
    }
  };
  expect_bad({}, "empty");
  for (std::size_t n : {std::size_t{3}, std::size_t{10}, good.size() / 2, good.size() - 1}) {
    expect_bad(std::vector<uint8_t>(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n)), "truncated");
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  expect_bad(longer, "trailing byte");
  SeaquestState s = Quiet();
  s.y = 9;
  expect_bad(EncodeSeaquest(s), "player in row 9");
  s = Quiet();
  s.x = 0, s.facing_right = true;
  expect_bad(EncodeSeaquest(s), "facing right in column 0");
  s = Quiet();
  s.fish = {At(0, 3, true)};
  expect_bad(EncodeSeaquest(s), "fish in row 0");
  s = Quiet();
  s.subs = {At(3, 10, true)};
  expect_bad(EncodeSeaquest(s), "sub off the grid");
  s = Quiet();
  s.carried = 7;
  expect_bad(EncodeSeaquest(s), "7 divers");
  s = Quiet();
  s.fish.assign(kSeaquestListCapacity + 1, At(2, 3, true));
  expect_bad(EncodeSeaquest(s), "too many fish");
  expect_bad(MakeSpaceInvaders()->SaveState(), "a SpaceInvaders state");
  // every single-byte corruption either restores a valid state or throws InputError
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::vector<uint8_t> bad = good;
    bad[i] ^= 0xff;
    try {
      g->RestoreState(bad);
      Stream rng(1);
      for (int t = 0; t < 3; ++t) g->Act(kFire, rng);
      testing::Observation(*g);
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace asyncrl::env::minatar
