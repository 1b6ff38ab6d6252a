#include "asyncrl/algo/a3c.h"

#include <gtest/gtest.h>

#include "algo/pg_reference.h"
#include "algo/worker_test_util.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/nn/functional.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::algo {
namespace {

TEST(NStepReturns, TerminatedRolloutDoesNotBootstrap) {
  // r = 1, 2, 3, terminal: R2 = 3, R1 = 2 + 0.9*3 = 4.7, R0 = 1 + 0.9*4.7 = 5.23
  std::vector<float> r = {1, 2, 3}, out(3);
  NStepReturns(r, 0.0, 0.9, out);
  EXPECT_FLOAT_EQ(out[2], 3.0f);
  EXPECT_FLOAT_EQ(out[1], 4.7f);
  EXPECT_FLOAT_EQ(out[0], 5.23f);
}

TEST(NStepReturns, TruncatedRolloutBootstrapsFromFinalValue) {
  // time limit after r = 1, 1 with V(s_T) = 10: R1 = 1 + 0.5*10 = 6, R0 = 1 + 0.5*6 = 4
  std::vector<float> r = {1, 1}, out(2);
  NStepReturns(r, 10.0, 0.5, out);
  EXPECT_FLOAT_EQ(out[1], 6.0f);
  EXPECT_FLOAT_EQ(out[0], 4.0f);
}

TEST(NStepReturns, MidEpisodeCutAtTmax) {
  // five rewards of 1, bootstrap V = 2, gamma 0.99: R_t = sum_{i<5-t} 0.99^i + 0.99^(5-t) * 2
  std::vector<float> r(5, 1.0f), out(5);
  NStepReturns(r, 2.0, 0.99, out);
  for (int t = 0; t < 5; ++t) {
    double expect = 0.0;
    for (int i = 0; i < 5 - t; ++i) expect += std::pow(0.99, i);
    expect += std::pow(0.99, 5 - t) * 2.0;
    EXPECT_NEAR(out[t], expect, 1e-5) << "t=" << t;
  }
}

// The A3C surrogate written out in double from its definition, with the advantage
// held constant in the policy term (as in the gradient of Algorithm S3).
double ReferenceLoss(const nn::Matrix& out, int A, const std::vector<int>& actions, const std::vector<float>& returns,
                     const std::vector<double>& adv_const, double beta, double cv) {
  double loss = 0.0;
  for (size_t t = 0; t < actions.size(); ++t) {
    double m = out(0, t);
    for (int i = 1; i < A; ++i) m = std::max(m, double(out(i, t)));
    double z = 0.0;
    for (int i = 0; i < A; ++i) z += std::exp(out(i, t) - m);
    const double lse = m + std::log(z);
    double h = 0.0;
    for (int i = 0; i < A; ++i) {
      const double lp = out(i, t) - lse;
      h -= std::exp(lp) * lp;
    }
    const double logp_a = out(actions[t], t) - lse;
    const double v = out(A, t);
    loss += -logp_a * adv_const[t] - beta * h + cv * (returns[t] - v) * (returns[t] - v);
  }
  return loss;
}

TEST(A3CLoss, GradientMatchesFiniteDifferences) {
  const uint64_t seed = 11;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  Rng rng(seed);
  const int A = 3, T = 4;
  nn::Matrix out(A + 1, T + 1);  // one extra (bootstrap) column gets no gradient
  for (int i = 0; i < out.size(); ++i) out.data()[i] = static_cast<float>(rng.Normal());
  const std::vector<int> actions = {0, 2, 1, 2};
  const std::vector<float> returns = {1.5f, -0.5f, 0.3f, 2.0f};
  const double beta = 0.05, cv = 0.5;
  nn::Buffer grad;
  const LossStats stats = A3CLossAndGrad(out, A, actions, returns, beta, cv, grad);
  std::vector<double> adv(T);
  for (int t = 0; t < T; ++t) adv[t] = returns[t] - out(A, t);
  EXPECT_NEAR(stats.policy_loss + stats.value_loss, ReferenceLoss(out, A, actions, returns, adv, beta, cv), 1e-4);
  ASSERT_EQ(grad.rows(), out.rows());
  ASSERT_EQ(grad.cols(), out.cols());
  const float h = 1e-2f;
  for (int r = 0; r < out.rows(); ++r) {
    for (int c = 0; c < out.cols(); ++c) {
      nn::Matrix plus = out, minus = out;
      plus(r, c) += h;
      minus(r, c) -= h;
      const double numeric =
          (ReferenceLoss(plus, A, actions, returns, adv, beta, cv) - ReferenceLoss(minus, A, actions, returns, adv, beta, cv)) /
          (2.0 * h);
      EXPECT_NEAR(grad(r, c), numeric, 2e-3 * std::max(1.0, std::fabs(numeric))) << "row " << r << " col " << c;
    }
  }
  for (int r = 0; r < out.rows(); ++r) EXPECT_EQ(grad(r, T), 0.0f);
}

TEST(A3CLoss, ModelGradientMatchesFiniteDifferences) {
  // the whole A3C gradient through a small model: d L / d params against central differences
  const uint64_t seed = 5;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  nn::ModelSpec spec;
  spec.hidden = {6};
  spec.activation = "tanh";
  spec.policy_gain = 1.0f;
  nn::Model model(spec, nn::Shape{{3}}, 2);
  model.Init(seed);
  Rng rng(seed);
  const int T = 3;
  nn::Matrix obs(3, T);
  for (int i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(rng.Normal());
  const std::vector<int> actions = {1, 0, 1};
  const std::vector<float> returns = {0.7f, -0.2f, 1.1f};
  const nn::Matrix out = model.Forward(obs);
  std::vector<double> adv(T);
  for (int t = 0; t < T; ++t) adv[t] = returns[t] - out(2, t);
  nn::Buffer grad_out;
  A3CLossAndGrad(out, 2, actions, returns, 0.01, 0.5, grad_out);
  model.ZeroGrads();
  model.Backward(grad_out);
  std::vector<float> analytic(model.grads(), model.grads() + model.num_params());
  const float h = 1e-2f;
  int checked = 0;
  for (size_t i = 0; i < model.num_params(); ++i) {
    const float saved = model.params()[i];
    model.params()[i] = saved + h;
    const double lp = ReferenceLoss(model.Forward(obs), 2, actions, returns, adv, 0.01, 0.5);
    model.params()[i] = saved - h;
    const double lm = ReferenceLoss(model.Forward(obs), 2, actions, returns, adv, 0.01, 0.5);
    model.params()[i] = saved;
    const double numeric = (lp - lm) / (2.0 * h);
    EXPECT_NEAR(analytic[i], numeric, 3e-3 * std::max(1.0, std::fabs(numeric))) << "param " << i;
    ++checked;
  }
  EXPECT_GT(checked, 20);
}


using test_util::RecordingContext;
using test_util::ScriptedEnv;

// Expected value loss of a 3-step episode from the model's own values: terminated
// bootstraps 0, truncated bootstraps V(s_3).
double ExpectedValueLoss(nn::Model& model, bool bootstrap) {
  nn::Matrix obs(2, 4);
  for (int t = 0; t < 4; ++t) {
    obs(0, t) = 0.1f * t;
    obs(1, t) = 1.0f;
  }
  const nn::Matrix out = model.Forward(obs);
  double r = bootstrap ? out(2, 3) : 0.0, loss = 0.0;
  for (int t = 2; t >= 0; --t) {
    r = 1.0 + 0.9 * r;
    loss += 0.5 * (r - out(2, t)) * (r - out(2, t));
  }
  return loss;
}

class A3CWorkerBootstrap : public ::testing::TestWithParam<bool> {};

TEST_P(A3CWorkerBootstrap, EpisodeEndBootstrapsOnlyWhenTruncated) {
  const bool terminate = GetParam();
  A3COptions options;
  options.t_max = 5;  // longer than the episode: the rollout ends at the episode end
  options.gamma = 0.9;
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.value_gain = 5.0f;  // a clearly non-zero V(s_T)
  A3CWorker worker(options, spec, std::make_unique<ScriptedEnv>(3, terminate), 1, 2);
  worker.model().Init(3);
  std::vector<float> params(worker.model().params(), worker.model().params() + worker.num_params());
  RecordingContext ctx(params, /*has_aux=*/false);
  worker.RunIteration(ctx);
  ASSERT_EQ(ctx.steps.size(), 1u);
  EXPECT_EQ(ctx.steps[0], 3);
  ASSERT_EQ(ctx.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(ctx.episodes[0].first, 3.0);
  EXPECT_EQ(ctx.episodes[0].second, 3);
  const double with_bootstrap = ExpectedValueLoss(worker.model(), true);
  const double without = ExpectedValueLoss(worker.model(), false);
  ASSERT_GT(std::fabs(with_bootstrap - without), 1e-3);  // the test can tell them apart
  EXPECT_NEAR(ctx.value_losses[0], terminate ? without : with_bootstrap, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(EndKinds, A3CWorkerBootstrap, ::testing::Values(true, false),
                         [](const auto& info) { return info.param ? std::string("Terminated") : std::string("Truncated"); });

TEST(A3CWorker, RolloutsAreCutAtTmaxAndBootstrapMidEpisode) {
  A3COptions options;
  options.t_max = 2;
  options.gamma = 0.9;
  nn::ModelSpec spec;
  spec.hidden = {8};
  A3CWorker worker(options, spec, std::make_unique<ScriptedEnv>(5, true), 1, 2);
  worker.model().Init(4);
  std::vector<float> params(worker.model().params(), worker.model().params() + worker.num_params());
  RecordingContext ctx(params, /*has_aux=*/false);
  for (int i = 0; i < 3; ++i) worker.RunIteration(ctx);
  EXPECT_EQ(ctx.steps, (std::vector<int64_t>{2, 2, 1}));  // 5-step episode in rollouts of 2, 2, 1
  ASSERT_EQ(ctx.episodes.size(), 1u);
  // first rollout: s0, s1, bootstrap from V(s2)
  nn::Matrix obs(2, 3);
  for (int t = 0; t < 3; ++t) {
    obs(0, t) = 0.1f * t;
    obs(1, t) = 1.0f;
  }
  const nn::Matrix out = worker.model().Forward(obs);
  const double r1 = 1.0 + 0.9 * out(2, 2), r0 = 1.0 + 0.9 * r1;
  const double expect = 0.5 * ((r0 - out(2, 0)) * (r0 - out(2, 0)) + (r1 - out(2, 1)) * (r1 - out(2, 1)));
  EXPECT_NEAR(ctx.value_losses[0], expect, 1e-4);
}

}  // namespace
}  // namespace asyncrl::algo

namespace asyncrl::algo {
namespace {

// The Gaussian A3C surrogate in double, advantage held constant: test_util::ReferenceGaussianLoss
// (algo/pg_reference.h) with the advantage as its weights.
TEST(A3CLoss, GaussianGradientMatchesFiniteDifferences) {
  const uint64_t seed = 17;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  Rng rng(seed);
  const int A = 2, T = 3;
  nn::Matrix out(2 * A + 1, T + 1), actions(A, T);
  for (int i = 0; i < out.size(); ++i) out.data()[i] = static_cast<float>(0.5 * rng.Normal());
  for (int i = 0; i < actions.size(); ++i) actions.data()[i] = static_cast<float>(rng.Normal());
  const std::vector<float> returns = {0.4f, -1.2f, 2.0f};
  const double beta = 0.03, cv = 0.5;
  nn::Buffer grad;
  const LossStats stats = GaussianA3CLossAndGrad(out, A, actions, returns, beta, cv, grad);
  std::vector<double> adv(T);
  for (int t = 0; t < T; ++t) adv[t] = returns[t] - out(2 * A, t);
  EXPECT_NEAR(stats.policy_loss + stats.value_loss, test_util::ReferenceGaussianLoss(out, A, actions, adv, returns, beta, cv),
              1e-4);
  // differential entropy of N(mu, sigma): sum_i log sigma_i + 0.5 log(2 pi e)
  double h0 = 0.0;
  for (int i = 0; i < A; ++i) h0 += out(A + i, 0) + 0.5 * std::log(2.0 * M_PI * M_E);
  double mean_h = 0.0;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < A; ++i) mean_h += (out(A + i, t) + 0.5 * std::log(2.0 * M_PI * M_E)) / T;
  EXPECT_NEAR(stats.entropy, mean_h, 1e-5);
  EXPECT_GT(h0, -10.0);
  const float h = 1e-2f;
  for (int r = 0; r < out.rows(); ++r) {
    for (int c = 0; c < out.cols(); ++c) {
      nn::Matrix plus = out, minus = out;
      plus(r, c) += h;
      minus(r, c) -= h;
      const double numeric = (test_util::ReferenceGaussianLoss(plus, A, actions, adv, returns, beta, cv) -
                              test_util::ReferenceGaussianLoss(minus, A, actions, adv, returns, beta, cv)) /
                             (2.0 * h);
      EXPECT_NEAR(grad(r, c), numeric, 2e-3 * std::max(1.0, std::fabs(numeric))) << "row " << r << " col " << c;
    }
  }
}

// With a wide sigma the samples leave [-1, 1]: the env gets each sample clipped to its box,
// the loss the sample itself. The samples are redrawn from the worker's RNG seed (one
// normal per step and dimension, mu + sigma * z) and the loss recomputed from them.
TEST(A3CWorker, ContinuousActionsAreClippedOnlyWhenSentToTheEnv) {
  A3COptions options;
  options.t_max = 5;
  options.gamma = 0.9;
  nn::ModelSpec spec;
  spec.hidden = {16};
  spec.head = nn::HeadKind::kGaussianValue;
  spec.log_std_init = 2.0f;  // sigma ~ 7.4
  auto env = std::make_unique<ScriptedEnv>(1000, false, /*box_actions=*/true);
  ScriptedEnv* box = env.get();
  const uint64_t rng_seed = 2;
  A3CWorker worker(options, spec, std::move(env), 1, rng_seed);
  worker.model().Init(5);
  std::vector<float> params(worker.model().params(), worker.model().params() + worker.num_params());
  RecordingContext ctx(params, /*has_aux=*/false);
  worker.RunIteration(ctx);
  ASSERT_EQ(ctx.steps, (std::vector<int64_t>{5}));
  ASSERT_EQ(box->received.size(), 5u);

  nn::Matrix obs(2, 6);
  for (int t = 0; t < 6; ++t) obs.col(t) << 0.1f * t, 1.0f;
  const nn::Matrix out = worker.model().Forward(obs);  // rows: mu, log sigma, V
  Rng rng(rng_seed);
  nn::Matrix unclipped(1, 5), clipped(1, 5);
  int outside = 0;
  for (int t = 0; t < 5; ++t) {
    unclipped(0, t) = out(0, t) + std::exp(out(1, t)) * static_cast<float>(rng.Normal());
    clipped(0, t) = std::clamp(unclipped(0, t), -1.0f, 1.0f);
    EXPECT_EQ(box->received[t], clipped(0, t)) << "step " << t;
    outside += clipped(0, t) != unclipped(0, t) ? 1 : 0;
  }
  ASSERT_GT(outside, 0) << "no sample left [-1, 1]: the test cannot tell the two apart";
  std::vector<float> returns(5);
  NStepReturns(std::vector<float>(5, 1.0f), out(2, 5), 0.9, returns);
  nn::Buffer grad;
  const double beta = options.EntropyAt(0);
  const double with_samples =
      GaussianA3CLossAndGrad(out, 1, unclipped, returns, beta, options.value_coef, grad).policy_loss;
  const double with_clipped =
      GaussianA3CLossAndGrad(out, 1, clipped, returns, beta, options.value_coef, grad).policy_loss;
  ASSERT_GT(std::fabs(with_samples - with_clipped), 1e-3);
  EXPECT_NEAR(ctx.policy_losses[0], with_samples, 1e-4 * std::max(1.0, std::fabs(with_samples)));

  nn::ModelSpec wrong = spec;
  wrong.head = nn::HeadKind::kPolicyValue;
  EXPECT_THROW(A3CWorker(options, wrong, env::Make("LunarLanderContinuous-v3"), 1, 2), InputError);
}

// ---- LSTM A3C ----

nn::ModelSpec SmallLstm() {
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.lstm = 6;
  spec.value_gain = 5.0f;
  return spec;
}

// The network's outputs over a rollout's columns, stepped one observation at a time from
// `start`, the state reset where an episode starts (as the worker acts).
nn::Matrix SteppedOutputs(nn::Model& model, const nn::RecurrentState& start, const std::vector<nn::Vector>& cols,
                          const std::vector<uint8_t>& starts) {
  nn::RecurrentState s = start;
  nn::Matrix out(model.output_rows(), static_cast<Eigen::Index>(cols.size()));
  for (size_t t = 0; t < cols.size(); ++t) {
    if (starts[t] != 0) s.Reset(model.spec().lstm);
    out.col(static_cast<Eigen::Index>(t)) = model.Forward(cols[t], &s);
  }
  return out;
}

// The A3C losses of each rollout recomputed by stepping a copy of the network one
// observation at a time, as the worker acts, with the LSTM state carried over from the
// previous rollout and reset at an episode start: the batched training forward must start
// from the state the policy acted from. The episodes (7 steps, truncated) span rollouts of
// 3, so rollouts 1, 2 and 4 start mid-episode from a non-zero state; from a zero state
// their losses differ.
TEST(A3CWorker, LstmTrainsFromTheRecurrentStateItActedFrom) {
  A3COptions options;
  options.t_max = 3;
  options.gamma = 0.9;
  const nn::ModelSpec spec = SmallLstm();
  A3CWorker worker(options, spec, std::make_unique<ScriptedEnv>(7, false), 1, 2);
  worker.model().Init(8);
  std::vector<float> params(worker.model().params(), worker.model().params() + worker.num_params());
  RecordingContext ctx(params, /*has_aux=*/false);
  const int iterations = 5;
  for (int i = 0; i < iterations; ++i) worker.RunIteration(ctx);
  ASSERT_EQ(ctx.steps, (std::vector<int64_t>{3, 3, 1, 3, 3}));

  nn::Model ref(spec, nn::Shape{{2}}, 2);
  std::copy(params.begin(), params.end(), ref.params());
  nn::RecurrentState state, zero;
  state.Reset(spec.lstm);
  zero.Reset(spec.lstm);
  ScriptedEnv env(7, false);
  nn::Vector o(2);
  const auto span = [](nn::Vector& v) { return std::span<float>(v.data(), static_cast<size_t>(v.size())); };
  env.Reset(1, span(o));
  Rng rng(2);
  bool episode_start = true;
  int mid_episode_starts = 0;
  const auto loss = [&](const nn::Matrix& out, const std::vector<int>& actions, const std::vector<float>& rewards) {
    const int T = static_cast<int>(actions.size());
    std::vector<float> returns(T);
    NStepReturns(rewards, out(2, T), 0.9, returns);
    nn::Buffer grad;
    return A3CLossAndGrad(out, 2, actions, returns, options.EntropyAt(0), options.value_coef, grad);
  };
  for (int i = 0; i < iterations; ++i) {
    const nn::RecurrentState start = state;
    std::vector<nn::Vector> cols;
    std::vector<uint8_t> starts;
    std::vector<int> actions;
    std::vector<float> rewards;
    bool done = false;
    while (static_cast<int64_t>(actions.size()) < ctx.steps[i]) {
      cols.push_back(o);
      starts.push_back(episode_start ? 1 : 0);
      episode_start = false;
      const nn::Vector z = ref.Forward(o, &state);
      // the worker's categorical draw: one uniform against the cumulative exp(z - max)
      const float m = std::max(z[0], z[1]);
      const float p0 = std::exp(z[0] - m), p1 = std::exp(z[1] - m);
      env::Action a;
      a.index = static_cast<float>(rng.Uniform()) * (p0 + p1) < p0 ? 0 : 1;
      actions.push_back(a.index);
      const env::StepResult r = env.Step(a, span(o));
      rewards.push_back(static_cast<float>(r.reward));
      if (r.done()) {
        done = true;
        cols.push_back(o);  // truncated: the bootstrap state is the episode's last
        starts.push_back(0);
        env.Reset(std::nullopt, span(o));
        state.Reset(spec.lstm);
        episode_start = true;
      }
    }
    if (!done) {
      cols.push_back(o);
      starts.push_back(0);
    }
    const LossStats expect = loss(SteppedOutputs(ref, start, cols, starts), actions, rewards);
    EXPECT_NEAR(ctx.policy_losses[i], expect.policy_loss, 1e-4) << "rollout " << i;
    EXPECT_NEAR(ctx.value_losses[i], expect.value_loss, 1e-4) << "rollout " << i;
    if (starts[0] == 0) {
      ++mid_episode_starts;
      const LossStats from_zero = loss(SteppedOutputs(ref, zero, cols, starts), actions, rewards);
      EXPECT_GT(std::fabs(from_zero.value_loss - expect.value_loss), 1e-3) << "rollout " << i;
    }
  }
  EXPECT_EQ(mid_episode_starts, 3);
}

// A worker saved mid-episode (non-zero LSTM state) and restored into a fresh one submits
// exactly the gradients of the uninterrupted worker; restoring without the saved state
// (a fresh worker at the same env step) would not.
TEST(A3CWorker, LstmWorkerRestoresItsRecurrentStateExactly) {
  A3COptions options;
  options.t_max = 3;
  const nn::ModelSpec spec = SmallLstm();
  const auto make = [&] {
    auto w = std::make_unique<A3CWorker>(options, spec, std::make_unique<ScriptedEnv>(7, false), 1, 2);
    w->model().Init(9);
    return w;
  };
  auto a = make();
  const std::vector<float> params(a->model().params(), a->model().params() + a->num_params());
  RecordingContext ca(params, false), cb(params, false);
  for (int i = 0; i < 4; ++i) a->RunIteration(ca);  // 10 steps: 3 into the second episode
  const std::vector<uint8_t> bytes = test_util::SavedState(*a);
  auto b = make();
  test_util::RestoreState(*b, bytes);
  for (int i = 0; i < 4; ++i) {
    a->RunIteration(ca);
    b->RunIteration(cb);
  }
  ASSERT_EQ(cb.grads.size(), 4u);
  for (size_t i = 0; i < cb.grads.size(); ++i) EXPECT_EQ(cb.grads[i], ca.grads[4 + i]) << "gradient " << i;
  // the saved bytes hold the state: zeroing its cell state changes the next gradient
  std::vector<uint8_t> zeroed = bytes;
  const size_t lstm_bytes = static_cast<size_t>(spec.lstm) * sizeof(float);  // the cell state c, last
  ASSERT_GT(zeroed.size(), lstm_bytes);
  std::fill(zeroed.end() - static_cast<std::ptrdiff_t>(lstm_bytes), zeroed.end(), uint8_t{0});
  auto c = make();
  ByteReader rz(zeroed, "a3c state");
  c->RestoreState(rz);
  RecordingContext cc(params, false);
  c->RunIteration(cc);
  ASSERT_EQ(cc.grads.size(), 1u);
  EXPECT_NE(cc.grads[0], ca.grads[4]);
  // a recurrent state does not restore into a feed-forward worker
  nn::ModelSpec ff = spec;
  ff.lstm = 0;
  A3CWorker d(options, ff, std::make_unique<ScriptedEnv>(7, false), 1, 2);
  ByteReader rd(bytes, "a3c state");
  EXPECT_THROW(d.RestoreState(rd), InputError);
}

}  // namespace
}  // namespace asyncrl::algo

namespace asyncrl::algo {
namespace {

TEST(A3COptions, EntropyAnnealsLinearlyToItsFinalWeight) {
  A3COptions o;
  o.entropy_beta = 0.01;
  EXPECT_DOUBLE_EQ(o.EntropyAt(123456), 0.01);  // auto: no annealing
  o.entropy_final = 0.002;
  o.entropy_horizon = 1000;
  EXPECT_DOUBLE_EQ(o.EntropyAt(0), 0.01);
  EXPECT_DOUBLE_EQ(o.EntropyAt(250), 0.008);
  EXPECT_DOUBLE_EQ(o.EntropyAt(1000), 0.002);
  EXPECT_DOUBLE_EQ(o.EntropyAt(5000), 0.002);  // constant past the horizon
}

}  // namespace
}  // namespace asyncrl::algo
