// MinAtar Freeway: every rule of minatar.md section 4 on a scripted state, and the
// deterministic facts of section 7.
#include <gtest/gtest.h>

#include <cmath>

#include "asyncrl/env/minatar/freeway.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "env/minatar_test_util.h"

namespace asyncrl::env::minatar {
namespace {

using testing::Cells;
using testing::Picture;

struct Scripted {
  std::unique_ptr<Game> game = MakeFreeway();
  Stream rng;
  explicit Scripted(const FreewayState& s) { game->RestoreState(EncodeFreeway(s)); }
  int Act(int a) { return game->Act(a, rng); }
  FreewayState State() const { return DecodeFreeway(game->SaveState()); }
};

// cars parked far from column 4 that never move within a test (speed 5, timer 5)
FreewayState Quiet() {
  FreewayState s;
  for (FreewayCar& car : s.cars) car = {.col = 0, .speed = 5, .right = true, .timer = 5};
  return s;
}

TEST(MinAtarFreeway, ResetDrawsEightSpeedsThenEightDirectionsAndParksEveryCarInColumnZero) {
  Stream rng(42), twin(42);
  int speed[8];
  bool right[8];
  for (int& s : speed) s = twin.Integer(1, 5);
  for (bool& r : right) r = twin.Uniform() > 0.5;
  std::unique_ptr<Game> g = MakeFreeway();
  g->Reset(rng);
  EXPECT_EQ(rng.engine(), twin.engine());
  const FreewayState s = DecodeFreeway(g->SaveState());
  EXPECT_EQ(s.row, 9);
  EXPECT_EQ(s.cooldown, 3);
  EXPECT_EQ(s.clock, 2500);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(s.cars[k].col, 0);
    EXPECT_EQ(s.cars[k].speed, speed[k]);
    EXPECT_EQ(s.cars[k].right, right[k]);
    EXPECT_EQ(s.cars[k].timer, speed[k]);
    // the trail wraps round: behind a right-mover in column 0 is column 9, in channel 1 + s
    EXPECT_EQ(Picture(*g, 1 + speed[k])[k + 1][right[k] ? 9 : 1], '#');
  }
  EXPECT_EQ(Picture(*g, 0), Cells({{9, 4}}));
}

TEST(MinAtarFreeway, TheChickenMovesOnlyOffCooldownAndOnlyUpAndDownReloadIt) {
  Scripted g(Quiet());
  for (int t = 1; t <= 3; ++t) g.Act(kUp);
  EXPECT_EQ(g.State().row, 9) << "cooldown 3 at reset: no move before step 4";
  EXPECT_EQ(g.State().cooldown, 0);
  g.Act(kLeft), g.Act(kFire), g.Act(kNoop);
  EXPECT_EQ(g.State().cooldown, 0) << "other actions do not spend the cooldown";
  g.Act(kUp);
  EXPECT_EQ(Picture(*g.game, 0), Cells({{8, 4}}));
  EXPECT_EQ(g.State().cooldown, 2);
  g.Act(kUp), g.Act(kUp);
  EXPECT_EQ(g.State().row, 8);
  g.Act(kDown);
  EXPECT_EQ(g.State().row, 9);
  // down in row 9 still spends the cooldown
  g.Act(kNoop), g.Act(kNoop);
  g.Act(kDown);
  EXPECT_EQ(g.State().row, 9);
  EXPECT_EQ(g.State().cooldown, 2);
}

TEST(MinAtarFreeway, ACrossingScoresRerandomisesKeepsColumnsAndNoCarMovesThatStep) {
  FreewayState s = Quiet();
  s.row = 1, s.cooldown = 0;
  for (int k = 0; k < 8; ++k) s.cars[k] = {.col = k, .speed = 1, .right = true, .timer = 0};  // due to move
  Scripted g(s);
  Stream twin = g.rng;
  int speed[8];
  for (int& v : speed) v = twin.Integer(1, 5);
  for (int k = 0; k < 8; ++k) twin.Uniform();
  EXPECT_EQ(g.Act(kUp), 1);
  EXPECT_EQ(g.rng.engine(), twin.engine()) << "8 integers and 8 U";
  const FreewayState after = g.State();
  EXPECT_EQ(after.row, 9);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(after.cars[k].col, k) << "no car moves in a crossing step";
    EXPECT_EQ(after.cars[k].speed, speed[k]);
    EXPECT_EQ(after.cars[k].timer, speed[k] - 1) << "set to s, then ticked in the same step";
  }
}

TEST(MinAtarFreeway, ACarWithSpeedSMovesEverySPlusOneStepsAndWraps) {
  for (int speed = 1; speed <= 5; ++speed) {
    FreewayState s = Quiet();
    s.cars[0] = {.col = 9, .speed = speed, .right = true, .timer = speed};
    s.cars[1] = {.col = 0, .speed = speed, .right = false, .timer = speed};
    Scripted g(s);
    for (int t = 1; t <= speed; ++t) g.Act(kNoop);
    EXPECT_EQ(g.State().cars[0].col, 9) << "speed " << speed;
    g.Act(kNoop);  // step s + 1
    EXPECT_EQ(g.State().cars[0].col, 0) << "a right-mover wraps from 9 to 0";
    EXPECT_EQ(g.State().cars[1].col, 9) << "a left-mover wraps from 0 to 9";
    for (int t = 1; t <= speed + 1; ++t) g.Act(kNoop);
    EXPECT_EQ(g.State().cars[0].col, 1) << "next move s + 1 steps later";
    EXPECT_EQ(Picture(*g.game, 1 + speed)[1], "#.........") << "the trail, in the channel of the speed";
  }
}

TEST(MinAtarFreeway, ACarOnTheChickenOrMovingOntoItSendsItBackWithoutTouchingCooldownOrClock) {
  // before the car's move: the chicken steps into a car standing in column 4 (row 8 = car 7)
  FreewayState s = Quiet();
  s.cooldown = 0;
  s.cars[7] = {.col = 4, .speed = 5, .right = true, .timer = 5};
  Scripted g(s);
  g.Act(kUp);
  EXPECT_EQ(g.State().row, 9);
  EXPECT_EQ(g.State().cooldown, 2);
  EXPECT_EQ(g.State().clock, 2499);
  // after the car's move: a car moves into the chicken's cell
  FreewayState t = Quiet();
  t.row = 5;
  t.cars[4] = {.col = 3, .speed = 1, .right = true, .timer = 0};
  Scripted h(t);
  h.Act(kNoop);
  EXPECT_EQ(h.State().cars[4].col, 4);
  EXPECT_EQ(Picture(*h.game, 0), Cells({{9, 4}}));
}

TEST(MinAtarFreeway, EveryEpisodeLastsExactly2501StepsAndEndsAsTruncationInAsyncrl) {
  // the game: terminal on its clock after step 2501, whatever the policy
  for (int policy : {kNoop, kUp, kDown}) {
    Stream rng(policy);
    std::unique_ptr<Game> g = MakeFreeway();
    g->Reset(rng);
    int steps = 0;
    while (!g->terminal()) g->Act(policy, rng), ++steps;
    EXPECT_EQ(steps, 2501);
  }
  // the registered env: the clockless game under a 2501-step time limit
  const std::unique_ptr<Env> env = Make("MinAtar/Freeway-v0");
  std::vector<float> obs = testing::ObsOf(*env);
  env->Reset(3, obs);
  int steps = 0;
  StepResult r;
  do r = env->Step(testing::Act(kUp), obs), ++steps;
  while (!r.done());
  EXPECT_EQ(steps, 2501);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  // without the limit it never ends by itself
  const std::unique_ptr<Env> raw = MakeUnwrapped("MinAtar/Freeway-v1");
  raw->Reset(3, obs);
  for (int t = 0; t < 3000; ++t) ASSERT_FALSE(raw->Step(testing::Act(1), obs).done());
}

TEST(MinAtarFreeway, AlwaysUpWithStickyActionsScoresAsMeasured) {
  // section 7: 17.3 +- 0.4 per episode (sd 12.8, 1000 episodes); 200 episodes here, within
  // 3 combined standard errors
  const std::unique_ptr<Env> env = Make("MinAtar/Freeway-v0");
  std::vector<float> obs = testing::ObsOf(*env);
  env->Reset(testing::TestSeed(9), obs);
  constexpr int kEpisodes = 200;
  double sum = 0, sum2 = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    double g = 0;
    for (StepResult r; !r.done();) r = env->Step(testing::Act(kUp), obs), g += r.reward;
    sum += g, sum2 += g * g;
    env->Reset(std::nullopt, obs);
  }
  const double mean = sum / kEpisodes, se = std::sqrt((sum2 / kEpisodes - mean * mean) / (kEpisodes - 1));
  EXPECT_NEAR(mean, 17.3, 3 * std::hypot(0.4, se));
}

}  // namespace
}  // namespace asyncrl::env::minatar
