#include "asyncrl/algo/acer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "asyncrl/env/pixels.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "algo/worker_test_util.h"
#include "nn/gradcheck.h"

namespace asyncrl::algo {
namespace {

// ---- Retrace targets, by hand: gamma 0.9, r = (1, 2, 3), Q(x_t, a_t) = (0.5, 1.0, 1.5),
// V(x_t) = (0.4, 0.8, 1.2), rho_bar = (1, 0.5, 0.25), V(x_3) = 2 ----
const std::vector<double> kR = {1, 2, 3}, kQ = {0.5, 1.0, 1.5}, kV = {0.4, 0.8, 1.2}, kRhoBar = {1, 0.5, 0.25};

TEST(Retrace, TerminalTrajectoryStartsFromZero) {
  // t=2: 3 + 0.9*0 = 3;              carry 0.25 (3 - 1.5) + 1.2 = 1.575
  // t=1: 2 + 0.9*1.575 = 3.4175;     carry 0.5 (3.4175 - 1) + 0.8 = 2.00875
  // t=0: 1 + 0.9*2.00875 = 2.807875
  std::vector<double> out(3);
  RetraceTargets(kR, kQ, kV, kRhoBar, 0.0, 0.9, out);
  EXPECT_DOUBLE_EQ(out[2], 3.0);
  EXPECT_DOUBLE_EQ(out[1], 3.4175);
  EXPECT_DOUBLE_EQ(out[0], 2.807875);
}

TEST(Retrace, TruncatedTrajectoryBootstrapsFromTheFinalValue) {
  // a time limit: Q_ret starts at V(x_3) = 2
  // t=2: 3 + 0.9*2 = 4.8;            carry 0.25 (4.8 - 1.5) + 1.2 = 2.025
  // t=1: 2 + 0.9*2.025 = 3.8225;     carry 0.5 (3.8225 - 1) + 0.8 = 2.21125
  // t=0: 1 + 0.9*2.21125 = 2.990125
  std::vector<double> out(3);
  RetraceTargets(kR, kQ, kV, kRhoBar, 2.0, 0.9, out);
  EXPECT_DOUBLE_EQ(out[2], 4.8);
  EXPECT_DOUBLE_EQ(out[1], 3.8225);
  EXPECT_DOUBLE_EQ(out[0], 2.990125);
}

TEST(Retrace, MidEpisodeCutWithATraceCutToZero) {
  // cut at k mid-episode, V(x_3) = -1; rho_bar_1 = 0 stops the trace: Q_ret(x_0) sees only
  // r_0 + gamma V(x_1)
  // t=2: 3 + 0.9*(-1) = 2.1;         carry 0.25 (2.1 - 1.5) + 1.2 = 1.35
  // t=1: 2 + 0.9*1.35 = 3.215;       carry 0 (3.215 - 1) + 0.8 = 0.8
  // t=0: 1 + 0.9*0.8 = 1.72
  const std::vector<double> rho_bar = {1, 0, 0.25};
  std::vector<double> out(3);
  RetraceTargets(kR, kQ, kV, rho_bar, -1.0, 0.9, out);
  EXPECT_DOUBLE_EQ(out[2], 2.1);
  EXPECT_DOUBLE_EQ(out[1], 3.215);
  EXPECT_DOUBLE_EQ(out[0], 1.72);
}

TEST(Retrace, OnPolicyTargetsAreNStepReturnsCorrectedByQ) {
  // rho = 1 everywhere: Q_ret(x_t) = sum_{i>=t} g^(i-t) r_i + g^(T-t) V(x_T)
  //                                + sum_{i>t} g^(i-t) (V(x_i) - Q(x_i, a_i));
  // where Q = V it is exactly the n-step return of A3C
  const std::vector<double> ones = {1, 1, 1};
  std::vector<double> out(3);
  RetraceTargets(kR, kQ, kV, ones, 2.0, 0.9, out);
  for (int t = 0; t < 3; ++t) {
    double expect = std::pow(0.9, 3 - t) * 2.0;
    for (int i = t; i < 3; ++i) expect += std::pow(0.9, i - t) * kR[i];
    for (int i = t + 1; i < 3; ++i) expect += std::pow(0.9, i - t) * (kV[i] - kQ[i]);
    EXPECT_NEAR(out[t], expect, 1e-12) << "t=" << t;
  }
  RetraceTargets(kR, kV, kV, ones, 2.0, 0.9, out);
  EXPECT_NEAR(out[0], 1 + 0.9 * 2 + 0.81 * 3 + 0.729 * 2, 1e-12);
  EXPECT_NEAR(out[1], 2 + 0.9 * 3 + 0.81 * 2, 1e-12);
  EXPECT_NEAR(out[2], 3 + 0.9 * 2, 1e-12);
}

// ---- importance weights, c = 10 ----

TEST(AcerWeights, AboveTheTruncation) {
  // rho = pi / mu = 0.6 / 0.04 = 15 > c: the taken action's weight is cut to c = 10, and
  // the bias correction takes the rest: 1 - c / rho = 1 - 10 / 15 = 1/3
  EXPECT_DOUBLE_EQ(TruncatedWeight(15.0, 10.0), 10.0);
  EXPECT_NEAR(BiasCorrectionWeight(0.6, 0.04, 10.0), 1.0 / 3.0, 1e-12);
  // mu = 0: rho = inf, the whole weight goes to the correction term
  EXPECT_DOUBLE_EQ(BiasCorrectionWeight(0.3, 0.0, 10.0), 1.0);
}

TEST(AcerWeights, BelowTheTruncation) {
  // rho = 0.5 / 0.1 = 5 < c: weight rho itself, no correction ([1 - 10/5]_+ = 0)
  EXPECT_DOUBLE_EQ(TruncatedWeight(5.0, 10.0), 5.0);
  EXPECT_DOUBLE_EQ(BiasCorrectionWeight(0.5, 0.1, 10.0), 0.0);
  EXPECT_DOUBLE_EQ(BiasCorrectionWeight(0.0, 0.1, 10.0), 0.0);  // pi = 0
  // exactly at c: 1 - 10/10 = 0
  EXPECT_DOUBLE_EQ(BiasCorrectionWeight(1.0, 0.1, 10.0), 0.0);
}

// ---- the trust-region projection (eq. 12) ----

TEST(TrustRegion, InactiveLeavesTheGradientAlone) {
  // k.g = -1*3 + -2*1 = -5 <= delta = 1
  const std::vector<double> k = {-1, -2};
  std::vector<double> g = {3, 1};
  EXPECT_EQ(TrustRegionProject(k, g, 1.0), 0.0);
  EXPECT_EQ(g, (std::vector<double>{3, 1}));
}

TEST(TrustRegion, ActiveProjectsOntoTheConstraint) {
  // k = (1, 2), g = (3, 1): k.g = 5, |k|^2 = 5, lambda = (5 - 1) / 5 = 0.8,
  // z = (3 - 0.8, 1 - 1.6) = (2.2, -0.6), and k.z = 2.2 - 1.2 = 1 = delta
  const std::vector<double> k = {1, 2};
  std::vector<double> g = {3, 1};
  EXPECT_DOUBLE_EQ(TrustRegionProject(k, g, 1.0), 0.8);
  EXPECT_NEAR(g[0], 2.2, 1e-12);
  EXPECT_NEAR(g[1], -0.6, 1e-12);
  EXPECT_NEAR(k[0] * g[0] + k[1] * g[1], 1.0, 1e-12);
}

TEST(TrustRegion, ClosedFormIsTheNearestPointOfTheHalfSpace) {
  // min_z 1/2 |g - z|^2 s.t. k.z <= delta: z* is on the boundary and g - z* is parallel to
  // k, so no point of the boundary is nearer (checked against random boundary points)
  const uint64_t seed = nn::testing::TestSeed(23);
  Rng rng(seed);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> k(4), g(4);
    for (int i = 0; i < 4; ++i) {
      k[i] = rng.Normal();
      g[i] = 3.0 * rng.Normal();
    }
    const double delta = 0.5;
    std::vector<double> z = g;
    const double lambda = TrustRegionProject(k, z, delta);
    double kz = 0.0, kg = 0.0, dist = 0.0;
    for (int i = 0; i < 4; ++i) {
      kz += k[i] * z[i];
      kg += k[i] * g[i];
      dist += (g[i] - z[i]) * (g[i] - z[i]);
    }
    if (kg <= delta) {
      EXPECT_EQ(lambda, 0.0);
      EXPECT_EQ(z, g);
      continue;
    }
    EXPECT_NEAR(kz, delta, 1e-9);
    for (int probe = 0; probe < 20; ++probe) {
      // a random feasible point on the boundary: z + a direction orthogonal to k
      std::vector<double> d(4);
      double dk = 0.0, kk = 0.0;
      for (int i = 0; i < 4; ++i) {
        d[i] = rng.Normal();
        dk += d[i] * k[i];
        kk += k[i] * k[i];
      }
      double other = 0.0;
      for (int i = 0; i < 4; ++i) {
        const double y = z[i] + d[i] - dk / kk * k[i];
        other += (g[i] - y) * (g[i] - y);
      }
      EXPECT_GE(other, dist - 1e-9);
    }
  }
}

// ---- the full ACER gradient w.r.t. logits and Q, against finite differences ----

struct Case {
  int A = 3, T = 4;
  nn::Matrix out, avg;
  std::vector<int> actions;
  std::vector<float> rewards, mu;
  bool terminated = false;
};

Case RandomCase(uint64_t seed) {
  Rng rng(seed);
  Case c;
  c.out = nn::testing::RandomNormal(2 * c.A, c.T + 1, rng);
  c.avg = c.out + nn::testing::RandomNormal(2 * c.A, c.T + 1, rng, 0.7f);
  for (int t = 0; t < c.T; ++t) {
    c.actions.push_back(static_cast<int>(rng.Below(c.A)));
    c.rewards.push_back(static_cast<float>(rng.Normal()));
    // a behaviour policy some way off pi, so that rho is both above and below 1 (and c)
    std::vector<double> z(c.A);
    double s = 0.0;
    for (int a = 0; a < c.A; ++a) s += (z[a] = std::exp(2.5 * rng.Normal()));
    for (int a = 0; a < c.A; ++a) c.mu.push_back(static_cast<float>(z[a] / s));
  }
  return c;
}

// The ACER surrogate, written out in double from its definition, with everything the
// paper holds constant taken from the unperturbed outputs (consts): the truncated and
// bias-correction weights, Q_ret, V and Q in the advantages, and the trust-region lambdas
// (z* = g - lambda k is the gradient of the policy objective minus lambda KL[pi_avg || pi]).
struct Consts {
  std::vector<double> w, q_ret, v, lambda;
  std::vector<std::vector<double>> bc_p_adv;  // [1 - c/rho(a)]_+ pi(a) (Q(a) - V)
};

std::vector<double> Softmax(const nn::Matrix& m, int col, int A) {
  double mx = m(0, col);
  for (int a = 1; a < A; ++a) mx = std::max(mx, static_cast<double>(m(a, col)));
  std::vector<double> p(A);
  double s = 0.0;
  for (int a = 0; a < A; ++a) s += (p[a] = std::exp(m(a, col) - mx));
  for (double& x : p) x /= s;
  return p;
}

double Surrogate(const nn::Matrix& out, const Case& c, const Consts& k, const AcerLossOptions& o) {
  double loss = 0.0;
  for (int t = 0; t < c.T; ++t) {
    const std::vector<double> p = Softmax(out, t, c.A);
    const std::vector<double> pavg = Softmax(c.avg, t, c.A);
    double h = 0.0, kl = 0.0, bc = 0.0;
    for (int a = 0; a < c.A; ++a) {
      h -= p[a] * std::log(p[a]);
      kl += pavg[a] * (std::log(pavg[a]) - std::log(p[a]));
      bc += k.bc_p_adv[t][a] * std::log(p[a]);
    }
    const double q = out(c.A + c.actions[t], t);
    loss += -k.w[t] * std::log(p[c.actions[t]]) * (k.q_ret[t] - k.v[t]) - bc - o.entropy_beta * h +
            k.lambda[t] * kl + o.q_coef * 0.5 * (k.q_ret[t] - q) * (k.q_ret[t] - q);
  }
  return loss;
}

Consts ConstantsOf(const Case& c, const AcerLossOptions& o) {
  Consts k;
  std::vector<double> r, q_taken, v, rho_bar;
  std::vector<std::vector<double>> P;
  for (int t = 0; t <= c.T; ++t) {
    P.push_back(Softmax(c.out, t, c.A));
    double vt = 0.0;
    for (int a = 0; a < c.A; ++a) vt += P[t][a] * c.out(c.A + a, t);
    k.v.push_back(vt);
  }
  for (int t = 0; t < c.T; ++t) {
    const int a = c.actions[t];
    const double rho = P[t][a] / c.mu[c.A * t + a];
    r.push_back(c.rewards[t]);
    q_taken.push_back(c.out(c.A + a, t));
    v.push_back(k.v[t]);
    rho_bar.push_back(std::min(1.0, rho));
    k.w.push_back(std::min(o.truncation_c, rho));
  }
  k.q_ret.resize(c.T);
  RetraceTargets(r, q_taken, v, rho_bar, c.terminated ? 0.0 : k.v[c.T], o.gamma, k.q_ret);
  for (int t = 0; t < c.T; ++t) {
    std::vector<double> row(c.A), g(c.A), kv(c.A);
    const std::vector<double> pavg = Softmax(c.avg, t, c.A);
    for (int a = 0; a < c.A; ++a) {
      const double rho = P[t][a] / c.mu[c.A * t + a];
      const double bc = std::max(0.0, 1.0 - o.truncation_c / rho);
      row[a] = bc * P[t][a] * (c.out(c.A + a, t) - k.v[t]);
      // the ascent direction in the probabilities, and k = -pi_avg / pi
      g[a] = bc * (c.out(c.A + a, t) - k.v[t]) - o.entropy_beta * (std::log(P[t][a]) + 1.0);
      kv[a] = -pavg[a] / P[t][a];
    }
    g[c.actions[t]] += k.w[t] * (k.q_ret[t] - k.v[t]) / P[t][c.actions[t]];
    double kg = 0.0, kk = 0.0;
    for (int a = 0; a < c.A; ++a) {
      kg += kv[a] * g[a];
      kk += kv[a] * kv[a];
    }
    k.lambda.push_back(o.trust_region ? std::max(0.0, (kg - o.trust_region_delta) / kk) : 0.0);
    k.bc_p_adv.push_back(row);
  }
  return k;
}

void CheckFullGradient(bool trust_region, bool terminated, double delta) {
  const uint64_t seed = nn::testing::TestSeed(trust_region ? 41 : 42);
  Case c = RandomCase(seed);
  c.terminated = terminated;
  AcerLossOptions o;
  o.gamma = 0.9;
  o.truncation_c = 2.0;  // small, so that some rho are above it
  o.entropy_beta = 0.05;
  o.trust_region = trust_region;
  o.trust_region_delta = delta;
  nn::Matrix grad;
  AcerTerms terms;
  const Eigen::Ref<const nn::Matrix> avg(c.avg);
  const LossStats stats =
      AcerLossAndGrad(c.out, trust_region ? &avg : nullptr, c.A, c.actions, c.rewards, c.mu.data(), c.terminated, o,
                      grad, &terms);
  EXPECT_EQ(stats.samples, c.T);
  const Consts k = ConstantsOf(c, o);
  // the implementation's constants agree with the reference's
  for (int t = 0; t < c.T; ++t) {
    EXPECT_NEAR(terms.q_ret[t], k.q_ret[t], 1e-9) << "t=" << t;
    EXPECT_NEAR(terms.lambda[t], k.lambda[t], 1e-9 * (1 + k.lambda[t])) << "t=" << t;
  }
  int above_c = 0, below_c = 0, active = 0;
  for (int t = 0; t < c.T; ++t) {
    (terms.rho[t] > o.truncation_c ? above_c : below_c) += 1;
    active += terms.lambda[t] > 0.0 ? 1 : 0;
  }
  EXPECT_GT(above_c, 0) << "the case must exercise the truncation";
  EXPECT_GT(below_c, 0);
  if (trust_region) {
    EXPECT_GT(active, 0) << "the case must exercise an active trust region";
    EXPECT_LT(active, c.T) << "and an inactive one";
  }
  // the bootstrap column gets no gradient
  EXPECT_EQ(grad.col(c.T).norm(), 0.0f);
  nn::Matrix x = c.out;
  const auto loss = [&] { return Surrogate(x, c, k, o); };
  nn::testing::GradCheckOptions opt;
  opt.step = 1e-3;
  const auto r = nn::testing::CheckGradient("acer d loss / d [logits; Q]", x.data(), x.size(), grad.data(), loss, opt);
  EXPECT_TRUE(r.ok) << r.Summary();
}

TEST(AcerLoss, GradientMatchesFiniteDifferences) { CheckFullGradient(false, false, 1.0); }
TEST(AcerLoss, GradientMatchesFiniteDifferencesTerminal) { CheckFullGradient(false, true, 1.0); }
TEST(AcerLoss, TrustRegionGradientMatchesFiniteDifferences) { CheckFullGradient(true, false, 0.3); }

TEST(AcerLoss, InactiveTrustRegionChangesNothing) {
  // with the average policy equal to pi, k = -1 per action and k.g = -sum_a g_a; with a
  // large delta nothing is projected and the gradient is the one without a trust region
  Case c = RandomCase(7);
  AcerLossOptions o;
  o.trust_region_delta = 1e9;
  nn::Matrix with, without;
  o.trust_region = true;
  const Eigen::Ref<const nn::Matrix> same(c.out);
  AcerLossAndGrad(c.out, &same, c.A, c.actions, c.rewards, c.mu.data(), false, o, with);
  o.trust_region = false;
  AcerLossAndGrad(c.out, nullptr, c.A, c.actions, c.rewards, c.mu.data(), false, o, without);
  EXPECT_EQ(with, without);
}

TEST(AcerPoisson, MeanAndVarianceMatchTheRatio) {
  const uint64_t seed = nn::testing::TestSeed(5);
  Rng rng(seed);
  const int n = 20000;
  double sum = 0.0, sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const int k = SamplePoisson(rng, 4.0);
    sum += k;
    sq += static_cast<double>(k) * k;
  }
  const double mean = sum / n, var = sq / n - mean * mean;
  EXPECT_NEAR(mean, 4.0, 0.06);  // 4 standard errors (sqrt(4 / 20000) = 0.014)
  EXPECT_NEAR(var, 4.0, 0.25);
  EXPECT_EQ(SamplePoisson(rng, 0.0), 0);
}

// ---- the worker ----


using test_util::RecordingContext;
using test_util::ScriptedEnv;

nn::ModelSpec SmallSpec() {
  nn::ModelSpec spec;
  spec.hidden = {8};
  spec.head = nn::HeadKind::kPolicyQ;
  spec.value_gain = 5.0f;  // clearly non-zero Q values
  return spec;
}

std::vector<float> ParamsOf(nn::Model& m) { return {m.params(), m.params() + m.num_params()}; }

// The on-policy critic loss of one trajectory of the scripted env (steps first..first+T-1,
// observations [0.1 s, 1]) from the model's own outputs, rho = 1.
double ExpectedCriticLoss(nn::Model& model, int first, int T, bool bootstrap, double gamma, double q_coef,
                          const std::vector<int>& actions) {
  nn::Matrix obs(2, T + 1);
  for (int t = 0; t <= T; ++t) {
    obs(0, t) = 0.1f * (first + t);
    obs(1, t) = 1.0f;
  }
  const nn::Matrix out = model.Forward(obs);
  std::vector<double> r(T, 1.0), q(T), v(T + 1), ones(T, 1.0), ret(T);
  for (int t = 0; t <= T; ++t) {
    const double z0 = out(0, t), z1 = out(1, t), m = std::max(z0, z1);
    const double p0 = std::exp(z0 - m) / (std::exp(z0 - m) + std::exp(z1 - m));
    v[t] = p0 * out(2, t) + (1 - p0) * out(3, t);
    if (t < T) q[t] = out(2 + actions[t], t);
  }
  RetraceTargets(r, q, std::vector<double>(v.begin(), v.begin() + T), ones, bootstrap ? v[T] : 0.0, gamma, ret);
  double loss = 0.0;
  for (int t = 0; t < T; ++t) loss += q_coef * 0.5 * (ret[t] - q[t]) * (ret[t] - q[t]);
  return loss;
}

std::vector<int> Actions(const AcerWorker& w, size_t traj) {
  const auto& replay = w.replay();
  const int T = replay.At(traj).length;
  std::vector<float> obs(2 * (T + 1)), rewards(T), mu(2 * T);
  std::vector<int> actions(T);
  bool terminated = false;
  replay.Gather(traj, obs.data(), actions.data(), rewards.data(), mu.data(), &terminated);
  return actions;
}

class AcerWorkerBootstrap : public ::testing::TestWithParam<bool> {};

TEST_P(AcerWorkerBootstrap, EpisodeEndBootstrapsOnlyWhenTruncated) {
  const bool terminate = GetParam();
  AcerOptions options;
  options.t_max = 5;  // longer than the episode
  options.replay_ratio = 0.0;
  options.loss.gamma = 0.9;
  AcerWorker worker(options, SmallSpec(), std::make_unique<ScriptedEnv>(3, terminate), 1, 2);
  worker.model().Init(3);
  RecordingContext ctx(ParamsOf(worker.model()));
  worker.RunIteration(ctx);
  ASSERT_EQ(ctx.steps, (std::vector<int64_t>{3}));
  ASSERT_EQ(ctx.episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(ctx.episodes[0].first, 3.0);
  ASSERT_EQ(worker.replay().size(), 1u);
  EXPECT_EQ(worker.replay().At(0).terminated, terminate);
  const auto actions = Actions(worker, 0);
  const double with_bootstrap = ExpectedCriticLoss(worker.model(), 0, 3, true, 0.9, 0.5, actions);
  const double without = ExpectedCriticLoss(worker.model(), 0, 3, false, 0.9, 0.5, actions);
  ASSERT_GT(std::fabs(with_bootstrap - without), 1e-3);  // the test can tell them apart
  EXPECT_NEAR(ctx.value_losses[0], terminate ? without : with_bootstrap, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(EndKinds, AcerWorkerBootstrap, ::testing::Values(true, false),
                         [](const auto& info) { return info.param ? std::string("Terminated") : std::string("Truncated"); });

TEST(AcerWorker, RolloutsAreCutAtTmaxAndBootstrapMidEpisode) {
  AcerOptions options;
  options.t_max = 2;
  options.replay_ratio = 0.0;
  options.loss.gamma = 0.9;
  AcerWorker worker(options, SmallSpec(), std::make_unique<ScriptedEnv>(5, true), 1, 2);
  worker.model().Init(4);
  RecordingContext ctx(ParamsOf(worker.model()));
  for (int i = 0; i < 3; ++i) worker.RunIteration(ctx);
  EXPECT_EQ(ctx.steps, (std::vector<int64_t>{2, 2, 1}));  // 5 steps in trajectories of 2, 2, 1
  ASSERT_EQ(worker.replay().size(), 3u);
  // the cut trajectories continue each other: x_2 is stored once
  EXPECT_EQ(worker.replay().At(1).first_frame, worker.replay().At(0).first_frame + 2);
  EXPECT_NEAR(ctx.value_losses[0], ExpectedCriticLoss(worker.model(), 0, 2, true, 0.9, 0.5, Actions(worker, 0)), 1e-4);
  EXPECT_NEAR(ctx.value_losses[1], ExpectedCriticLoss(worker.model(), 2, 2, true, 0.9, 0.5, Actions(worker, 1)), 1e-4);
  EXPECT_NEAR(ctx.value_losses[2], ExpectedCriticLoss(worker.model(), 4, 1, false, 0.9, 0.5, Actions(worker, 2)),
              1e-4);
}

TEST(AcerWorker, ReplayCallsFollowEachOnPolicyCallAndAddNoSteps) {
  AcerOptions options;
  options.t_max = 4;
  options.replay_ratio = 4.0;
  options.replay_start = 0;
  AcerWorker worker(options, SmallSpec(), std::make_unique<ScriptedEnv>(10, true), 1, 2);
  worker.model().Init(5);
  RecordingContext ctx(ParamsOf(worker.model()));
  const int iterations = 50;
  for (int i = 0; i < iterations; ++i) worker.RunIteration(ctx);
  int on_policy = 0, replayed = 0;
  int64_t env_steps = 0;
  for (int64_t s : ctx.steps) {
    (s > 0 ? on_policy : replayed) += 1;
    env_steps += s;
  }
  EXPECT_EQ(on_policy, iterations);
  EXPECT_EQ(ctx.steps.front(), 4);  // each iteration starts with its on-policy call
  EXPECT_EQ(env_steps, 10 * (iterations / 3) + 4 * (iterations % 3));  // episodes of 4 + 4 + 2
  EXPECT_GT(replayed, 2 * iterations);   // ~4 per iteration
  EXPECT_LT(replayed, 6 * iterations);
  EXPECT_EQ(ctx.aux_syncs, on_policy + replayed);  // the trust region reads pi_avg each call
}

TEST(AcerWorker, SaveAndRestoreContinueExactly) {
  AcerOptions options;
  options.t_max = 3;
  options.replay_start = 0;
  options.replay_capacity = 20;  // wrapped by the time of the snapshot
  AcerWorker a(options, SmallSpec(), std::make_unique<ScriptedEnv>(7, false), 1, 2);
  AcerWorker b(options, SmallSpec(), std::make_unique<ScriptedEnv>(7, false), 9, 9);
  a.model().Init(6);
  RecordingContext ctx_a(ParamsOf(a.model())), ctx_b(ParamsOf(a.model()));
  for (int i = 0; i < 15; ++i) a.RunIteration(ctx_a);
  ByteWriter w;
  a.SaveState(w);
  const std::vector<uint8_t> bytes = w.Take();
  ByteReader r(bytes, "acer state");
  b.RestoreState(r);
  r.ExpectEnd();
  ctx_a.grads.clear();
  for (int i = 0; i < 10; ++i) {
    a.RunIteration(ctx_a);
    b.RunIteration(ctx_b);
  }
  EXPECT_EQ(ctx_a.grads, ctx_b.grads);
  EXPECT_GT(ctx_a.grads.size(), 10u);
}

TEST(AcerWorker, StateWithoutReplayRestoresAnEmptyReplay) {
  AcerOptions options;
  options.t_max = 3;
  options.include_replay = false;
  AcerWorker a(options, SmallSpec(), std::make_unique<ScriptedEnv>(7, false), 1, 2);
  a.model().Init(6);
  RecordingContext ctx(ParamsOf(a.model()));
  for (int i = 0; i < 5; ++i) a.RunIteration(ctx);
  ASSERT_GT(a.replay().size(), 0u);
  ByteWriter w;
  a.SaveState(w);
  const std::vector<uint8_t> bytes = w.Take();
  ByteReader r(bytes, "acer state");
  a.RestoreState(r);
  r.ExpectEnd();
  EXPECT_TRUE(a.replay().empty());
  a.RunIteration(ctx);  // and goes on from the saved observation
  EXPECT_EQ(a.replay().size(), 1u);
}

TEST(AcerWorker, PixelReplayStoresEachFrameOnceAndReplaysItExactly) {
  // CartPole from pixels (20x20, a stack of 4) with the a3c_cnn torso: the replay keeps uint8
  // frames, one per step plus a stack per episode start, and gives back the observations
  // the worker saw, bit for bit
  env::PixelOptions po;
  po.size = 20;
  po.frame_stack = 4;
  po.action_repeat = 2;
  po.noop_max = 0;
  AcerOptions options;
  options.t_max = 5;
  options.replay_ratio = 1.0;
  options.replay_start = 0;
  options.frame_stack = 4;
  options.uint8_frames = true;
  nn::ModelSpec spec;
  spec.torso = "a3c_cnn";
  spec.head = nn::HeadKind::kPolicyQ;
  AcerWorker worker(options, spec, env::MakePixelEnv("CartPole-v1", po), 1, 2);
  worker.model().Init(8);
  RecordingContext ctx(ParamsOf(worker.model()));
  for (int i = 0; i < 12; ++i) worker.RunIteration(ctx);
  const auto& replay = worker.replay();
  ASSERT_GT(ctx.episodes.size(), 0u);
  // 4 frames for each episode start (the first, and one after each end that a rollout has
  // begun since), 1 per step
  int64_t episodes = static_cast<int64_t>(ctx.episodes.size()), ended_steps = 0;
  for (const auto& e : ctx.episodes) ended_steps += e.second;
  const int64_t starts = episodes + (ended_steps == replay.steps() ? 0 : 1);
  EXPECT_EQ(replay.frames(), replay.steps() + 4 * starts);
  // the observations come back as a fresh env with the same seed makes them for the
  // recorded actions
  auto env = env::MakePixelEnv("CartPole-v1", po);
  const int obs_size = env->observation_space().Size();
  std::vector<float> obs(obs_size);
  env->Reset(1, obs);
  for (size_t i = 0; i < replay.size(); ++i) {
    const int T = replay.At(i).length;
    std::vector<float> g_obs(static_cast<size_t>(obs_size) * (T + 1)), rewards(T), mu(2 * T);
    std::vector<int> actions(T);
    bool terminated = false;
    replay.Gather(i, g_obs.data(), actions.data(), rewards.data(), mu.data(), &terminated);
    ASSERT_EQ(std::vector<float>(g_obs.begin(), g_obs.begin() + obs_size), obs) << "trajectory " << i;
    for (int t = 0; t < T; ++t) {
      env::Action a;
      a.index = actions[t];
      const env::StepResult res = env->Step(a, obs);
      ASSERT_EQ(std::vector<float>(g_obs.begin() + (t + 1) * obs_size, g_obs.begin() + (t + 2) * obs_size), obs)
          << "trajectory " << i << " step " << t;
      if (res.done()) {
        EXPECT_EQ(t, T - 1);
        EXPECT_EQ(terminated, res.terminated);
        env->Reset(std::nullopt, obs);
      }
    }
  }
}

TEST(AcerWorker, RejectsContinuousActionsAndOtherHeads) {
  AcerOptions options;
  nn::ModelSpec spec = SmallSpec();
  spec.head = nn::HeadKind::kPolicyValue;
  EXPECT_THROW(AcerWorker(options, spec, std::make_unique<ScriptedEnv>(3, true), 1, 2), InputError);
}

}  // namespace
}  // namespace asyncrl::algo
