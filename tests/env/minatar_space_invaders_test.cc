// MinAtar Space Invaders through the Game interface: one scripted test per rule of spec
// section 6 (a state restored from bytes, an action sequence, the grid read through
// Observe), the deterministic facts and invariants of section 7, random-policy statistics
// against the 10,000-episode reference, and the bit-exact protocol of section 7.
#include <gtest/gtest.h>

#include <bit>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../../src/env/minatar/space_invaders_internal.h"
#include "asyncrl/env/minatar/game.h"
#include "asyncrl/util/error.h"
#include "minatar_game_test_util.h"

namespace asyncrl::env::minatar {
namespace {

using testing::Block;
using testing::CellList;
using testing::Cells;

enum Channel { kCannon = 0, kAlien = 1, kAlienLeft = 2, kAlienRight = 3, kPlayerBullet = 4, kEnemyBullet = 5 };

Rows RowsOf(const CellList& cells) {
  Rows g{};
  for (auto [r, c] : cells) g[r] |= static_cast<uint16_t>(1u << c);
  return g;
}

// A quiet state: one alien in the top-left corner, nothing due this step.
SpaceInvadersState Quiet() {
  SpaceInvadersState s = SpaceInvadersStart();
  s.aliens = RowsOf({{0, 0}});
  s.moving_right = true;
  s.move_countdown = 5;
  s.fire_countdown = 5;
  return s;
}

class MinAtarSpaceInvadersRules : public ::testing::Test {
 protected:
  void Load(const SpaceInvadersState& s) { game_->RestoreState(EncodeSpaceInvaders(s)); }
  SpaceInvadersState Peek() const { return DecodeSpaceInvaders(game_->SaveState()); }
  int Act(int a) { return game_->Act(a, rng_); }
  CellList Ch(int k) const { return Cells(*game_, k); }

  std::unique_ptr<Game> game_ = MakeSpaceInvaders();
  Stream rng_{1};
};

TEST_F(MinAtarSpaceInvadersRules, StartStateIsTheWaveHeadingLeft) {
  EXPECT_STREQ(game_->name(), "SpaceInvaders");
  ASSERT_EQ(game_->channels(), 6);
  EXPECT_EQ(game_->channel_names(), (std::vector<std::string>{"cannon", "alien", "alien_left", "alien_right",
                                                              "friendly_bullet", "enemy_bullet"}));
  game_->Reset(rng_);
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 5}}));
  EXPECT_EQ(Ch(kAlien), Block(0, 3, 2, 7));
  EXPECT_EQ(Ch(kAlienLeft), Block(0, 3, 2, 7));
  EXPECT_TRUE(Ch(kAlienRight).empty());
  EXPECT_TRUE(Ch(kPlayerBullet).empty());
  EXPECT_TRUE(Ch(kEnemyBullet).empty());
  const SpaceInvadersState s = Peek();
  EXPECT_EQ(s.move_period, 12);
  EXPECT_EQ(s.move_countdown, 12);
  EXPECT_EQ(s.fire_countdown, 10);
  EXPECT_EQ(s.cooldown, 0);
  EXPECT_FALSE(s.terminal);
}

TEST_F(MinAtarSpaceInvadersRules, ResetAndActDrawNothing) {
  Stream before = rng_;
  game_->Reset(rng_);
  game_->Act(kFire, rng_);
  EXPECT_EQ(before.engine(), rng_.engine());
}

// 6.3.1
TEST_F(MinAtarSpaceInvadersRules, ActAfterTerminalChangesNothing) {
  SpaceInvadersState s = Quiet();
  s.terminal = true;
  s.player_bullets = RowsOf({{4, 4}});
  Load(s);
  const std::vector<uint8_t> before = game_->SaveState();
  EXPECT_EQ(Act(kFire), 0);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(game_->SaveState(), before);
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{4, 4}}));
}

// 6.3.2 + 6.3.3: a fresh bullet is already in row 8; cooldown 5, counted down at the end.
TEST_F(MinAtarSpaceInvadersRules, FirePutsABulletInRow8AndStartsTheCooldown) {
  Load(Quiet());
  EXPECT_EQ(Act(kFire), 0);
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{8, 5}}));
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 5}}));
  EXPECT_EQ(Peek().cooldown, 4);
  for (int i = 0; i < 4; ++i) Act(kFire);  // cooldown 4..1: nothing fired
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{4, 5}}));
  Act(kFire);  // cooldown 0: fires again (the first bullet is now at row 3)
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{3, 5}, {8, 5}}));
}

TEST_F(MinAtarSpaceInvadersRules, FireDuringCooldownNeitherFiresNorMoves) {
  SpaceInvadersState s = Quiet();
  s.cooldown = 3;
  Load(s);
  Act(kFire);
  EXPECT_TRUE(Ch(kPlayerBullet).empty());
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 5}}));
  EXPECT_EQ(Peek().cooldown, 2);
}

TEST_F(MinAtarSpaceInvadersRules, LeftAndRightMoveTheCannonWithinTheGrid) {
  SpaceInvadersState s = Quiet();
  s.cooldown = 3;  // moving does not depend on the cooldown
  Load(s);
  Act(kLeft);
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 4}}));
  Act(kRight);
  Act(kRight);
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 6}}));
  s.cannon = 0;
  Load(s);
  Act(kLeft);
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 0}}));
  s.cannon = 9;
  Load(s);
  Act(kRight);
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 9}}));
}

TEST_F(MinAtarSpaceInvadersRules, UpDownAndNoopDoNothing) {
  for (int a : {kNoop, kUp, kDown}) {
    Load(Quiet());
    Act(a);
    EXPECT_EQ(Ch(kCannon), (CellList{{9, 5}})) << a;
    EXPECT_TRUE(Ch(kPlayerBullet).empty()) << a;
  }
}

// 6.3.3
TEST_F(MinAtarSpaceInvadersRules, PlayerBulletsMoveUpAndLeaveFromRow0) {
  SpaceInvadersState s = Quiet();
  s.player_bullets = RowsOf({{0, 3}, {5, 3}, {6, 8}});
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{4, 3}, {5, 8}}));
}

// 6.3.4
TEST_F(MinAtarSpaceInvadersRules, EnemyBulletsMoveDownAndLeaveFromRow9) {
  SpaceInvadersState s = Quiet();
  s.enemy_bullets = RowsOf({{4, 7}, {9, 2}});
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{5, 7}}));
  EXPECT_FALSE(game_->terminal());
}

TEST_F(MinAtarSpaceInvadersRules, AnEnemyBulletDroppingOntoTheCannonEndsTheGame) {
  SpaceInvadersState s = Quiet();
  s.enemy_bullets = RowsOf({{8, 5}});
  Load(s);
  EXPECT_EQ(Act(kNoop), 0);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{9, 5}}));
  // the test is after the cannon's own move
  s.enemy_bullets = RowsOf({{8, 4}});
  Load(s);
  Act(kLeft);
  EXPECT_TRUE(game_->terminal());
}

TEST_F(MinAtarSpaceInvadersRules, TheCannonCanStepUnderABulletAlreadyInRow9) {
  SpaceInvadersState s = Quiet();
  s.enemy_bullets = RowsOf({{9, 4}});
  Load(s);
  Act(kLeft);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kCannon), (CellList{{9, 4}}));
  EXPECT_TRUE(Ch(kEnemyBullet).empty());
}

// 6.3.5
TEST_F(MinAtarSpaceInvadersRules, AnAlienInTheCannonsCellEndsTheGameBeforeTheMove) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{9, 5}});
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(Ch(kAlien), (CellList{{9, 5}}));
}

// 6.3.6 (c) and the alien_left / alien_right channels
TEST_F(MinAtarSpaceInvadersRules, TheBlockMovesSidewaysWhenItsCountdownIsZero) {
  SpaceInvadersState s = SpaceInvadersStart();
  s.move_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kAlien), Block(0, 3, 1, 6));
  EXPECT_EQ(Ch(kAlienLeft), Block(0, 3, 1, 6));
  EXPECT_TRUE(Ch(kAlienRight).empty());
  s.moving_right = true;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kAlien), Block(0, 3, 3, 8));
  EXPECT_EQ(Ch(kAlienRight), Block(0, 3, 3, 8));
  EXPECT_TRUE(Ch(kAlienLeft).empty());
  s.move_countdown = 1;  // not due: nothing moves, countdown drops
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kAlien), Block(0, 3, 2, 7));
  EXPECT_EQ(Peek().move_countdown, 0);
}

// 6.3.6 (a): reloaded with min(aliens now, period), counted before the hits
TEST_F(MinAtarSpaceInvadersRules, TheMoveCountdownReloadsWithTheSmallerOfAliensAndPeriod) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{0, 3}, {0, 4}, {0, 5}});
  s.move_countdown = 0;
  s.player_bullets = RowsOf({{1, 5}});  // meets (0,5) after the block moved right
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);  // the block moved to columns 4-6, the bullet to (0,5)
  EXPECT_EQ(Ch(kAlien), (CellList{{0, 4}, {0, 6}}));
  EXPECT_EQ(Peek().move_countdown, 3 - 1) << "count of 3 taken before the hit, then the tick";
  s = SpaceInvadersStart();
  s.move_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Peek().move_countdown, 12 - 1);
}

// 6.3.6 (b)
TEST_F(MinAtarSpaceInvadersRules, AtTheWallTheBlockReversesAndStepsDown) {
  SpaceInvadersState s = SpaceInvadersStart();
  s.aliens = RowsOf(Block(0, 3, 0, 5));
  s.move_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kAlien), Block(1, 4, 0, 5));
  EXPECT_EQ(Ch(kAlienRight), Block(1, 4, 0, 5));
  EXPECT_TRUE(Ch(kAlienLeft).empty());
  s.aliens = RowsOf(Block(2, 5, 4, 9));
  s.moving_right = true;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kAlienLeft), Block(3, 6, 4, 9));
}

TEST_F(MinAtarSpaceInvadersRules, DescendingWithAnAlienInRow9EndsTheGameAndWrapsIt) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{8, 0}, {9, 0}});
  s.moving_right = false;
  s.move_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(Ch(kAlien), (CellList{{0, 0}, {9, 0}}));
  EXPECT_EQ(Ch(kAlienRight), (CellList{{0, 0}, {9, 0}}));
}

TEST_F(MinAtarSpaceInvadersRules, AliensInRow9ElsewhereKeepSweeping) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{9, 1}});
  s.moving_right = true;
  s.move_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_FALSE(game_->terminal());
  EXPECT_EQ(Ch(kAlien), (CellList{{9, 2}}));
}

// 6.3.6 (d)
TEST_F(MinAtarSpaceInvadersRules, AnAlienMovingOntoTheCannonEndsTheGame) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{9, 6}});
  s.moving_right = false;
  s.move_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_TRUE(game_->terminal());
  EXPECT_EQ(Ch(kAlien), (CellList{{9, 5}}));
}

// 6.3.7
TEST_F(MinAtarSpaceInvadersRules, TheNearestColumnFiresFromItsLowestAlienTiesToTheLeft) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{1, 3}, {2, 7}, {4, 3}});
  s.fire_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{4, 3}})) << "columns 3 and 7 tie at distance 2: the smaller";
  EXPECT_EQ(Peek().fire_countdown, 10 - 1);
  s.aliens = RowsOf({{0, 3}, {5, 6}, {1, 6}});
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{5, 6}}));
  s.aliens = RowsOf({{0, 0}, {2, 9}});
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{2, 9}}));
}

TEST_F(MinAtarSpaceInvadersRules, TheFiringColumnIsChosenAfterTheCannonMoved) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{1, 3}, {1, 7}});
  s.fire_countdown = 0;
  Load(s);
  Act(kRight);  // cannon 6: column 7 is nearer
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{1, 7}}));
}

TEST_F(MinAtarSpaceInvadersRules, AShotOnAnAlienInRow9VanishesAtTheNextShift) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{9, 2}});
  s.fire_countdown = 0;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{9, 2}}));
  Act(kLeft);
  Act(kLeft);  // cannon to column 3; no bullet reaches it
  EXPECT_FALSE(game_->terminal());
  EXPECT_TRUE(Ch(kEnemyBullet).empty());
}

TEST_F(MinAtarSpaceInvadersRules, AlienShotsComeEvery10StepsFromStep11) {
  game_->Reset(rng_);
  std::vector<int> shot_steps;
  for (int t = 1; t <= 36; ++t) {
    // bullets that survive this step's shift: all but those in row 9
    const SpaceInvadersState before = Peek();
    int surviving = 0;
    for (int r = 0; r < 9; ++r) surviving += std::popcount(before.enemy_bullets[r]);
    Act(kRight);  // always right survives to step 96
    if (static_cast<int>(Ch(kEnemyBullet).size()) > surviving) shot_steps.push_back(t);
  }
  EXPECT_EQ(shot_steps, (std::vector<int>{11, 21, 31}));
}

TEST_F(MinAtarSpaceInvadersRules, TheBlockFirstMovesAtStep13ThenEvery12Steps) {
  game_->Reset(rng_);
  std::vector<int> move_steps;
  CellList last = Ch(kAlien);
  for (int t = 1; t <= 40; ++t) {
    Act(kRight);  // never fires: the block keeps all 24 aliens
    const CellList now = Ch(kAlien);
    if (now != last) move_steps.push_back(t);
    last = now;
  }
  EXPECT_EQ(move_steps, (std::vector<int>{13, 25, 37}));
}

// 6.3.8
TEST_F(MinAtarSpaceInvadersRules, ABulletAndAnAlienInOneCellBothGoForOnePoint) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{0, 0}, {3, 5}});
  s.player_bullets = RowsOf({{4, 5}});
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_EQ(Ch(kAlien), (CellList{{0, 0}}));
  EXPECT_TRUE(Ch(kPlayerBullet).empty());
}

TEST_F(MinAtarSpaceInvadersRules, AFreshBulletHitsAnAlienInRow8) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{0, 0}, {8, 5}});
  Load(s);
  EXPECT_EQ(Act(kFire), 1);
  EXPECT_EQ(Ch(kAlien), (CellList{{0, 0}}));
  EXPECT_TRUE(Ch(kPlayerBullet).empty());
}

TEST_F(MinAtarSpaceInvadersRules, ABulletAndAnAlienThatSwapCellsMiss) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{3, 5}});
  s.moving_right = false;
  s.move_countdown = 0;
  s.player_bullets = RowsOf({{4, 5}});
  Load(s);
  EXPECT_EQ(Act(kNoop), 0);
  EXPECT_EQ(Ch(kAlien), (CellList{{3, 4}}));
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{3, 5}}));
  // the block stepping down into the row the bullet just left
  s.aliens = RowsOf({{2, 0}});
  s.player_bullets = RowsOf({{3, 0}});
  Load(s);
  EXPECT_EQ(Act(kNoop), 0);
  EXPECT_EQ(Ch(kAlien), (CellList{{3, 0}}));
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{2, 0}}));
}

// 6.3.10
TEST_F(MinAtarSpaceInvadersRules, AClearedWaveRefillsAndRampsKeepingDirectionAndBullets) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{3, 5}});
  s.player_bullets = RowsOf({{4, 5}, {8, 1}});
  s.enemy_bullets = RowsOf({{5, 5}});
  s.moving_right = true;
  s.move_countdown = 3;
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_EQ(Ch(kAlien), Block(0, 3, 2, 7));
  EXPECT_EQ(Ch(kAlienRight), Block(0, 3, 2, 7));
  EXPECT_EQ(Ch(kPlayerBullet), (CellList{{7, 1}}));
  EXPECT_EQ(Ch(kEnemyBullet), (CellList{{6, 5}}));
  SpaceInvadersState after = Peek();
  EXPECT_EQ(after.move_period, 11);
  EXPECT_EQ(after.ramp_level, 1);
  EXPECT_EQ(after.move_countdown, 2);
}

TEST_F(MinAtarSpaceInvadersRules, TheRampStopsAtPeriod6AndIsOffWithoutRamping) {
  SpaceInvadersState s = Quiet();
  s.aliens = RowsOf({{3, 5}});
  s.player_bullets = RowsOf({{4, 5}});
  s.move_period = 7;
  s.ramp_level = 5;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Peek().move_period, 6);
  EXPECT_EQ(Peek().ramp_level, 6);
  s.move_period = 6;
  s.ramp_level = 6;
  Load(s);
  Act(kNoop);
  EXPECT_EQ(Peek().move_period, 6);
  EXPECT_EQ(Peek().ramp_level, 6);
  s.move_period = 12;
  s.ramp_level = 0;
  game_->set_ramping(false);
  Load(s);
  EXPECT_EQ(Act(kNoop), 1);
  EXPECT_EQ(Ch(kAlien), Block(0, 3, 2, 7));
  EXPECT_EQ(Peek().move_period, 12);
  EXPECT_EQ(Peek().ramp_level, 0);
}

// Section 7: deterministic facts (sticky p = 0: the action goes straight to the game).
struct Outcome {
  int steps = 0, ret = 0;
};

Outcome Play(Game& game, const std::vector<int>& cycle, bool ramping = true) {
  Stream rng(7);
  game.set_ramping(ramping);
  game.Reset(rng);
  Outcome o;
  while (!game.terminal() && o.steps < 100000) {
    o.ret += game.Act(cycle[static_cast<std::size_t>(o.steps) % cycle.size()], rng);
    ++o.steps;
  }
  return o;
}

TEST(MinAtarSpaceInvadersFacts, DeterministicPoliciesEndWhereTheSpecSays) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  for (int a : {kNoop, kUp, kDown}) {
    const Outcome o = Play(*g, {a});
    EXPECT_EQ(o.steps, 17) << a;
    EXPECT_EQ(o.ret, 0) << a;
  }
  for (bool ramping : {true, false}) {
    const Outcome o = Play(*g, {kFire}, ramping);
    EXPECT_EQ(o.steps, 18) << ramping;
    EXPECT_EQ(o.ret, 3) << ramping;
  }
  Outcome o = Play(*g, {kLeft});
  EXPECT_EQ(o.steps, 37);
  EXPECT_EQ(o.ret, 0);
  o = Play(*g, {kRight});
  EXPECT_EQ(o.steps, 96);
  EXPECT_EQ(o.ret, 0);
  o = Play(*g, {kFire, kRight, kFire, kLeft});
  EXPECT_EQ(o.steps, 29);
  EXPECT_EQ(o.ret, 4);
}

TEST(MinAtarSpaceInvadersFacts, NoopsDieAtStep17ToTheShotFromRow3) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  Stream rng(7);
  g->Reset(rng);
  for (int t = 1; t <= 10; ++t) g->Act(kNoop, rng);
  EXPECT_TRUE(Cells(*g, kEnemyBullet).empty());
  g->Act(kNoop, rng);
  EXPECT_EQ(Cells(*g, kEnemyBullet), (CellList{{3, 5}}));
  for (int t = 12; t <= 16; ++t) {
    g->Act(kNoop, rng);
    EXPECT_FALSE(g->terminal()) << t;
  }
  g->Act(kNoop, rng);
  EXPECT_TRUE(g->terminal());
  EXPECT_EQ(Cells(*g, kEnemyBullet), (CellList{{9, 5}}));
}

// Section 7's per-observation invariants, over random-policy episodes.
void CheckInvariants(const std::vector<float>& chw) {
  const CellList cannon = Cells(chw, kCannon);
  ASSERT_EQ(cannon.size(), 1u);
  EXPECT_EQ(cannon[0].first, 9);
  const CellList alien = Cells(chw, kAlien), left = Cells(chw, kAlienLeft), right = Cells(chw, kAlienRight);
  EXPECT_FALSE(alien.empty());
  EXPECT_TRUE((left == alien && right.empty()) || (right == alien && left.empty()));
  for (auto [r, c] : Cells(chw, kPlayerBullet)) EXPECT_LT(r, 9);
}

TEST(MinAtarSpaceInvadersFacts, InvariantsHoldOnEveryObservationOfRandomEpisodes) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  long observations = 0;
  testing::RandomPolicy(*g, 42, 43, 300, 100000, [&](const std::vector<float>& chw, const Game&) {
    CheckInvariants(chw);
    ++observations;
  });
  EXPECT_GT(observations, 300 * 20);
}

TEST(MinAtarSpaceInvadersFacts, RandomPolicyMatchesThe10000EpisodeReference) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  const testing::EpisodeStats s =
      testing::RandomPolicy(*g, 12345, 777, 10000, 100000, [](const std::vector<float>&, const Game&) {});
  testing::ExpectWithin3Se("SpaceInvaders return", s.mean_return, s.se_return, 2.886, 0.023);
  testing::ExpectWithin3Se("SpaceInvaders length", s.mean_length, s.se_length, 51.4, 0.4);
}

TEST(MinAtarSpaceInvadersFacts, BitExactAgainstTheOriginal) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  testing::BitExact first = testing::RunBitExact(*g, 0, 1);
  EXPECT_EQ(first.steps, 17);
  EXPECT_EQ(first.total_return, 2);
  EXPECT_EQ(first.cells, (std::vector<long>{18, 416, 416, 0, 14, 7}));
  testing::BitExact e0 = testing::RunBitExact(*g, 0, 20);
  EXPECT_EQ(e0.steps, 876);
  EXPECT_EQ(e0.total_return, 46);
  EXPECT_EQ(e0.cells, (std::vector<long>{896, 20180, 14139, 6041, 515, 517}));
  testing::BitExact e1 = testing::RunBitExact(*g, 1, 20);
  EXPECT_EQ(e1.steps, 1272);
  EXPECT_EQ(e1.total_return, 61);
  EXPECT_EQ(e1.cells, (std::vector<long>{1292, 28723, 16823, 11900, 799, 774}));
}

// SaveState / RestoreState
TEST(MinAtarSpaceInvadersState, SaveRestoreRoundTripsMidEpisode) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  Stream rng(3);
  std::mt19937 policy(4);
  g->Reset(rng);
  for (int t = 0; t < 12 && !g->terminal(); ++t) g->Act(static_cast<int>(policy() % 6), rng);
  ASSERT_FALSE(g->terminal());
  const std::vector<uint8_t> saved = g->SaveState();
  std::vector<int> actions;
  actions.reserve(20);
  for (int t = 0; t < 20; ++t) actions.push_back(static_cast<int>(policy() % 6));
  auto run = [&](Game& game) {
    std::vector<std::vector<float>> grids;
    std::vector<int> rewards;
    Stream copy(9);
    for (int a : actions) {
      if (game.terminal()) break;
      rewards.push_back(game.Act(a, copy));
      grids.push_back(testing::Observation(game));
    }
    return std::make_pair(grids, rewards);
  };
  const auto first = run(*g);
  g->RestoreState(saved);
  EXPECT_EQ(g->SaveState(), saved);
  EXPECT_EQ(run(*g), first);
  std::unique_ptr<Game> other = MakeSpaceInvaders();
  other->RestoreState(saved);
  EXPECT_EQ(run(*other), first);
}

TEST(MinAtarSpaceInvadersState, BadBytesThrowInputErrorNamingTheGame) {
  std::unique_ptr<Game> g = MakeSpaceInvaders();
  const std::vector<uint8_t> good = g->SaveState();
  auto expect_bad = [&](std::vector<uint8_t> bytes, const char* why) {
    try {
      g->RestoreState(bytes);
      ADD_FAILURE() << why << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("SpaceInvaders"), std::string::npos) << why << ": " << e.what();
    }
  };
  expect_bad({}, "empty");
  for (std::size_t n : {std::size_t{3}, std::size_t{10}, good.size() / 2, good.size() - 1}) {
    expect_bad(std::vector<uint8_t>(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n)), "truncated");
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  expect_bad(longer, "trailing byte");
  SpaceInvadersState s = SpaceInvadersStart();
  s.cannon = 10;
  expect_bad(EncodeSpaceInvaders(s), "cannon off the grid");
  s = SpaceInvadersStart();
  s.aliens = Rows{};
  expect_bad(EncodeSpaceInvaders(s), "no aliens");
  s = SpaceInvadersStart();
  s.move_period = 13;
  expect_bad(EncodeSpaceInvaders(s), "move period");
  // another game's state
  std::unique_ptr<Game> sq = MakeSeaquest();
  expect_bad(sq->SaveState(), "a Seaquest state");
  // every single-byte corruption either restores a valid state or throws InputError
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::vector<uint8_t> bad = good;
    bad[i] ^= 0xff;
    try {
      g->RestoreState(bad);
      Stream rng(1);
      g->Act(kFire, rng);
      testing::Observation(*g);
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace asyncrl::env::minatar
