#include "asyncrl/algo/reinforce.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "algo/pg_reference.h"
#include "algo/worker_test_util.h"
#include "asyncrl/algo/a3c.h"
#include "asyncrl/algo/categorical.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

#include "malloc_counter.h"  // malloc counted by interposing it, as in tests/nn/alloc_test.cc

namespace asyncrl::algo {
namespace {

using test_util::RecordingContext;
using test_util::ScriptedEnv;

TEST(PolicyGradientWeights, BaselineIsSubtractedAndNormalisationStandardises) {
  const std::vector<float> returns = {3.0f, 1.0f, 2.0f, 6.0f}, values = {1.0f, 1.0f, 0.5f, 2.0f};
  std::vector<float> psi(4);
  PolicyGradientWeights(returns, {}, false, psi);
  EXPECT_EQ(psi, returns);
  PolicyGradientWeights(returns, values, false, psi);
  EXPECT_EQ(psi, (std::vector<float>{2.0f, 0.0f, 1.5f, 4.0f}));
  PolicyGradientWeights(returns, values, true, psi);
  double mean = 0.0, sq = 0.0;
  for (const float p : psi) mean += p / 4.0;
  for (const float p : psi) sq += (p - mean) * (p - mean) / 4.0;
  EXPECT_NEAR(mean, 0.0, 1e-6);
  EXPECT_NEAR(sq, 1.0, 1e-5);
  EXPECT_LT(psi[1], psi[2]);  // the order is kept
  // one sample, or equal weights: standardised to 0, not 0 / 0
  std::vector<float> one(1);
  PolicyGradientWeights(std::vector<float>{5.0f}, {}, true, one);
  EXPECT_EQ(one[0], 0.0f);
}

// The REINFORCE surrogate in double from its definition: psi constant in the policy term,
// the value term against the returns.
double ReferenceLoss(const nn::Matrix& out, int A, const std::vector<int>& actions, const std::vector<float>& psi,
                     const std::vector<float>& returns, double beta, double cv) {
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
    const double v = out(A, t);
    loss += -(out(actions[t], t) - lse) * psi[t] - beta * h + cv * (returns[t] - v) * (returns[t] - v);
  }
  return loss;
}

class ReinforceLossTest : public ::testing::TestWithParam<double> {};

// value_coef 0.5 (with baseline) and 0 (without: the value row gets no gradient)
TEST_P(ReinforceLossTest, GradientMatchesFiniteDifferences) {
  const double cv = GetParam();
  const uint64_t seed = 23;
  SCOPED_TRACE(::testing::Message() << "seed " << seed << " value_coef " << cv);
  Rng rng(seed);
  const int A = 3, T = 4;
  nn::Matrix out(A + 1, T + 1);  // the bootstrap column gets no gradient
  for (int i = 0; i < out.size(); ++i) out.data()[i] = static_cast<float>(rng.Normal());
  const std::vector<int> actions = {2, 0, 1, 2};
  const std::vector<float> psi = {1.2f, -0.7f, 0.4f, 2.5f}, returns = {3.0f, -1.0f, 0.5f, 1.5f};
  const double beta = 0.05;
  nn::Buffer grad;
  const LossStats stats = ReinforceLossAndGrad(out, A, actions, psi, returns, beta, cv, grad);
  EXPECT_NEAR(stats.policy_loss + stats.value_loss, ReferenceLoss(out, A, actions, psi, returns, beta, cv), 1e-4);
  if (cv == 0.0) {
    EXPECT_EQ(stats.value_loss, 0.0);
  }
  ASSERT_EQ(grad.rows(), out.rows());
  ASSERT_EQ(grad.cols(), out.cols());
  const float h = 1e-2f;
  for (int r = 0; r < out.rows(); ++r) {
    for (int c = 0; c < out.cols(); ++c) {
      nn::Matrix plus = out, minus = out;
      plus(r, c) += h;
      minus(r, c) -= h;
      const double numeric = (ReferenceLoss(plus, A, actions, psi, returns, beta, cv) -
                              ReferenceLoss(minus, A, actions, psi, returns, beta, cv)) /
                             (2.0 * h);
      EXPECT_NEAR(grad(r, c), numeric, 2e-3 * std::max(1.0, std::fabs(numeric))) << "row " << r << " col " << c;
    }
  }
  for (int r = 0; r < out.rows(); ++r) EXPECT_EQ(grad(r, T), 0.0f);
  if (cv == 0.0) {
    for (int c = 0; c < out.cols(); ++c) EXPECT_EQ(grad(A, c), 0.0f);
  }
}

INSTANTIATE_TEST_SUITE_P(ValueCoef, ReinforceLossTest, ::testing::Values(0.5, 0.0), [](const auto& info) {
  return info.param > 0 ? std::string("Baseline") : std::string("None");
});

TEST(ReinforceLoss, GaussianGradientMatchesFiniteDifferences) {
  const uint64_t seed = 29;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  Rng rng(seed);
  const int A = 2, T = 3;
  nn::Matrix out(2 * A + 1, T + 1), actions(A, T);
  for (int i = 0; i < out.size(); ++i) out.data()[i] = static_cast<float>(0.5 * rng.Normal());
  for (int i = 0; i < actions.size(); ++i) actions.data()[i] = static_cast<float>(rng.Normal());
  const std::vector<float> psi = {0.8f, -1.1f, 1.7f}, returns = {1.0f, -0.3f, 2.2f};
  const double beta = 0.03, cv = 0.5;
  const std::vector<double> psi_d(psi.begin(), psi.end());
  nn::Buffer grad;
  const LossStats stats = GaussianReinforceLossAndGrad(out, A, actions, psi, returns, beta, cv, grad);
  EXPECT_NEAR(stats.policy_loss + stats.value_loss, test_util::ReferenceGaussianLoss(out, A, actions, psi_d, returns, beta, cv),
              1e-4);
  const float h = 1e-2f;
  for (int r = 0; r < out.rows(); ++r) {
    for (int c = 0; c < out.cols(); ++c) {
      nn::Matrix plus = out, minus = out;
      plus(r, c) += h;
      minus(r, c) -= h;
      const double numeric = (test_util::ReferenceGaussianLoss(plus, A, actions, psi_d, returns, beta, cv) -
                              test_util::ReferenceGaussianLoss(minus, A, actions, psi_d, returns, beta, cv)) /
                             (2.0 * h);
      EXPECT_NEAR(grad(r, c), numeric, 2e-3 * std::max(1.0, std::fabs(numeric))) << "row " << r << " col " << c;
    }
  }
}

TEST(ReinforceLoss, ModelGradientMatchesFiniteDifferences) {
  // the whole REINFORCE gradient through a small model: d L / d params against central differences
  const uint64_t seed = 7;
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
  const std::vector<int> actions = {0, 1, 1};
  const std::vector<float> returns = {2.0f, 1.0f, -0.5f};
  const nn::Matrix out = model.Forward(obs);
  std::vector<float> values(T), psi(T);
  for (int t = 0; t < T; ++t) values[t] = out(2, t);
  PolicyGradientWeights(returns, values, false, psi);
  nn::Buffer grad_out;
  ReinforceLossAndGrad(out, 2, actions, psi, returns, 0.01, 0.5, grad_out);
  model.ZeroGrads();
  model.Backward(grad_out);
  const std::vector<float> analytic(model.grads(), model.grads() + model.num_params());
  const float h = 1e-2f;
  for (size_t i = 0; i < model.num_params(); ++i) {
    const float saved = model.params()[i];
    model.params()[i] = saved + h;
    const double lp = ReferenceLoss(model.Forward(obs), 2, actions, psi, returns, 0.01, 0.5);
    model.params()[i] = saved - h;
    const double lm = ReferenceLoss(model.Forward(obs), 2, actions, psi, returns, 0.01, 0.5);
    model.params()[i] = saved;
    const double numeric = (lp - lm) / (2.0 * h);
    EXPECT_NEAR(analytic[i], numeric, 3e-3 * std::max(1.0, std::fabs(numeric))) << "param " << i;
  }
  EXPECT_GT(model.num_params(), 20u);
}

// ---- the worker ----

// The scripted env's observations s_t = [0.1 t, 1] for t = first..last, as columns.
nn::Matrix ScriptedObs(int first, int last) {
  nn::Matrix obs(2, last - first + 1);
  for (int t = first; t <= last; ++t) {
    obs(0, t - first) = 0.1f * t;
    obs(1, t - first) = 1.0f;
  }
  return obs;
}

// The actions a discrete worker seeded with rng_seed draws on s_first..s_last, redrawn
// from the same generator the way the worker draws them (categorical.h).
std::vector<int> RedrawnActions(nn::Model& model, uint64_t rng_seed, int first, int last) {
  Rng rng(rng_seed);
  std::vector<float> w(2);
  std::vector<int> actions;
  for (int t = first; t <= last; ++t) {
    const nn::Matrix out = model.Forward(ScriptedObs(t, t));
    const float total = SoftmaxWeights(out.data(), 2, w.data());
    actions.push_back(SampleCategorical(w.data(), 2, static_cast<float>(rng.Uniform()) * total));
  }
  return actions;
}

struct EndCase {
  bool terminate;
  bool baseline;
};

class ReinforceWorkerEnd : public ::testing::TestWithParam<EndCase> {};

// A 3-step episode, reward 1 per step, gamma 0.9: G bootstraps from V(s_3) only when the
// episode was truncated and a baseline exists; the policy loss is recomputed from the
// redrawn actions and the expected psi.
TEST_P(ReinforceWorkerEnd, ReturnsBootstrapOnlyWhenTruncatedWithABaseline) {
  const EndCase e = GetParam();
  ReinforceOptions options;
  options.gamma = 0.9;
  options.baseline = e.baseline;
  options.entropy_beta = 0.0;
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.policy_gain = 1.0f;
  spec.value_gain = 5.0f;  // a clearly non-zero V(s_3)
  const uint64_t rng_seed = 2;
  ReinforceWorker worker(options, spec, std::make_unique<ScriptedEnv>(3, e.terminate), 1, rng_seed);
  worker.model().Init(3);
  const std::vector<float> params(worker.model().params(), worker.model().params() + worker.num_params());
  RecordingContext ctx(params, /*has_aux=*/false);
  worker.RunIteration(ctx);
  ASSERT_EQ(ctx.steps, (std::vector<int64_t>{3}));
  ASSERT_EQ(ctx.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(ctx.episodes[0].first, 3.0);
  EXPECT_EQ(ctx.episodes[0].second, 3);

  const nn::Matrix out = worker.model().Forward(ScriptedObs(0, 3));
  const std::vector<int> actions = RedrawnActions(worker.model(), rng_seed, 0, 2);
  const bool bootstrap = !e.terminate && e.baseline;
  std::vector<float> g(3);
  double r = bootstrap ? out(2, 3) : 0.0;
  for (int t = 2; t >= 0; --t) g[t] = static_cast<float>(r = 1.0 + 0.9 * r);
  double policy = 0.0, value = 0.0;
  for (int t = 0; t < 3; ++t) {
    const double lse = std::log(std::exp(double(out(0, t))) + std::exp(double(out(1, t))));
    const double psi = e.baseline ? g[t] - out(2, t) : g[t];
    policy += -(out(actions[t], t) - lse) * psi;
    if (e.baseline) value += 0.5 * (g[t] - out(2, t)) * (g[t] - out(2, t));
  }
  EXPECT_NEAR(ctx.policy_losses[0], policy, 1e-4);
  EXPECT_NEAR(ctx.value_losses[0], value, 1e-4);
  if (!e.terminate && e.baseline) {
    // the test can tell a bootstrap from none
    double unboot = 0.0, rr = 0.0;
    for (int t = 2; t >= 0; --t) {
      rr = 1.0 + 0.9 * rr;
      unboot += 0.5 * (rr - out(2, t)) * (rr - out(2, t));
    }
    EXPECT_GT(std::fabs(unboot - value), 1e-2);
  }
}

INSTANTIATE_TEST_SUITE_P(EndKinds, ReinforceWorkerEnd,
                         ::testing::Values(EndCase{true, true}, EndCase{false, true}, EndCase{true, false},
                                           EndCase{false, false}),
                         [](const auto& info) {
                           return std::string(info.param.terminate ? "Terminated" : "Truncated") +
                                  (info.param.baseline ? "WithBaseline" : "WithoutBaseline");
                         });

// The cap cuts a 5-step episode into updates of 2, 2 and 1 steps; the first bootstraps from
// V(s_2) (the episode goes on) and the episode is reported once, after its last update.
TEST(ReinforceWorker, TheCapCutsLongEpisodesAndBootstrapsTheCut) {
  ReinforceOptions options;
  options.max_steps_per_update = 2;
  options.gamma = 0.9;
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.value_gain = 5.0f;
  ReinforceWorker worker(options, spec, std::make_unique<ScriptedEnv>(5, true), 1, 2);
  worker.model().Init(4);
  const std::vector<float> params(worker.model().params(), worker.model().params() + worker.num_params());
  RecordingContext ctx(params, /*has_aux=*/false);
  worker.RunIteration(ctx);
  EXPECT_TRUE(ctx.episodes.empty());
  worker.RunIteration(ctx);
  worker.RunIteration(ctx);
  EXPECT_EQ(ctx.steps, (std::vector<int64_t>{2, 2, 1}));
  ASSERT_EQ(ctx.episodes.size(), 1u);
  EXPECT_EQ(ctx.episodes[0].second, 5);
  const nn::Matrix out = worker.model().Forward(ScriptedObs(0, 2));
  const double g1 = 1.0 + 0.9 * out(2, 2), g0 = 1.0 + 0.9 * g1;
  EXPECT_NEAR(ctx.value_losses[0], 0.5 * ((g0 - out(2, 0)) * (g0 - out(2, 0)) + (g1 - out(2, 1)) * (g1 - out(2, 1))),
              1e-4);
  // the last update (s_4, terminal) does not bootstrap
  const nn::Matrix last = worker.model().Forward(ScriptedObs(4, 4));
  EXPECT_NEAR(ctx.value_losses[2], 0.5 * (1.0 - last(2, 0)) * (1.0 - last(2, 0)), 1e-4);
}

// A state saved between iterations inside an episode (after a cut at the cap), restored into
// a fresh worker, gives the same next updates and the same episode as the original.
TEST(ReinforceWorker, RestoredMidEpisodeStateContinuesExactly) {
  ReinforceOptions options;
  options.max_steps_per_update = 3;
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.head = nn::HeadKind::kGaussianValue;
  const auto make = [&] {
    auto w = std::make_unique<ReinforceWorker>(options, spec, std::make_unique<ScriptedEnv>(8, false, true), 1, 9);
    w->model().Init(6);
    return w;
  };
  auto a = make();
  const std::vector<float> params(a->model().params(), a->model().params() + a->num_params());
  RecordingContext ca(params, false), cb(params, false);
  a->RunIteration(ca);
  const std::vector<uint8_t> saved = test_util::SavedState(*a);
  auto b = make();
  test_util::RestoreState(*b, saved);
  for (int i = 0; i < 2; ++i) {
    a->RunIteration(ca);
    b->RunIteration(cb);
  }
  ASSERT_EQ(cb.grads.size(), 2u);
  EXPECT_EQ(cb.grads[0], ca.grads[1]);
  EXPECT_EQ(cb.grads[1], ca.grads[2]);
  ASSERT_EQ(ca.episodes.size(), 1u);
  EXPECT_EQ(cb.episodes, ca.episodes);  // 8 steps: 3 before the save, 3 + 2 after
  EXPECT_EQ(cb.episodes[0].second, 8);
  // an A3C worker's state is not a REINFORCE worker's
  A3COptions a3c;
  A3CWorker other(a3c, spec, std::make_unique<ScriptedEnv>(8, false, true), 1, 9);
  EXPECT_THROW(test_util::RestoreState(*b, test_util::SavedState(other)), InputError);
}

// Serves fixed parameters and keeps nothing: what an iteration allocates is the worker's.
class NullContext : public WorkerContext {
 public:
  explicit NullContext(std::vector<float> params) : params_(std::move(params)) {}
  void SyncParams(float* dst) override { std::copy(params_.begin(), params_.end(), dst); }
  void SyncAux(float*) override { ADD_FAILURE() << "reinforce has no auxiliary network"; }
  bool SubmitGradient(float*, int64_t env_steps, const LossStats&) override {
    t_ += env_steps;
    return true;
  }
  void EpisodeFinished(double, int64_t) override { ++episodes; }
  int64_t GlobalSteps() override { return t_; }
  int episodes = 0;

 private:
  std::vector<float> params_;
  int64_t t_ = 0;
};

// The trajectory buffer is allocated once: after one episode (updates of 16, 16 and 8 steps
// under the cap of 16), further episodes call malloc zero times.
TEST(ReinforceWorker, NoAllocationAfterTheFirstEpisode) {
#ifndef ASYNCRL_TEST_COUNTS_MALLOC
  GTEST_SKIP() << "malloc is not counted in this build (sanitizer or not glibc)";
#else
  for (const bool baseline : {true, false}) {
    SCOPED_TRACE(baseline ? "baseline" : "no baseline");
    ReinforceOptions options;
    options.max_steps_per_update = 16;
    options.baseline = baseline;
    options.normalize = !baseline;
    nn::ModelSpec spec;
    spec.hidden = {32, 32};
    ReinforceWorker worker(options, spec, std::make_unique<ScriptedEnv>(40, true), 1, 2);
    worker.model().Init(3);
    NullContext ctx(std::vector<float>(worker.model().params(), worker.model().params() + worker.num_params()));
    g_mallocs = 0;
    g_counting = true;
    worker.RunIteration(ctx);
    g_counting = false;
    EXPECT_GT(g_mallocs.load(), 0) << "the first update sizes the activations: the count works";
    for (int i = 0; i < 2; ++i) worker.RunIteration(ctx);
    ASSERT_EQ(ctx.episodes, 1);
    g_mallocs = 0;
    g_counting = true;
    for (int i = 0; i < 6; ++i) worker.RunIteration(ctx);
    g_counting = false;
    EXPECT_EQ(ctx.episodes, 3);
    EXPECT_EQ(g_mallocs.load(), 0) << "malloc calls in two episodes after the first";
  }
#endif
}

TEST(ReinforceWorker, RecurrentModelsAreBadInput) {
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.lstm = 4;
  EXPECT_THROW(ReinforceWorker(ReinforceOptions{}, spec, std::make_unique<ScriptedEnv>(3, true), 1, 2), InputError);
}

}  // namespace
}  // namespace asyncrl::algo
