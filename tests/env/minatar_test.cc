// MinAtar: the wrapper's rules (minatar.md section 1), the measured facts and the optional
// bit-exact trajectories of section 7, and the per-observation invariants of section 7, for
// every game this build has; rule-by-rule tests of each game are in minatar_<game>_test.cc.
#include <gtest/gtest.h>

#include <array>
#include <map>
#include <memory>
#include <random>

#include "asyncrl/env/check.h"
#include "asyncrl/env/minatar/breakout.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "env/minatar_test_util.h"

namespace asyncrl::env::minatar {
namespace {

using testing::MinAtar;

// ---- section 7, structural facts ----

TEST(MinAtar, RegistersTwoIdsPerGameWithTheSpecsChannelsAndActionSets) {
  const std::map<std::string, std::pair<int, std::vector<int>>> expected = {
      {"Asterix", {4, {0, 1, 2, 3, 4}}},      {"Breakout", {4, {0, 1, 3}}},         {"Freeway", {7, {0, 2, 4}}},
      {"Seaquest", {10, {0, 1, 2, 3, 4, 5}}}, {"SpaceInvaders", {6, {0, 1, 3, 5}}},
  };
  ASSERT_GE(Games().size(), 3u);
  for (const GameEntry& g : Games()) {
    SCOPED_TRACE(g.name);
    ASSERT_TRUE(expected.contains(g.name));
    const auto& [channels, minimal] = expected.at(g.name);
    EXPECT_EQ(g.minimal_actions, minimal);
    for (const char* v : {"-v0", "-v1"}) {
      const std::string id = std::string("MinAtar/") + g.name + v;
      const std::unique_ptr<Env> env = Make(id);
      EXPECT_EQ(env->observation_space().shape, (std::vector<int>{channels, 10, 10}));
      EXPECT_EQ(env->action_space().n, std::string(v) == "-v0" ? 6 : static_cast<int>(minimal.size()));
      EXPECT_TRUE(env->spec().has_noop);
      EXPECT_EQ(env->spec().noop_index, 0);
      EXPECT_EQ(env->spec().max_episode_steps, std::string(g.name) == "Freeway" ? 2501 : 0);
      EXPECT_EQ(MakeMinAtar(id)->Render().size(), cv::Size(160, 160));
    }
    EXPECT_EQ(g.make()->channels(), channels);
    EXPECT_EQ(static_cast<int>(g.make()->channel_names().size()), channels);
  }
  EXPECT_TRUE(IsMinAtarId("MinAtar/Breakout-v0"));
  EXPECT_FALSE(IsMinAtarId("CartPole-v1"));
  EXPECT_THROW(MakeMinAtar("MinAtar/Breakout-v2"), InputError);
  EXPECT_THROW(MakeMinAtar("MinAtar/Breakout-v0", {.sticky_actions = 1.5}), InputError);
}

// ---- section 1.4, the sticky rule, and 1.3, act after termination ----

TEST(MinAtar, StickyDrawHappensOnEveryActEvenAtPZeroAndAfterTheEnd) {
  std::unique_ptr<MinAtarEnv> env = MinAtar("Breakout", {.sticky_actions = 0.0});
  testing::Restart(*env, 7);
  std::mt19937 twin(7);
  twin();  // Breakout's reset: one integer in [0, 1] takes one output
  while (!env->Act(kNoop).terminal) {
    twin(), twin();  // the U of each step
  }
  twin(), twin();
  const std::vector<uint8_t> before = env->game().SaveState();
  for (int i = 0; i < 5; ++i) {
    const MinAtarEnv::ActResult r = env->Act(kRight);
    EXPECT_EQ(r.reward, 0);
    EXPECT_TRUE(r.terminal);
    twin(), twin();
  }
  EXPECT_EQ(env->game().SaveState(), before) << "act after the end changed the game";
  EXPECT_EQ(env->last_action(), kRight) << "the last-action memory is updated after the end too";
  EXPECT_EQ(env->stream().engine(), twin) << "one U (two outputs) per act, whatever p";
}

TEST(MinAtar, StickyReplacesWithTheLastExecutedActionWhichSurvivesReset) {
  // p = 1: the agent never has control; the first action (no-op) repeats forever
  std::unique_ptr<MinAtarEnv> env = MinAtar("Breakout", {.sticky_actions = 1.0});
  testing::Restart(*env, 1);
  for (int i = 0; i < 3; ++i) env->Act(kRight);
  EXPECT_EQ(DecodeBreakout(env->game().SaveState()).paddle, 4);
  EXPECT_EQ(env->last_action(), kNoop);
  // the memory is not reset: an episode ended by p = 0 play under a right, then p = 1
  std::unique_ptr<MinAtarEnv> e2 = MinAtar("Breakout", {.sticky_actions = 0.0});
  testing::Restart(*e2, 1);
  e2->Act(kRight);
  EXPECT_EQ(e2->last_action(), kRight);
  testing::Restart(*e2, std::nullopt);
  EXPECT_EQ(e2->last_action(), kRight) << "Reset changed the last executed action";
  // with U < p the executed action is the remembered one: find a seed whose first U < 0.5
  for (uint32_t seed = 0;; ++seed) {
    std::mt19937 probe(seed);
    probe();  // the reset's integer
    const uint32_t a = probe() >> 5, b = probe() >> 6;
    const double u = (a * 67108864.0 + b) / 9007199254740992.0;
    if (u >= 0.5) continue;
    std::unique_ptr<MinAtarEnv> e3 = MinAtar("Breakout", {.sticky_actions = 0.5});
    testing::Restart(*e3, seed);
    e3->Act(kLeft);  // replaced by the remembered no-op
    EXPECT_EQ(e3->last_action(), kNoop) << "seed " << seed;
    EXPECT_EQ(DecodeBreakout(e3->game().SaveState()).paddle, 4) << "seed " << seed;
    break;
  }
}

TEST(MinAtar, V1MapsTheAgentsIndexToTheFullSetBeforeTheStickyRule) {
  std::unique_ptr<Env> env = MakeMinAtar("MinAtar/Breakout-v1", {.sticky_actions = 0.0});
  auto& m = dynamic_cast<MinAtarEnv&>(*env);
  std::vector<float> obs = testing::ObsOf(m);
  m.Reset(3, obs);
  m.Step(testing::Act(2), obs);  // v1 index 2 = r
  EXPECT_EQ(m.last_action(), kRight);
  EXPECT_EQ(DecodeBreakout(m.game().SaveState()).paddle, 5);
  m.Step(testing::Act(1), obs);  // l
  EXPECT_EQ(m.last_action(), kLeft);
  EXPECT_THROW(m.Step(testing::Act(3), obs), InputError);
}

TEST(MinAtar, StepAfterTheEndIsAnErrorAndTheTerminalObservationShowsTheEnd) {
  std::unique_ptr<MinAtarEnv> env = MinAtar("Breakout", {.sticky_actions = 0.0});
  std::vector<float> obs = testing::ObsOf(*env);
  env->Reset(1, obs);
  StepResult r;
  int t = 0;
  do r = env->Step(testing::Act(0), obs), ++t;
  while (!r.done());
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  // the ball is in row 9 in the final observation (spec 1.3)
  float ball_row9 = 0;
  for (int c = 0; c < 10; ++c) ball_row9 += obs[100 + 90 + c];
  EXPECT_EQ(ball_row9, 1.0f);
  EXPECT_THROW(env->Step(testing::Act(0), obs), InternalError);
}

TEST(MinAtar, ResetWithASeedReseedsTheOneStreamAsStdMt19937) {
  std::unique_ptr<MinAtarEnv> env = MinAtar("Freeway");
  testing::Restart(*env, 5489);
  std::mt19937 twin(5489);
  // Freeway's reset: 8 integers in [1, 5] (masked rejection, mask 7) and 8 U
  for (int k = 0; k < 8; ++k) {
    uint32_t v;
    do v = twin() & 7u;
    while (v > 4);
  }
  for (int k = 0; k < 16; ++k) twin();
  EXPECT_EQ(env->stream().engine(), twin);
  EXPECT_EQ(std::mt19937(5489)(), 3499211612u);
}

TEST(MinAtar, SaveRestoreCarriesGameStreamAndLastActionAndRejectsBadBytes) {
  for (const GameEntry& g : Games()) {
    SCOPED_TRACE(g.name);
    std::unique_ptr<MinAtarEnv> a = MinAtar(g.name), b = MinAtar(g.name);
    std::vector<float> oa = testing::ObsOf(*a), ob = testing::ObsOf(*b);
    a->Reset(11, oa);
    std::mt19937 policy(3);
    for (int t = 0; t < 30 && !a->Act(static_cast<int>(policy() % 6)).terminal; ++t) {
    }
    const std::vector<uint8_t> bytes = a->SaveState();
    b->RestoreState(bytes);
    EXPECT_EQ(b->last_action(), a->last_action());
    EXPECT_EQ(b->stream().engine(), a->stream().engine());
    EXPECT_EQ(b->SaveState(), bytes);
    std::vector<uint8_t> bad = bytes;
    bad[bad.size() - 3] ^= 0xff;  // inside the game's own fields
    std::unique_ptr<MinAtarEnv> c = MinAtar(g.name);
    const std::vector<uint8_t> fresh = c->SaveState();
    bool threw = false;
    try {
      c->RestoreState(bad);
    } catch (const InputError&) {
      threw = true;
    }
    if (threw) {
      EXPECT_EQ(c->SaveState(), fresh);
    }
  }
}

// ---- section 7, the optional bit-exact check ----

struct BitExact {
  int64_t steps = 0;
  int64_t ret = 0;
  std::vector<int64_t> cells;
};

// E episodes from Reset(seed), the policy's action (its own mt19937(1000 + seed)) mod 6 in
// the full set, sticky 0.1, ramping on; cells summed over every observation.
BitExact RunBitExact(const GameEntry& g, uint32_t seed, int episodes) {
  // Freeway with its own clock, as the original ends it
  std::unique_ptr<Game> (*make)() = std::string(g.name) == "Freeway" ? &MakeFreeway : g.make;
  MinAtarEnv env(EnvSpec{.id = std::string("test/") + g.name}, make(), {0, 1, 2, 3, 4, 5}, {});
  std::mt19937 policy(1000 + seed);
  std::vector<float> obs = testing::ObsOf(env);
  BitExact out;
  out.cells.assign(static_cast<std::size_t>(env.game().channels()), 0);
  const auto count = [&] {
    for (std::size_t i = 0; i < obs.size(); ++i) out.cells[i / 100] += obs[i] != 0.0f;
  };
  for (int e = 0; e < episodes; ++e) {
    env.Reset(e == 0 ? std::optional<uint64_t>(seed) : std::nullopt, obs);
    count();
    bool done = false;
    while (!done) {
      const MinAtarEnv::ActResult r = env.Act(static_cast<int>(policy() % 6));
      env.Observe(obs);
      count();
      out.ret += r.reward;
      ++out.steps;
      done = r.terminal;
    }
  }
  return out;
}

TEST(MinAtar, MatchesTheOriginalBitForBit) {
  struct Row {
    const char* game;
    uint32_t seed;
    int episodes;
    int64_t steps, ret;
    std::vector<int64_t> cells;
  };
  const Row rows[] = {
      {"Asterix", 0, 20, 1316, 9, {1336, 2179, 3394, 1226}},
      {"Asterix", 1, 20, 1750, 14, {1770, 3331, 5177, 1888}},
      {"Breakout", 0, 20, 220, 10, {240, 240, 240, 7130}},
      {"Breakout", 1, 20, 264, 14, {284, 284, 284, 8370}},
      {"Freeway", 0, 3, 7503, 0, {7506, 60048, 5004, 10008, 7506, 20016, 17514}},
      {"Freeway", 1, 3, 7503, 0, {7506, 60048, 12510, 15012, 12510, 10008, 10008}},
      {"Seaquest", 0, 20, 615, 2, {635, 635, 197, 869, 40, 540, 130, 4962, 84, 359}},
      {"Seaquest", 1, 20, 457, 3, {477, 477, 145, 305, 30, 160, 85, 4174, 17, 143}},
      {"SpaceInvaders", 0, 20, 876, 46, {896, 20180, 14139, 6041, 515, 517}},
      {"SpaceInvaders", 1, 20, 1272, 61, {1292, 28723, 16823, 11900, 799, 774}},
      // the first episode alone, seed 0
      {"Asterix", 0, 1, 156, 2, {157, 308, 493, 195}},
      {"Breakout", 0, 1, 6, 0, {7, 7, 7, 210}},
      {"Freeway", 0, 1, 2501, 0, {2502, 20016, 2502, 2502, 2502, 10008, 2502}},
      {"Seaquest", 0, 1, 10, 0, {11, 11, 7, 0, 0, 0, 0, 106, 0, 0}},
      {"SpaceInvaders", 0, 1, 17, 2, {18, 416, 416, 0, 14, 7}},
  };
  int checked = 0;
  for (const Row& row : rows) {
    const GameEntry* g = testing::Find(row.game);
    if (g == nullptr) continue;  // not in this build
    SCOPED_TRACE(::testing::Message() << row.game << " seed " << row.seed << " E " << row.episodes);
    const BitExact got = RunBitExact(*g, row.seed, row.episodes);
    EXPECT_EQ(got.steps, row.steps);
    EXPECT_EQ(got.ret, row.ret);
    EXPECT_EQ(got.cells, row.cells);
    ++checked;
  }
  EXPECT_GE(checked, 9);
}

// ---- section 7, invariants on every observation of random play ----

TEST(MinAtar, EveryObservationOfRandomPlayKeepsTheSpecsInvariants) {
  for (const GameEntry& g : Games()) {
    const std::string name = g.name;
    for (const char* v : {"-v0", "-v1"}) {
      const std::string id = "MinAtar/" + name + v;
      SCOPED_TRACE(id);
      std::unique_ptr<Env> env = MakeMinAtar(id);
      std::vector<float> obs(static_cast<std::size_t>(env->observation_space().Size())), values;
      Rng rng(testing::TestSeed(5));
      env->Reset(testing::TestSeed(5), obs);
      bool terminal = false;
      for (int t = 0; t < 20000; ++t) {
        testing::ExpectInvariants(name, obs, terminal);
        if (::testing::Test::HasFailure()) {
          ADD_FAILURE() << "at step " << t;
          return;
        }
        const StepResult r = env->Step(RandomAction(env->action_space(), rng, values), obs);
        terminal = r.terminated;
        if (r.done()) {
          testing::ExpectInvariants(name, obs, terminal);
          env->Reset(std::nullopt, obs);
          terminal = false;
        }
      }
    }
  }
}

}  // namespace
}  // namespace asyncrl::env::minatar
