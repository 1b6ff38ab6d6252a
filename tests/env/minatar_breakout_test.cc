// MinAtar Breakout: every rule of minatar.md section 3 on a scripted state, and the
// deterministic facts of section 7 (sticky p = 0).
#include <gtest/gtest.h>

#include "asyncrl/env/minatar/breakout.h"
#include "asyncrl/env/minatar/game.h"
#include "asyncrl/util/error.h"
#include "env/minatar_test_util.h"

namespace asyncrl::env::minatar {
namespace {

using testing::Cells;
using testing::Picture;

struct Scripted {
  std::unique_ptr<Game> game = MakeBreakout();
  Stream rng;
  explicit Scripted(const BreakoutState& s) { game->RestoreState(EncodeBreakout(s)); }
  int Act(int a) { return game->Act(a, rng); }
  BreakoutState State() const { return DecodeBreakout(game->SaveState()); }
};

BreakoutState Ball(int row, int col, int dir, std::array<uint16_t, 10> bricks = {}) {
  BreakoutState s;
  s.ball_row = s.last_row = row;
  s.ball_col = s.last_col = col;
  s.dir = dir;
  s.bricks = bricks;
  return s;
}

TEST(MinAtarBreakout, ResetDrawsOneIntegerForTheStartAndTheBallSitsOnAnUnbrokenBrick) {
  for (uint32_t seed = 0; seed < 8; ++seed) {
    Stream rng(seed), twin(seed);
    const int pick = twin.Integer(0, 1);
    std::unique_ptr<Game> g = MakeBreakout();
    g->Reset(rng);
    EXPECT_EQ(rng.engine(), twin.engine()) << "reset draws exactly one integer";
    const BreakoutState s = DecodeBreakout(g->SaveState());
    EXPECT_EQ(s.paddle, 4);
    EXPECT_EQ(s.ball_row, 3);
    EXPECT_EQ(s.ball_col, pick == 0 ? 0 : 9);
    EXPECT_EQ(s.dir, pick == 0 ? kDownRight : kDownLeft);
    EXPECT_EQ(Picture(*g, 2), Picture(*g, 1)) << "the trail starts on the ball";
    EXPECT_EQ(Picture(*g, 3),
              (std::vector<std::string>{"..........", "##########", "##########", "##########", "..........",
                                        "..........", "..........", "..........", "..........", ".........."}));
    EXPECT_EQ(Picture(*g, 0), Cells({{9, 4}}));
  }
}

TEST(MinAtarBreakout, PaddleMovesLeftAndRightWithinTheRowOtherActionsDoNothing) {
  Scripted g(Ball(5, 5, kUpLeft));
  for (int a : {kNoop, kUp, kDown, kFire}) g.Act(a);
  EXPECT_EQ(g.State().paddle, 4);
  for (int i = 0; i < 6; ++i) g.Act(kLeft);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{9, 0}}));
  BreakoutState s = Ball(5, 5, kUpLeft);
  s.paddle = 8;
  Scripted h(s);
  h.Act(kRight), h.Act(kRight);
  EXPECT_EQ(h.State().paddle, 9);
}

TEST(MinAtarBreakout, SideWallKeepsTheColumnAndFlipsHorizontally) {
  Scripted g(Ball(5, 9, kDownRight));
  EXPECT_EQ(g.Act(kNoop), 0);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{6, 9}}));
  EXPECT_EQ(Picture(*g.game, 2), Cells({{5, 9}}));
  EXPECT_EQ(g.State().dir, kDownLeft);
}

TEST(MinAtarBreakout, CeilingKeepsRowZeroAndFlipsVertically) {
  Scripted g(Ball(0, 4, kUpRight));
  g.Act(kNoop);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{0, 5}}));
  EXPECT_EQ(g.State().dir, kDownRight);
}

TEST(MinAtarBreakout, TopCornerGetsBothFlipsAndStaysPut) {
  Scripted g(Ball(0, 0, kUpLeft));
  g.Act(kNoop);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{0, 0}}));
  EXPECT_EQ(Picture(*g.game, 2), Cells({{0, 0}}));
  EXPECT_EQ(g.State().dir, kDownRight);
}

TEST(MinAtarBreakout, BrickBreaksOnceTheBallStaysInItsRowAndShiftsIntoTheColumn) {
  Scripted g(Ball(4, 4, kUpRight, BreakoutBricks()));
  EXPECT_EQ(g.Act(kNoop), 1);
  const BreakoutState s = g.State();
  EXPECT_EQ(Picture(*g.game, 1), Cells({{4, 5}}));
  EXPECT_EQ(s.dir, kDownRight);
  EXPECT_TRUE(s.strike);
  EXPECT_EQ(Picture(*g.game, 3)[3], "#####.####");
  // the next step touches nothing: the strike flag clears
  EXPECT_EQ(g.Act(kNoop), 0);
  EXPECT_FALSE(g.State().strike);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{5, 6}}));
}

TEST(MinAtarBreakout, WallPlusBrickBreaksTheBrickAboveAndTurnsBack) {
  std::array<uint16_t, 10> bricks{};
  bricks[3] = 1u << 9;
  Scripted g(Ball(4, 9, kUpRight, bricks));
  EXPECT_EQ(g.Act(kNoop), 1);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{4, 9}}));
  EXPECT_EQ(g.State().dir, kDownLeft);
  EXPECT_EQ(g.State().bricks[3], 0);
}

TEST(MinAtarBreakout, TheStrikeFlagTunnelsThroughTheNextBrickForOneStep) {
  std::array<uint16_t, 10> bricks{};
  bricks[1] = bricks[3] = 0x3ff;
  Scripted g(Ball(2, 4, kUpRight, bricks));
  EXPECT_EQ(g.Act(kNoop), 1);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{2, 5}}));
  EXPECT_EQ(g.State().dir, kDownRight);
  EXPECT_EQ(g.Act(kNoop), 0);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{3, 6}}));
  EXPECT_EQ(Picture(*g.game, 3)[3], "##########") << "the brick survives";
  EXPECT_TRUE(g.State().strike);
  EXPECT_EQ(g.Act(kNoop), 0);
  EXPECT_EQ(Picture(*g.game, 1), Cells({{4, 7}}));
  EXPECT_FALSE(g.State().strike);
}

TEST(MinAtarBreakout, PaddleUnderTheBallGoesUpUnderTheLandingGoesBackElseTheEnd) {
  for (const auto& [paddle, col, dir, terminal] :
       {std::tuple{4, 5, kUpRight, false}, std::tuple{5, 5, kUpLeft, false}, std::tuple{3, 5, kDownRight, true}}) {
    BreakoutState s = Ball(8, 4, kDownRight, BreakoutBricks());
    s.paddle = paddle;
    Scripted g(s);
    g.Act(kNoop);
    SCOPED_TRACE(paddle);
    EXPECT_EQ(g.game->terminal(), terminal);
    EXPECT_EQ(Picture(*g.game, 1), Cells({{terminal ? 9 : 8, col}}));
    EXPECT_EQ(g.State().dir, dir);
  }
  // the paddle moves first: stepping under the ball in the arrival step catches it
  BreakoutState s = Ball(8, 4, kDownRight, BreakoutBricks());
  s.paddle = 3;
  Scripted g(s);
  g.Act(kRight);
  EXPECT_FALSE(g.game->terminal());
  EXPECT_EQ(g.State().dir, kUpRight);
}

TEST(MinAtarBreakout, EmptyFieldRefillsWhenTheBallAimsAtThePaddleRowEvenOnTheLastStep) {
  BreakoutState s = Ball(7, 4, kDownRight);
  Scripted g(s);
  g.Act(kNoop);
  EXPECT_EQ(Picture(*g.game, 3), Cells({})) << "no refill before the paddle row";
  g.Act(kNoop);  // aims at (9, 6), paddle 4: lost, and refilled
  EXPECT_TRUE(g.game->terminal());
  EXPECT_EQ(g.State().bricks, BreakoutBricks());
  BreakoutState caught = Ball(8, 4, kDownRight);
  Scripted h(caught);
  h.Act(kNoop);
  EXPECT_FALSE(h.game->terminal());
  EXPECT_EQ(h.State().bricks, BreakoutBricks());
}

TEST(MinAtarBreakout, AfterTheEndActReturnsZeroAndChangesNothing) {
  BreakoutState s = Ball(8, 4, kDownRight);
  s.paddle = 0;
  Scripted g(s);
  g.Act(kNoop);
  ASSERT_TRUE(g.game->terminal());
  const std::vector<uint8_t> end = g.game->SaveState();
  EXPECT_EQ(g.Act(kRight), 0);
  EXPECT_EQ(g.game->SaveState(), end);
}

TEST(MinAtarBreakout, RestoreRejectsOutOfRangeStates) {
  std::unique_ptr<Game> g = MakeBreakout();
  BreakoutState s;
  s.bricks[5] = 1;  // a brick outside rows 1-3
  EXPECT_THROW(g->RestoreState(EncodeBreakout(s)), InputError);
  s = BreakoutState{};
  s.dir = 4;
  EXPECT_THROW(g->RestoreState(EncodeBreakout(s)), InputError);
  std::vector<uint8_t> cut = EncodeBreakout(BreakoutState{});
  cut.pop_back();
  EXPECT_THROW(g->RestoreState(cut), InputError);
}

// ---- section 7 ----

// Episodes from a scripted start column under a policy; returns (steps, return).
template <typename Policy>
std::pair<int, int> Play(int start_col, Policy policy, int max_steps, std::vector<int>* returns_at = nullptr) {
  BreakoutState s = Ball(3, start_col, start_col == 0 ? kDownRight : kDownLeft, BreakoutBricks());
  Scripted g(s);
  int steps = 0, ret = 0;
  while (!g.game->terminal() && steps < max_steps) {
    ret += g.Act(policy(g.State()));
    ++steps;
    if (returns_at) returns_at->push_back(ret);
  }
  return {steps, ret};
}

TEST(MinAtarBreakout, NoopFromEitherStartEndsAtTheMeasuredStep) {
  const auto noop = [](const BreakoutState&) { return kNoop; };
  EXPECT_EQ(Play(0, noop, 100), (std::pair{6, 0}));
  EXPECT_EQ(Play(9, noop, 100), (std::pair{16, 1}));
}

TEST(MinAtarBreakout, ChasingTheBallNeverLosesAndScoresTheMeasuredReturns) {
  const auto chase = [](const BreakoutState& s) {
    return s.paddle > s.ball_col ? kLeft : s.paddle < s.ball_col ? kRight : kNoop;
  };
  for (int start : {0, 9}) {
    std::vector<int> returns;
    const auto [steps, ret] = Play(start, chase, 5000, &returns);
    SCOPED_TRACE(start);
    EXPECT_EQ(steps, 5000) << "lost";
    EXPECT_EQ(returns[99], 9);
    EXPECT_EQ(returns[999], 84);
  }
}

}  // namespace
}  // namespace asyncrl::env::minatar
