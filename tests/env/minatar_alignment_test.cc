// MinAtar alignment (issue 20 item 2): for every registered MinAtar game, the random policy's
// mean return and mean episode length over 10,000 episodes (v0, sticky 0.1, ramping on, as
// registered) lie within 3 combined standard errors of minatar.md section 7's 10,000-episode
// measurement of the original. A game joins by being registered (minatar::Games()). Run alone
// with `ctest -R MinAtarAlignment` or `build/test_env --gtest_filter='MinAtarAlignment*'`.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "asyncrl/env/check.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/registry.h"
#include "env/env_test_util.h"

namespace asyncrl::env::minatar {
namespace {

struct Reference {
  double ret, ret_se, len, len_se;
};

// minatar.md section 7: environment seeded with 12345, the policy from its own stream
const std::map<std::string, Reference>& References() {
  static const std::map<std::string, Reference> kRefs = {
      {"Asterix", {0.491, 0.009, 70.1, 0.4}},       {"Breakout", {0.510, 0.007, 11.2, 0.1}},
      {"Freeway", {0.134, 0.004, 2501, 0.0}},       {"Seaquest", {0.103, 0.004, 30.6, 0.4}},
      {"SpaceInvaders", {2.886, 0.023, 51.4, 0.4}},
  };
  return kRefs;
}

struct Moments {
  double n = 0, sum = 0, sum2 = 0;
  void Add(double x) { n += 1, sum += x, sum2 += x * x; }
  double Mean() const { return sum / n; }
  double StdErr() const { return std::sqrt(std::max(0.0, sum2 / n - Mean() * Mean()) / (n - 1)); }
};

class MinAtarAlignment : public ::testing::TestWithParam<std::string> {};

TEST_P(MinAtarAlignment, RandomPolicyMatchesTheOriginalWithinThreeStandardErrors) {
  constexpr int kEpisodes = 10000;
  const std::string id = "MinAtar/" + GetParam() + "-v0";
  const Reference ref = References().at(GetParam());
  const std::unique_ptr<Env> env = Make(id);  // as registered: sticky 0.1, ramping on
  std::vector<float> obs(static_cast<std::size_t>(env->observation_space().Size())), values;
  const uint64_t seed = testing::TestSeed(12345);
  Rng policy(seed + 777);
  env->Reset(seed, obs);
  Moments ret, len;
  for (int e = 0; e < kEpisodes; ++e) {
    double g = 0;
    int steps = 0;
    for (bool done = false; !done;) {
      const StepResult r = env->Step(RandomAction(env->action_space(), policy, values), obs);
      g += r.reward, ++steps, done = r.done();
    }
    ret.Add(g), len.Add(steps);
    env->Reset(std::nullopt, obs);
  }
  const double ret_tol = 3 * std::hypot(ref.ret_se, ret.StdErr());
  const double len_tol = 3 * std::hypot(ref.len_se, len.StdErr());
  std::cout << id << ": return " << ret.Mean() << " +- " << ret.StdErr() << " (reference " << ref.ret << " +- "
            << ref.ret_se << "), length " << len.Mean() << " +- " << len.StdErr() << " (reference " << ref.len << " +- "
            << ref.len_se << ")\n";
  EXPECT_NEAR(ret.Mean(), ref.ret, ret_tol) << id << " mean return";
  if (ref.len_se == 0.0) {
    EXPECT_EQ(len.Mean(), ref.len) << id << " every episode lasts exactly " << ref.len << " steps";
  } else {
    EXPECT_NEAR(len.Mean(), ref.len, len_tol) << id << " mean length";
  }
}

std::vector<std::string> RegisteredGames() {
  std::vector<std::string> names;
  for (const GameEntry& g : Games()) names.emplace_back(g.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(Games, MinAtarAlignment, ::testing::ValuesIn(RegisteredGames()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
}  // namespace asyncrl::env::minatar
