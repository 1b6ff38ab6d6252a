#include "asyncrl/algo/dqn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "asyncrl/env/pixels.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/io/config.h"
#include "asyncrl/nn/head.h"
#include "asyncrl/optim/param_server.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "algo/worker_test_util.h"
#include "nn/gradcheck.h"

namespace asyncrl::algo {
namespace {

using nn::testing::TestSeed;

// ---- targets ----

TEST(DqnTargets, VanillaAndDoubleDifferWhereTheNetworksDisagree) {
  // two next states, two actions. s'_0: the online net prefers action 0, the target net
  // values action 1 more; s'_1: both agree on action 1.
  nn::Matrix q_online(2, 2), q_target(2, 2);
  q_online << 2.0f, 0.0f,  //
      1.0f, 5.0f;
  q_target << 1.0f, 4.0f,  //
      3.0f, 6.0f;
  std::vector<float> vanilla(2), dbl(2), sarsa(2);
  BootstrapValues(DqnTarget::kMax, q_target, q_online, {}, vanilla);
  BootstrapValues(DqnTarget::kDouble, q_target, q_online, {}, dbl);
  const std::vector<int> taken = {0, 0};
  BootstrapValues(DqnTarget::kSarsa, q_target, q_online, taken, sarsa);
  EXPECT_EQ(vanilla, (std::vector<float>{3.0f, 6.0f}));  // max_a Q-(s', a)
  EXPECT_EQ(dbl, (std::vector<float>{1.0f, 6.0f}));      // Q-(s', argmax_a Q(s', a))
  EXPECT_EQ(sarsa, (std::vector<float>{1.0f, 4.0f}));    // Q-(s', a')
  // y = r + gamma b with r = 1, gamma 0.9: 3.7 (vanilla) against 1.9 (Double) for s'_0
  EXPECT_FLOAT_EQ(1.0f + 0.9f * vanilla[0], 3.7f);
  EXPECT_FLOAT_EQ(1.0f + 0.9f * dbl[0], 1.9f);
}

TEST(DqnTargets, ForwardViewNStepTargets) {
  // r = 1, 2, 3; b(s_1..s_3) = 10, 20, 30; gamma 0.5
  const std::vector<float> r = {1, 2, 3}, b = {10, 20, 30};
  std::vector<float> y(3);
  NStepTargets(r, b, 1, 0.5, y);  // one-step: r_i + gamma b(s_{i+1})
  EXPECT_EQ(y, (std::vector<float>{6.0f, 12.0f, 18.0f}));
  NStepTargets(r, b, 2, 0.5, y);  // y0 = 1 + 0.5*2 + 0.25*20 = 7, y1 = 2 + 1.5 + 7.5 = 11, y2 = 3 + 15 = 18
  EXPECT_EQ(y, (std::vector<float>{7.0f, 11.0f, 18.0f}));
  NStepTargets(r, b, 5, 0.5, y);  // to the rollout end: 1 + 1 + 0.75 + 0.125*30 = 6.5, 2 + 1.5 + 7.5 = 11, 18
  EXPECT_EQ(y, (std::vector<float>{6.5f, 11.0f, 18.0f}));
  // a terminated rollout end: the caller zeroes b(s_T)
  const std::vector<float> bt = {10, 20, 0};
  NStepTargets(r, bt, 5, 0.5, y);
  EXPECT_EQ(y, (std::vector<float>{2.75f, 3.5f, 3.0f}));
}

// ---- losses ----

TEST(DqnLoss, HuberGradientIsTheErrorInsideDeltaAndItsSignOutside) {
  // q(a, j) - y_j = 0.5, 3, -3 (delta 1): loss 0.125, 2.5, 2.5; gradient 0.5, 1, -1
  nn::Matrix q(2, 4);
  q << 2.5f, 0.0f, 0.0f, 9.0f,  //
      7.0f, 5.0f, -1.0f, 9.0f;
  const std::vector<int> actions = {0, 1, 1};
  const std::vector<float> targets = {2.0f, 2.0f, 2.0f};
  std::vector<float> td(3);
  nn::Matrix grad;
  LossStats s = TdLossAndGrad(q, actions, targets, {}, DqnLoss::kHuber, 1.0, 1.0, grad, td);
  EXPECT_EQ(td, (std::vector<float>{0.5f, 3.0f, -3.0f}));
  EXPECT_FLOAT_EQ(s.value_loss, 0.125 + 2.5 + 2.5);
  EXPECT_EQ(s.samples, 3);
  nn::Matrix expect = nn::Matrix::Zero(2, 4);
  expect(0, 0) = 0.5f;
  expect(1, 1) = 1.0f;
  expect(1, 2) = -1.0f;
  EXPECT_TRUE(grad == expect) << grad;
  // importance weights and the 1/B scale multiply the gradient; the loss is weighted
  const std::vector<float> w = {1.0f, 0.5f, 0.25f};
  s = TdLossAndGrad(q, actions, targets, w, DqnLoss::kHuber, 1.0, 1.0 / 3.0, grad, td);
  EXPECT_FLOAT_EQ(s.value_loss, 0.125 + 1.25 + 0.625);
  EXPECT_FLOAT_EQ(grad(0, 0), 0.5f / 3.0f);
  EXPECT_FLOAT_EQ(grad(1, 1), 0.5f / 3.0f);
  EXPECT_FLOAT_EQ(grad(1, 2), -0.25f / 3.0f);
  // a wider delta keeps |error| 3 quadratic; MSE is 0.5 x^2 with gradient x
  s = TdLossAndGrad(q, actions, targets, {}, DqnLoss::kHuber, 5.0, 1.0, grad, td);
  EXPECT_FLOAT_EQ(grad(1, 1), 3.0f);
  s = TdLossAndGrad(q, actions, targets, {}, DqnLoss::kMse, 1.0, 1.0, grad, td);
  EXPECT_FLOAT_EQ(s.value_loss, 0.125 + 4.5 + 4.5);
  EXPECT_FLOAT_EQ(grad(1, 2), -3.0f);
}

// ---- the dueling head ----

TEST(DqnDueling, AggregationIsValuePlusCentredAdvantages) {
  // one input x = 1, W = [adv 1, 2, 6; v 10], b = 0: Q = 10 + (1, 2, 6) - 3 = (8, 9, 13)
  nn::Head head(nn::HeadKind::kDuelingQ, 1, 3);
  std::vector<float> params(head.num_params()), grads(head.num_params());
  head.Bind(params.data(), grads.data());
  head.weight() << 1.0f, 2.0f, 6.0f, 10.0f;
  head.bias().setZero();
  nn::Matrix x(1, 1);
  x << 1.0f;
  const nn::Matrix q = head.Forward(nn::View(x));
  EXPECT_EQ(q(0, 0), 8.0f);
  EXPECT_EQ(q(1, 0), 9.0f);
  EXPECT_EQ(q(2, 0), 13.0f);
  // d q_a / d v = 1 for every a; d q_0 / d adv = (1 - 1/3, -1/3, -1/3)
  nn::Matrix g = nn::Matrix::Zero(3, 1);
  g(0, 0) = 1.0f;
  head.Backward(nn::View(g), false);
  EXPECT_FLOAT_EQ(grads[0], 2.0f / 3.0f);
  EXPECT_FLOAT_EQ(grads[1], -1.0f / 3.0f);
  EXPECT_FLOAT_EQ(grads[2], -1.0f / 3.0f);
  EXPECT_FLOAT_EQ(grads[3], 1.0f);
}

TEST(DqnDueling, TdGradientThroughADuelingModelMatchesFiniteDifferences) {
  const uint64_t seed = TestSeed(61);
  nn::ModelSpec spec;
  spec.hidden = {6};
  spec.activation = "tanh";  // smooth: no ReLU kinks
  spec.head = nn::HeadKind::kDuelingQ;
  spec.policy_gain = 1.0f;
  nn::Model model(spec, nn::Shape{{3}}, 3);
  model.Init(seed);
  Rng rng(seed);
  const nn::Matrix obs = nn::testing::RandomNormal(3, 4, rng);
  const std::vector<int> actions = {0, 2, 1, 2};
  const std::vector<float> targets = {0.3f, -0.4f, 1.5f, 2.5f};  // errors below and above delta 1
  std::vector<float> td(4);
  nn::Matrix grad_out;
  TdLossAndGrad(model.Forward(obs), actions, targets, {}, DqnLoss::kHuber, 1.0, 0.25, grad_out, td);
  model.ZeroGrads();
  model.Backward(grad_out);
  const std::vector<float> analytic(model.grads(), model.grads() + model.num_params());
  const auto loss = [&] {
    nn::Matrix g;
    std::vector<float> e(4);
    return 0.25 * TdLossAndGrad(model.Forward(obs), actions, targets, {}, DqnLoss::kHuber, 1.0, 0.25, g, e).value_loss;
  };
  nn::testing::GradCheckOptions opt;
  opt.step = 1e-3;  // small enough that no |error| crosses delta
  const auto r =
      nn::testing::CheckGradient("dueling td", model.params(), model.num_params(), analytic.data(), loss, opt);
  EXPECT_TRUE(r.ok) << r.Summary();
}

// ---- exploration ----

TEST(DqnExploration, LinearScheduleFromStartToEnd) {
  EXPECT_DOUBLE_EQ(LinearSchedule(1.0, 0.1, 1000, 0), 1.0);
  EXPECT_DOUBLE_EQ(LinearSchedule(1.0, 0.1, 1000, 500), 0.55);
  EXPECT_DOUBLE_EQ(LinearSchedule(1.0, 0.1, 1000, 1000), 0.1);
  EXPECT_DOUBLE_EQ(LinearSchedule(1.0, 0.1, 1000, 5000), 0.1);
  EXPECT_DOUBLE_EQ(LinearSchedule(1.0, 0.1, 0, 0), 0.1);
}

TEST(DqnExploration, PerThreadFinalEpsilonDraw) {
  const uint64_t seed = TestSeed(2016);
  Rng rng(seed);
  std::map<double, int> counts;
  const int n = 60000;
  for (int i = 0; i < n; ++i) ++counts[DrawFinalEpsilon(rng)];
  ASSERT_EQ(counts.size(), 3u);  // only 0.1, 0.01, 0.5
  const std::map<double, double> p = {{0.1, 0.4}, {0.01, 0.3}, {0.5, 0.3}};
  for (const auto& [eps, prob] : p) {
    ASSERT_TRUE(counts.count(eps)) << eps;
    EXPECT_NEAR(counts[eps] / double(n), prob, 5.0 * std::sqrt(prob * (1 - prob) / n)) << "epsilon " << eps;
  }
}

TEST(DqnExploration, SixteenWorkersDrawTheirOwnFinalEpsilonDeterministically) {
  io::Config c;
  c.algo = "async_q";
  c.dqn.epsilon_draw = true;
  c.model.hidden = {8};
  c.runtime.seed = 4;
  const nn::ModelSpec spec = runtime::MakeModelSpec(c, runtime::MakeEnv(c)->action_space());
  std::map<double, int> seen;
  std::vector<double> first;
  for (int i = 0; i < 16; ++i) {
    auto w = runtime::MakeWorker(c, spec, i);
    const double e = dynamic_cast<DqnWorker&>(*w).final_epsilon();
    ++seen[e];
    first.push_back(e);
  }
  EXPECT_GE(seen.size(), 2u);  // 16 draws all alike: probability 0.4^16 + 2 * 0.3^16 ~ 4e-7
  for (const auto& [e, n] : seen) EXPECT_TRUE(e == 0.1 || e == 0.01 || e == 0.5) << e;
  for (int i = 0; i < 16; ++i) {
    auto w = runtime::MakeWorker(c, spec, i);
    EXPECT_EQ(dynamic_cast<DqnWorker&>(*w).final_epsilon(), first[i]);
  }
  c.dqn.epsilon_draw = false;
  c.dqn.epsilon_final = 0.02;
  auto fixed = runtime::MakeWorker(c, spec, 3);
  EXPECT_EQ(dynamic_cast<DqnWorker&>(*fixed).final_epsilon(), 0.02);
  EXPECT_DOUBLE_EQ(dynamic_cast<DqnWorker&>(*fixed).Epsilon(0), 1.0);
}

// ez-greedy (Dabney et al. 2021): the duration distribution P(n) = n^-mu / sum_{k<=N} k^-mu.
TEST(DqnExploration, ZetaCdfIsTheTruncatedZetaDistribution) {
  const std::vector<double> cdf = ZetaCdf(2.0, 3);
  const double z = 1.0 + 0.25 + 1.0 / 9.0;
  ASSERT_EQ(cdf.size(), 3u);
  EXPECT_NEAR(cdf[0], 1.0 / z, 1e-12);
  EXPECT_NEAR(cdf[1], 1.25 / z, 1e-12);
  EXPECT_EQ(cdf[2], 1.0);
  EXPECT_EQ(SampleDuration(cdf, 0.0), 1);
  EXPECT_EQ(SampleDuration(cdf, cdf[0] * (1 - 1e-12)), 1);
  EXPECT_EQ(SampleDuration(cdf, cdf[0]), 2);
  EXPECT_EQ(SampleDuration(cdf, cdf[1]), 3);
  EXPECT_EQ(SampleDuration(cdf, 1.0 - 1e-16), 3);
  EXPECT_EQ(SampleDuration(ZetaCdf(0.5, 1), 0.7), 1);
  EXPECT_THROW(ZetaCdf(0.0, 3), InputError);
  EXPECT_THROW(ZetaCdf(2.0, 0), InputError);
}

// ---- target networks ----

TEST(DqnTargetNetwork, HardCopyEveryTargetUpdateSteps) {
  io::Config c;
  c.algo = "dqn";
  c.dqn.target_update = 100;
  const optim::AuxOptions aux = runtime::AuxFor(c);
  EXPECT_EQ(aux.kind, optim::AuxOptions::Kind::kPeriodicCopy);
  EXPECT_EQ(aux.period, 100);
  EXPECT_EQ(aux.name, "target");
  optim::ParamServer server(2, {});
  const float theta0[2] = {1.0f, 2.0f};
  server.Initialise(theta0);
  server.EnableAux(aux);
  const float grad[2] = {1.0f, -1.0f};
  float target[2];
  server.Apply(grad, 0.1f);
  server.UpdateAux(0, 60);  // T 0 -> 60: no multiple of 100 passed
  server.SyncAux(target);
  EXPECT_EQ(target[0], 1.0f);
  EXPECT_EQ(target[1], 2.0f);
  server.Apply(grad, 0.1f);
  server.UpdateAux(60, 120);  // passes 100: copy
  server.SyncAux(target);
  EXPECT_EQ(target[0], server.params()[0]);
  EXPECT_EQ(target[1], server.params()[1]);
  EXPECT_NE(target[0], 1.0f);
}

TEST(DqnTargetNetwork, SoftUpdateAfterEveryUpdate) {
  io::Config c;
  c.algo = "async_q";
  c.dqn.tau = 0.25;
  const optim::AuxOptions aux = runtime::AuxFor(c);
  EXPECT_EQ(aux.kind, optim::AuxOptions::Kind::kAverage);
  EXPECT_DOUBLE_EQ(aux.alpha, 0.75);
  optim::ParamServer server(1, {});
  const float theta0[1] = {4.0f};
  server.Initialise(theta0);
  server.EnableAux(aux);
  server.params()[0] = 8.0f;  // as if an update moved theta
  server.UpdateAux(0, 5);     // target = 0.75 * 4 + 0.25 * 8 = 5
  float target[1];
  server.SyncAux(target);
  EXPECT_FLOAT_EQ(target[0], 5.0f);
  server.UpdateAux(5, 10);  // 0.75 * 5 + 0.25 * 8 = 5.75
  server.SyncAux(target);
  EXPECT_FLOAT_EQ(target[0], 5.75f);
}

// ---- the worker ----


using test_util::RecordingContext;
using test_util::ScriptedEnv;

nn::ModelSpec SmallQ(nn::HeadKind head = nn::HeadKind::kQ) {
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.head = head;
  spec.policy_gain = 1.0f;  // clearly non-zero Q values
  return spec;
}

std::vector<float> Params(nn::Model& m) { return {m.params(), m.params() + m.num_params()}; }

// Replay mode with a 64-entry replay, for scripted episodes of a few steps.
DqnOptions SmallReplay(int64_t replay_start, int batch_size, int update_every) {
  DqnOptions o;
  o.replay_capacity = 64;
  o.replay_start = replay_start;
  o.batch_size = batch_size;
  o.update_every = update_every;
  return o;
}

class DqnAsyncEnds : public ::testing::TestWithParam<bool> {};

// One-step async Q over a 3-step episode (t_max 5 > 3): y_i = 1 + gamma max Q(s_{i+1}),
// except a terminated s_3, which bootstraps 0.
TEST_P(DqnAsyncEnds, OneStepTargetsBootstrapOnlyWhenTruncated) {
  const bool terminate = GetParam();
  DqnOptions o;
  o.replay = false;
  o.gamma = 0.9;
  o.loss = DqnLoss::kMse;
  o.epsilon_start = o.epsilon_final = 0.0;  // greedy
  DqnWorker worker(o, SmallQ(), std::make_unique<ScriptedEnv>(3, terminate), 1, 2);
  worker.model().Init(3);
  RecordingContext ctx(Params(worker.model()));
  worker.RunIteration(ctx);
  ASSERT_EQ(ctx.steps, (std::vector<int64_t>{3}));
  ASSERT_EQ(ctx.episodes.size(), 1u);
  nn::Matrix obs(2, 4);
  for (int t = 0; t < 4; ++t) obs.col(t) << 0.1f * t, 1.0f;
  const nn::Matrix q = worker.model().Forward(obs);
  double loss = 0.0;
  for (int i = 0; i < 3; ++i) {
    int a;
    const float greedy = q.col(i).maxCoeff(&a);
    // max by hand: GCC 12 warns falsely inside Eigen's AVX-512 maxCoeff here
    float next_max = q(0, i + 1);
    for (int r = 1; r < q.rows(); ++r) next_max = std::max(next_max, q(r, i + 1));
    const double b = (i == 2 && terminate) ? 0.0 : next_max;
    const double e = greedy - (1.0 + 0.9 * b);
    loss += 0.5 * e * e;
  }
  EXPECT_NEAR(ctx.value_losses[0], loss, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(EndKinds, DqnAsyncEnds, ::testing::Values(true, false), [](const auto& info) {
  return info.param ? std::string("Terminated") : std::string("Truncated");
});

TEST(DqnWorker, AsyncRolloutsAreCutAtTmax) {
  DqnOptions o;
  o.replay = false;
  o.t_max = 2;
  o.n_step = 5;
  DqnWorker worker(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  worker.model().Init(4);
  RecordingContext ctx(Params(worker.model()));
  for (int i = 0; i < 3; ++i) worker.RunIteration(ctx);
  EXPECT_EQ(ctx.steps, (std::vector<int64_t>{2, 2, 1}));
  EXPECT_EQ(ctx.aux_syncs, 3);
  EXPECT_EQ(ctx.episodes.size(), 1u);
}

TEST(DqnWorker, ReplayWarmsUpThenUpdatesEveryUpdateEverySteps) {
  const DqnOptions o = SmallReplay(10, 4, 2);
  DqnWorker worker(o, SmallQ(nn::HeadKind::kDuelingQ), std::make_unique<ScriptedEnv>(7, true), 1, 2);
  worker.model().Init(5);
  RecordingContext ctx(Params(worker.model()));
  for (int i = 0; i < 8; ++i) worker.RunIteration(ctx);
  // after 4 iterations (8 steps, one episode end) the replay holds 8 transitions: the
  // steps go to AddSteps; the fifth brings it to 10 and each iteration from there submits
  EXPECT_EQ(ctx.added, (std::vector<int64_t>{2, 2, 2, 2}));
  EXPECT_EQ(ctx.steps, (std::vector<int64_t>{2, 2, 2, 2}));
  EXPECT_EQ(ctx.t, 16);
  EXPECT_EQ(ctx.aux_syncs, 4);
  EXPECT_EQ(ctx.episodes.size(), 2u);  // 16 steps of 7-step episodes
  for (double l : ctx.value_losses) EXPECT_TRUE(std::isfinite(l));
}

// Two workers of one seed; one is saved after k iterations and restored into a third,
// fresh worker: from there it submits exactly what the uninterrupted one does.
void ExpectRestoredWorkerContinuesExactly(DqnOptions o, nn::HeadKind head) {
  const auto make = [&] {
    auto w = std::make_unique<DqnWorker>(o, SmallQ(head), std::make_unique<ScriptedEnv>(9, false), 11, 12);
    w->model().Init(6);
    return w;
  };
  auto a = make();
  const std::vector<float> params = Params(a->model());
  RecordingContext ca(params), cb(params);
  for (int i = 0; i < 25; ++i) a->RunIteration(ca);
  auto b = make();
  test_util::RestoreState(*b, test_util::SavedState(*a));
  cb.t = ca.t;
  const size_t before = ca.grads.size();
  for (int i = 0; i < 25; ++i) {
    a->RunIteration(ca);
    b->RunIteration(cb);
  }
  ASSERT_GT(ca.grads.size(), before);
  ASSERT_EQ(cb.grads.size(), ca.grads.size() - before);
  for (size_t i = 0; i < cb.grads.size(); ++i) EXPECT_EQ(cb.grads[i], ca.grads[before + i]) << "gradient " << i;
  EXPECT_EQ(cb.t, ca.t);
}

TEST(DqnWorker, RestoredReplayWorkerContinuesExactly) {
  DqnOptions o;
  o.replay_capacity = 40;  // wraps around during the test
  o.replay_start = 8;
  o.batch_size = 4;
  o.update_every = 1;
  o.n_step = 3;
  o.target = DqnTarget::kDouble;
  o.prioritized = true;
  o.priority_beta_steps = 100;
  o.epsilon_steps = 30;
  ExpectRestoredWorkerContinuesExactly(o, nn::HeadKind::kDuelingQ);
}

TEST(DqnWorker, RestoredAsyncSarsaWorkerContinuesExactly) {
  DqnOptions o;
  o.replay = false;
  o.t_max = 4;  // the 9-step episodes end mid-rollout; Sarsa's chosen next action is carried
  o.target = DqnTarget::kSarsa;
  o.epsilon_steps = 30;
  o.epsilon_final = 0.3;
  ExpectRestoredWorkerContinuesExactly(o, nn::HeadKind::kQ);
}

// The env's received discrete actions, recorded in `log` (owned by the test).
class ActionLogEnv : public ScriptedEnv {
 public:
  ActionLogEnv(int length, std::vector<int>& log) : ScriptedEnv(length, false), log_(log) {}
  env::StepResult Step(const env::Action& a, std::span<float> obs) override {
    log_.push_back(a.index);
    return ScriptedEnv::Step(a, obs);
  }

 private:
  std::vector<int>& log_;
};

// The actions of an always-exploring (epsilon 1) async Q worker over `steps` env steps.
std::vector<int> ExploringActions(bool ez, double mu, int64_t max_n, int episode_length, int steps) {
  DqnOptions o;
  o.replay = false;
  o.epsilon_start = o.epsilon_final = 1.0;
  o.ez_greedy = ez;
  o.ez_mu = mu;
  o.ez_max_duration = max_n;
  std::vector<int> log;
  DqnWorker worker(o, SmallQ(), std::make_unique<ActionLogEnv>(episode_length, log), 1, TestSeed(21));
  worker.model().Init(1);
  RecordingContext ctx(Params(worker.model()));
  while (static_cast<int>(log.size()) < steps) worker.RunIteration(ctx);
  return log;
}

double MeanRunLength(const std::vector<int>& a) {
  int runs = 1;
  for (size_t i = 1; i < a.size(); ++i) runs += a[i] != a[i - 1];
  return static_cast<double>(a.size()) / runs;
}

// With 2 actions a run of one action is a geometric number (mean 2) of holds, so its mean
// length is 2 E[n]: E[n] = sum n^(1-mu) / sum n^-mu over 1..N; plain epsilon-greedy: 2.
TEST(DqnExploration, EzGreedyHoldsARandomActionForZetaDistributedDurations) {
  const int steps = 40000;
  double num = 0.0, den = 0.0;
  for (int n = 1; n <= 20; ++n) {
    num += std::pow(n, -1.0);
    den += std::pow(n, -2.0);
  }
  const double expected = 2.0 * num / den;  // ~4.51
  EXPECT_NEAR(MeanRunLength(ExploringActions(true, 2.0, 20, 1000000, steps)), expected, 0.25);
  EXPECT_NEAR(MeanRunLength(ExploringActions(false, 2.0, 20, 1000000, steps)), 2.0, 0.1);
  // mu -> infinity: every hold is one step, plain epsilon-greedy again
  EXPECT_NEAR(MeanRunLength(ExploringActions(true, 60.0, 20, 1000000, steps)), 2.0, 0.1);
}

// Holds of ~500 steps over 3-step episodes: each episode plays one action throughout, and
// the next episode's first action is a fresh draw (the same as the last one with
// probability 1/2), not the carried-over hold.
TEST(DqnExploration, EzGreedyHoldEndsWithTheEpisode) {
  const std::vector<int> a = ExploringActions(true, 0.01, 1000, 3, 3 * 2000);
  int uniform = 0, same_as_before = 0;
  for (size_t e = 0; e + 3 <= a.size(); e += 3) {
    uniform += a[e] == a[e + 1] && a[e + 1] == a[e + 2];
    if (e > 0) same_as_before += a[e] == a[e - 1];
  }
  EXPECT_GT(uniform, 1990);  // a hold shorter than 3 steps: P(n <= 2) < 0.3%
  EXPECT_NEAR(same_as_before / 1999.0, 0.5, 0.06);
}

TEST(DqnExploration, EzGreedyIsValidatedWhenTheWorkerIsBuilt) {
  DqnOptions o;
  o.ez_greedy = true;
  o.ez_mu = -1.0;
  EXPECT_THROW(DqnWorker(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2), InputError);
}

// ez-greedy's held action and the steps left of it are part of the state: a worker saved in
// the middle of a hold goes on holding it (holds of up to 40 steps, epsilon 0.5).
TEST(DqnWorker, RestoredEzGreedyWorkersContinueExactly) {
  DqnOptions o = SmallReplay(8, 4, 1);
  o.replay_capacity = 40;  // wraps around during the test
  o.epsilon_start = o.epsilon_final = 0.5;
  o.ez_greedy = true;
  o.ez_mu = 1.2;
  o.ez_max_duration = 40;
  ExpectRestoredWorkerContinuesExactly(o, nn::HeadKind::kQ);
  o.replay = false;
  o.t_max = 4;
  o.target = DqnTarget::kSarsa;
  ExpectRestoredWorkerContinuesExactly(o, nn::HeadKind::kQ);
}

TEST(DqnWorker, StateWithoutTheReplayRestoresAnEmptyReplay) {
  DqnOptions o = SmallReplay(4, 2, 1);
  o.include_replay = false;
  DqnWorker a(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  a.model().Init(1);
  RecordingContext ctx(Params(a.model()));
  for (int i = 0; i < 12; ++i) a.RunIteration(ctx);  // 12 steps: mid-episode (5-step episodes)
  ASSERT_GT(a.transition_replay()->sampleable(), 0);
  ByteWriter w;
  a.SaveState(w);
  const std::vector<uint8_t> bytes = w.Take();
  DqnWorker b(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  ByteReader r(bytes, "dqn state");
  b.RestoreState(r);
  r.ExpectEnd();
  EXPECT_EQ(b.transition_replay()->written(), 0);
  EXPECT_FALSE(b.transition_replay()->in_episode());  // records from the next episode start
  RecordingContext cb(Params(a.model()));
  for (int i = 0; i < 3; ++i) b.RunIteration(cb);  // ends the episode at step 15, starts the next
  EXPECT_TRUE(b.transition_replay()->in_episode());
  EXPECT_EQ(b.transition_replay()->written(), 1);
  EXPECT_EQ(cb.added.size(), 3u);  // warming up again
  // the bytes of a replay worker do not restore into an async one
  DqnOptions async = o;
  async.replay = false;
  DqnWorker c(async, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  ByteReader rc(bytes, "dqn state");
  EXPECT_THROW(c.RestoreState(rc), InputError);
}

// A WorkerContext over a real ParamServer, calling it as the runtime's worker slot does:
// an applied gradient advances the counters, applies and updates the target; steps
// without one (the replay warm-up) go to AddSteps.
class ServerContext : public WorkerContext {
 public:
  explicit ServerContext(optim::ParamServer& server) : server_(server) {}
  void SyncParams(float* dst) override { server_.Sync(dst); }
  void SyncAux(float* dst) override { server_.SyncAux(dst); }
  bool SubmitGradient(float* grad, int64_t env_steps, const LossStats&) override {
    const int64_t t = server_.AddUpdate(env_steps);
    server_.Apply(grad, 1e-2f);
    server_.UpdateAux(t - env_steps, t);
    return true;
  }
  void AddSteps(int64_t env_steps) override { server_.AddSteps(env_steps); }
  void EpisodeFinished(double, int64_t) override {}
  int64_t GlobalSteps() override { return server_.global_steps(); }

 private:
  optim::ParamServer& server_;
};

// Two DQN workers on one server, target copied every 100 steps. Worker 0 learns from T = 8
// on; worker 1 is still warming up its replay when its steps take T past 100. The target
// must be copied there, not a period later.
TEST(DqnTargetNetwork, CopiedWhenAWarmingUpWorkerPassesTheMultiple) {
  const DqnOptions learner = SmallReplay(8, 4, 1), warming = SmallReplay(1000, 4, 30);
  DqnWorker w0(learner, SmallQ(), std::make_unique<ScriptedEnv>(9, true), 1, 2);
  DqnWorker w1(warming, SmallQ(), std::make_unique<ScriptedEnv>(9, true), 3, 4);
  w0.model().Init(7);
  io::Config c;
  c.algo = "dqn";
  c.dqn.target_update = 100;
  optim::ParamServer server(w0.num_params(), {});
  server.EnableAux(runtime::AuxFor(c));
  server.Initialise(w0.model().params());
  ServerContext ctx0(server), ctx1(server);
  for (int i = 0; i < 80; ++i) w0.RunIteration(ctx0);  // T 0 -> 80, an update per step after the first 8
  std::vector<float> target(server.size()), theta(server.size());
  server.SyncAux(target.data());
  server.Sync(theta.data());
  ASSERT_NE(theta, target) << "the learner's updates moved theta";
  w1.RunIteration(ctx1);  // 30 warm-up steps: T 80 -> 110
  ASSERT_EQ(server.global_steps(), 110);
  ASSERT_GT(server.updates(), 60);
  server.SyncAux(target.data());
  EXPECT_EQ(target, theta) << "the target was not copied when T passed 100";
}

// dqn.anneal_from: learning counts the epsilon schedule from the global step of the
// worker's first step after its warm-up (T = 10 here: see the test above), start from
// T = 0; the learning start survives SaveState / RestoreState.
TEST(DqnExploration, AnnealFromLearningCountsFromTheEndOfTheWarmUp) {
  io::Config c;
  c.algo = "dqn";
  c.model.hidden = {8};
  c.dqn.epsilon_steps = 100;
  const nn::ModelSpec spec = runtime::MakeModelSpec(c, runtime::MakeEnv(c)->action_space());
  c.dqn.anneal_from = "learning";
  EXPECT_DOUBLE_EQ(dynamic_cast<DqnWorker&>(*runtime::MakeWorker(c, spec, 0)).Epsilon(40), 1.0);
  c.dqn.anneal_from = "start";
  EXPECT_DOUBLE_EQ(dynamic_cast<DqnWorker&>(*runtime::MakeWorker(c, spec, 0)).Epsilon(40), 1.0 - 0.9 * 0.4);
  DqnOptions o = SmallReplay(10, 4, 2);
  o.epsilon_start = 1.0;
  o.epsilon_final = 0.1;
  o.epsilon_steps = 100;
  DqnOptions from_start = o;
  o.anneal_from_learning = true;
  DqnWorker worker(o, SmallQ(), std::make_unique<ScriptedEnv>(7, true), 1, 2);
  DqnWorker other(from_start, SmallQ(), std::make_unique<ScriptedEnv>(7, true), 1, 2);
  worker.model().Init(5);
  RecordingContext ctx(Params(worker.model()));
  EXPECT_EQ(worker.learning_start(), -1);
  EXPECT_DOUBLE_EQ(worker.Epsilon(40), 1.0);  // still warming up: the schedule has not begun
  for (int i = 0; i < 5; ++i) worker.RunIteration(ctx);
  EXPECT_EQ(worker.learning_start(), -1);
  worker.RunIteration(ctx);
  ASSERT_EQ(worker.learning_start(), 10);
  EXPECT_DOUBLE_EQ(worker.Epsilon(10), 1.0);
  EXPECT_DOUBLE_EQ(worker.Epsilon(60), 0.55);  // 50 of 100 steps into the schedule
  EXPECT_DOUBLE_EQ(other.Epsilon(60), 1.0 - 0.9 * 0.6);
  EXPECT_DOUBLE_EQ(worker.Epsilon(110), 0.1);
  DqnWorker restored(o, SmallQ(), std::make_unique<ScriptedEnv>(7, true), 1, 2);
  test_util::RestoreState(restored, test_util::SavedState(worker));
  EXPECT_EQ(restored.learning_start(), 10);
  EXPECT_DOUBLE_EQ(restored.Epsilon(60), 0.55);
}

// A version-1 state (before the learning start was kept) still restores, its learning start
// unknown (-1); a newer version is refused. Without the replay in the state, its last
// bytes are u8 recording, u8 has replay, u8 replay included, after the i64 learning start
// and (version 3) the i32 action and i64 steps left of the ez-greedy hold.
TEST(DqnWorker, RestoresAVersionOneStateWithoutTheLearningStart) {
  DqnOptions o = SmallReplay(4, 2, 1);
  o.include_replay = false;
  o.anneal_from_learning = true;
  DqnWorker a(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  a.model().Init(1);
  RecordingContext ctx(Params(a.model()));
  for (int i = 0; i < 12; ++i) a.RunIteration(ctx);
  ASSERT_GT(a.learning_start(), 0);
  std::vector<uint8_t> v1 = test_util::SavedState(a);
  ASSERT_EQ(v1[0], 3u);  // u32 version, little-endian
  std::vector<uint8_t> v2 = v1;
  v1[0] = 1;
  v1.erase(v1.end() - 23, v1.end() - 3);
  DqnWorker b(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  test_util::RestoreState(b, v1);
  EXPECT_EQ(b.learning_start(), -1);
  // version 2: the learning start, no hold
  v2[0] = 2;
  v2.erase(v2.end() - 15, v2.end() - 3);
  DqnWorker c(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  test_util::RestoreState(c, v2);
  EXPECT_EQ(c.learning_start(), a.learning_start());
  EXPECT_EQ(c.hold_left(), 0);
  std::vector<uint8_t> v4 = test_util::SavedState(a);
  v4[0] = 4;
  ByteReader r(v4, "dqn state");
  EXPECT_THROW(b.RestoreState(r), InputError);
}

TEST(DqnWorker, RejectsContinuousActionsAndPolicyHeads) {
  DqnOptions o;
  EXPECT_THROW(DqnWorker(o, SmallQ(), env::Make("LunarLanderContinuous-v3"), 1, 2), InputError);
  nn::ModelSpec pv = SmallQ();
  pv.head = nn::HeadKind::kPolicyValue;
  EXPECT_THROW(DqnWorker(o, pv, std::make_unique<ScriptedEnv>(5, true), 1, 2), InputError);
  o.target = DqnTarget::kSarsa;  // replay + Sarsa
  EXPECT_THROW(DqnWorker(o, SmallQ(), std::make_unique<ScriptedEnv>(5, true), 1, 2), InputError);
}

// Pixel observations go into the replay as one uint8 frame per step and come back as the
// env's own frame stacks, bit for bit.
TEST(DqnReplayPixels, StackedFramesMatchTheEnvsObservations) {
  env::PixelOptions p;
  p.size = 24;
  p.frame_stack = 4;
  p.noop_max = 0;
  p.action_repeat = 2;
  auto env = env::MakePixelEnv("CartPole-v1", p);
  const int obs_size = env->observation_space().Size();
  ASSERT_EQ(obs_size, 4 * 24 * 24);
  replay::TransitionReplayOptions o;
  o.capacity = 200;
  o.frame_size = 24 * 24;
  o.stack = 4;
  o.quantized = true;
  replay::TransitionReplay replay(o);
  std::vector<std::vector<float>> seen;
  std::vector<float> obs(obs_size);
  env->Reset(5, obs);
  replay.BeginEpisode(obs);
  seen.push_back(obs);
  Rng rng(3);
  for (int t = 0; t < 60; ++t) {
    env::Action a;
    a.index = static_cast<int>(rng.Below(2));
    const env::StepResult res = env->Step(a, obs);
    replay.Add(a.index, static_cast<float>(res.reward), res.terminated, res.truncated, obs);
    seen.push_back(obs);
    if (res.done()) {
      env->Reset(std::nullopt, obs);
      replay.BeginEpisode(obs);
      seen.push_back(obs);
    }
  }
  std::vector<float> out(obs_size);
  for (size_t j = 0; j < seen.size(); ++j) {
    replay.Observation(static_cast<int64_t>(j), out);
    ASSERT_EQ(out, seen[j]) << "entry " << j;
  }
}

}  // namespace
}  // namespace asyncrl::algo
