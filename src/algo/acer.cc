#include "asyncrl/algo/acer.h"
#include "asyncrl/algo/worker_state.h"

#include <algorithm>
#include <optional>
#include <cmath>
#include <limits>

#include "asyncrl/algo/categorical.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::algo {

void RetraceTargets(std::span<const double> rewards, std::span<const double> q_taken, std::span<const double> values,
                    std::span<const double> rho_bar, double bootstrap, double gamma, std::span<double> out) {
  const size_t T = rewards.size();
  ASYNCRL_CHECK(q_taken.size() == T && values.size() == T && rho_bar.size() == T && out.size() == T);
  double q_ret = bootstrap;
  for (size_t t = T; t-- > 0;) {
    q_ret = rewards[t] + gamma * q_ret;
    out[t] = q_ret;
    q_ret = rho_bar[t] * (q_ret - q_taken[t]) + values[t];
  }
}

double TruncatedWeight(double rho, double c) { return std::min(c, rho); }

double BiasCorrectionWeight(double pi, double mu, double c) {
  if (!(pi > 0.0)) return 0.0;
  return std::max(0.0, 1.0 - c * mu / pi);
}

double TrustRegionProject(std::span<const double> k, std::span<double> g, double delta) {
  ASYNCRL_CHECK_EQ(k.size(), g.size());
  double kg = 0.0, kk = 0.0;
  for (size_t i = 0; i < k.size(); ++i) {
    kg += k[i] * g[i];
    kk += k[i] * k[i];
  }
  if (!(kk > 0.0) || kg <= delta) return 0.0;
  const double lambda = (kg - delta) / kk;
  for (size_t i = 0; i < k.size(); ++i) g[i] -= lambda * k[i];
  return lambda;
}

namespace {
// p = softmax(z), logp = log softmax(z) of one column, in double
void SoftmaxColumn(const float* z, int A, double* p, double* logp) {
  double m = z[0];
  for (int i = 1; i < A; ++i) m = std::max(m, static_cast<double>(z[i]));
  double s = 0.0;
  for (int i = 0; i < A; ++i) s += std::exp(z[i] - m);
  const double lse = m + std::log(s);
  for (int i = 0; i < A; ++i) {
    logp[i] = z[i] - lse;
    p[i] = std::exp(logp[i]);
  }
}
}  // namespace

LossStats AcerLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, const Eigen::Ref<const nn::Matrix>* average_output, int num_actions,
                          std::span<const int> actions, std::span<const float> rewards, const float* mu,
                          bool terminated, const AcerLossOptions& o, nn::Matrix& grad, AcerTerms* terms) {
  const int A = num_actions;
  const int T = static_cast<int>(actions.size());
  ASYNCRL_CHECK_EQ(output.rows(), 2 * A);
  ASYNCRL_CHECK_LE(T + 1, output.cols());
  ASYNCRL_CHECK_EQ(rewards.size(), actions.size());
  ASYNCRL_CHECK(!o.trust_region || (average_output != nullptr && average_output->rows() == output.rows() &&
                                    average_output->cols() >= T + 1));
  AcerTerms local;
  AcerTerms& k_terms = terms != nullptr ? *terms : local;
  k_terms.q_ret.resize(T);
  k_terms.value.resize(T + 1);
  k_terms.rho.resize(T);
  k_terms.lambda.assign(T, 0.0);
  // per column: p, logp (T + 1 columns each), then per-step scratch
  std::vector<double>& scratch = k_terms.scratch;
  scratch.resize(static_cast<size_t>(2 * A) * (T + 1) + static_cast<size_t>(4 * A) + 4 * static_cast<size_t>(T));
  double* P = scratch.data();
  double* LOGP = P + static_cast<size_t>(A) * (T + 1);
  double* g = LOGP + static_cast<size_t>(A) * (T + 1);
  double* kv = g + A;
  double* pavg = kv + A;
  double* logpavg = pavg + A;
  double* r = logpavg + A;
  double* q_taken = r + T;
  double* rho_bar = q_taken + T;
  double* values = rho_bar + T;

  for (int t = 0; t <= T; ++t) {
    double* p = P + static_cast<size_t>(A) * t;
    SoftmaxColumn(output.col(t).data(), A, p, LOGP + static_cast<size_t>(A) * t);
    double v = 0.0;
    for (int a = 0; a < A; ++a) v += p[a] * output(A + a, t);
    k_terms.value[t] = v;
  }
  for (int t = 0; t < T; ++t) {
    const int a = actions[t];
    ASYNCRL_DCHECK(a >= 0 && a < A);
    const double pa = P[static_cast<size_t>(A) * t + a];
    const double ma = mu[static_cast<size_t>(A) * t + a];
    const double rho = ma > 0.0 ? pa / ma : std::numeric_limits<double>::infinity();
    k_terms.rho[t] = rho;
    r[t] = rewards[t];
    q_taken[t] = output(A + a, t);
    rho_bar[t] = std::min(1.0, rho);
    values[t] = k_terms.value[t];
  }
  const double bootstrap = terminated ? 0.0 : k_terms.value[T];
  RetraceTargets({r, static_cast<size_t>(T)}, {q_taken, static_cast<size_t>(T)}, {values, static_cast<size_t>(T)},
                 {rho_bar, static_cast<size_t>(T)}, bootstrap, o.gamma, k_terms.q_ret);

  grad.setZero(output.rows(), output.cols());
  LossStats stats;
  stats.samples = T;
  const double c = o.truncation_c, beta = o.entropy_beta;
  for (int t = 0; t < T; ++t) {
    const int a_t = actions[t];
    const double* p = P + static_cast<size_t>(A) * t;
    const double* logp = LOGP + static_cast<size_t>(A) * t;
    const float* mu_t = mu + static_cast<size_t>(A) * t;
    const double v = k_terms.value[t];
    const double adv = k_terms.q_ret[t] - v;
    const double w = TruncatedWeight(k_terms.rho[t], c);
    // g: the ascent direction w.r.t. the probabilities phi = p (free coordinates)
    double entropy = 0.0, surrogate = 0.0;
    for (int a = 0; a < A; ++a) {
      const double bc = BiasCorrectionWeight(p[a], mu_t[a], c);
      const double q_adv = output(A + a, t) - v;
      g[a] = bc * q_adv - beta * (logp[a] + 1.0);
      surrogate += bc * p[a] * logp[a] * q_adv;
      entropy -= p[a] * logp[a];
    }
    if (p[a_t] > 0.0) g[a_t] += w * adv / p[a_t];
    surrogate += w * logp[a_t] * adv;
    if (o.trust_region) {
      SoftmaxColumn(average_output->col(t).data(), A, pavg, logpavg);
      for (int a = 0; a < A; ++a) kv[a] = p[a] > 0.0 ? -pavg[a] / p[a] : 0.0;
      k_terms.lambda[t] = TrustRegionProject({kv, static_cast<size_t>(A)}, {g, static_cast<size_t>(A)},
                                             o.trust_region_delta);
    }
    // d loss / d logits = J_softmax^T (-z): p_i (-z_i + sum_j p_j z_j)
    double pz = 0.0;
    for (int a = 0; a < A; ++a) pz += p[a] * g[a];
    for (int a = 0; a < A; ++a) grad(a, t) = static_cast<float>(p[a] * (pz - g[a]));
    const double err = k_terms.q_ret[t] - q_taken[t];
    grad(A + a_t, t) = static_cast<float>(-o.q_coef * err);
    stats.policy_loss += -surrogate - beta * entropy;
    stats.value_loss += o.q_coef * 0.5 * err * err;
    stats.entropy += entropy;
  }
  stats.entropy /= std::max(T, 1);
  return stats;
}

int SamplePoisson(Rng& rng, double lambda) {
  if (!(lambda > 0.0)) return 0;
  const double limit = std::exp(-lambda);
  int n = 0;
  double prod = rng.Uniform();
  while (prod > limit) {
    ++n;
    prod *= rng.Uniform();
  }
  return n;
}

replay::TrajectoryReplayOptions AcerReplayOptions(const AcerOptions& options, const env::Space& observation_space,
                                                  int num_actions) {
  const int obs_size = observation_space.Size();
  const int stack = options.frame_stack;
  if (stack < 1 || obs_size % stack != 0) {
    throw InputError(Format("acer: an observation of ", obs_size, " values is not a stack of ", stack, " frames"));
  }
  replay::TrajectoryReplayOptions r;
  r.capacity = options.replay_capacity;
  r.max_length = options.t_max;
  r.num_actions = num_actions;
  r.frame_size = obs_size / stack;
  r.stack = stack;
  r.encoding = options.uint8_frames ? replay::TrajectoryReplayOptions::Encoding::kUint8
                                    : replay::TrajectoryReplayOptions::Encoding::kFloat;
  return r;
}

namespace {
nn::Shape ObsShape(const env::Space& space) { return nn::Shape{space.shape}; }

int DiscreteActions(const env::Env& env) {
  if (!env.action_space().discrete()) {
    throw InputError(Format("acer: env ", env.spec().id, " has action space ", env.action_space().ToString(),
                            "; ACER here is for discrete actions"));
  }
  return env.action_space().n;
}
}  // namespace

AcerWorker::AcerWorker(const AcerOptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
                       uint64_t env_seed, uint64_t rng_seed)
    : options_(options),
      env_(std::move(env)),
      model_(model_spec, ObsShape(env_->observation_space()), DiscreteActions(*env_)),
      rng_(rng_seed),
      num_actions_(model_.num_actions()),
      replay_(AcerReplayOptions(options, env_->observation_space(), num_actions_)) {
  if (model_spec.head != nn::HeadKind::kPolicyQ) {
    throw InputError(Format("acer: needs the ", nn::HeadName(nn::HeadKind::kPolicyQ), " head, not ",
                            nn::HeadName(model_spec.head)));
  }
  if (model_.recurrent()) throw InputError("acer: model.lstm must be 0 (the replay keeps no recurrent state)");
  if (options_.loss.trust_region) {
    average_ = std::make_unique<nn::Model>(model_spec, ObsShape(env_->observation_space()), num_actions_);
  }
  const int obs_size = env_->observation_space().Size();
  obs_.resize(obs_size);
  next_obs_.resize(obs_size);
  mu_.resize(num_actions_);
  batch_obs_.resize(obs_size, options_.t_max + 1);
  actions_.resize(options_.t_max);
  rewards_.resize(options_.t_max);
  batch_mu_.resize(static_cast<size_t>(num_actions_) * options_.t_max);
  grad_.resize(2 * num_actions_, options_.t_max + 1);
  env_->Reset(env_seed, std::span<float>(obs_.data(), obs_size));
}

int AcerWorker::SampleAction(const float* probs) {
  return SampleCategorical(probs, num_actions_, static_cast<float>(rng_.Uniform()));
}

void AcerWorker::RunIteration(WorkerContext& ctx) {
  ctx.SyncParams(model_.params());
  const auto span_of = [](nn::Vector& v) { return std::span<float>(v.data(), static_cast<size_t>(v.size())); };
  const int A = num_actions_;

  // the on-policy rollout, stored in the replay with mu = pi_theta'
  ctx.timer().Enter(Phase::kReplay);
  replay_.Begin(span_of(obs_));
  bool terminated = false;
  int T = 0;
  while (T < options_.t_max) {
    ctx.timer().Enter(Phase::kForward);
    const nn::MatrixMap& out = model_.Forward(obs_);
    const float total = SoftmaxWeights(out.data(), A, mu_.data());
    for (int i = 0; i < A; ++i) mu_[i] /= total;
    env::Action act;
    act.index = SampleAction(mu_.data());
    ctx.timer().Enter(Phase::kEnv);
    const env::StepResult res = env_->Step(act, span_of(next_obs_));
    ctx.timer().Enter(Phase::kReplay);
    replay_.Append(act.index, static_cast<float>(res.reward), mu_, span_of(next_obs_));
    episode_return_ += env::RawReward(*env_, res);  // logged unclipped; trained on res.reward
    ++episode_length_;
    ++T;
    if (res.done()) {
      terminated = res.terminated;  // a truncated episode bootstraps from V of its final state
      ctx.EpisodeFinished(episode_return_, episode_length_);
      episode_return_ = 0.0;
      episode_length_ = 0;
      ctx.timer().Enter(Phase::kEnv);
      env_->Reset(std::nullopt, span_of(obs_));
      break;
    }
    obs_.swap(next_obs_);
  }
  ctx.timer().Enter(Phase::kReplay);
  replay_.End(terminated);
  Update(ctx, replay_.size() - 1, T);

  // replay calls (Algorithm 1): n ~ Poisson(replay_ratio), each on a uniformly drawn trajectory
  const int n = SamplePoisson(rng_, options_.replay_ratio);
  for (int i = 0; i < n; ++i) {
    if (replay_.steps() < options_.replay_start) break;
    ctx.SyncParams(model_.params());
    Update(ctx, static_cast<size_t>(rng_.Below(replay_.size())), 0);
  }
}

void AcerWorker::Update(WorkerContext& ctx, size_t i, int64_t env_steps) {
  ctx.timer().Enter(Phase::kReplay);
  bool terminated = false;
  const int T = replay_.Gather(i, batch_obs_.data(), actions_.data(), rewards_.data(), batch_mu_.data(), &terminated);
  std::optional<Eigen::Ref<const nn::Matrix>> average_out;
  if (average_) {
    ctx.SyncAux(average_->params());
    ctx.timer().Enter(Phase::kForward);
    average_out.emplace(average_->Forward(batch_obs_.leftCols(T + 1)));
  }
  ctx.timer().Enter(Phase::kForward);
  const nn::MatrixMap& out = model_.Forward(batch_obs_.leftCols(T + 1));
  ctx.timer().Enter(Phase::kBackward);
  const LossStats stats =
      AcerLossAndGrad(out, average_out ? &*average_out : nullptr, num_actions_, std::span<const int>(actions_.data(), T),
                      std::span<const float>(rewards_.data(), T), batch_mu_.data(), terminated, options_.loss, grad_,
                      &terms_);
  model_.ZeroGrads();
  model_.Backward(grad_);
  ctx.SubmitGradient(model_.grads(), env_steps, stats);
  ctx.timer().Enter(Phase::kOther);
}

namespace {
constexpr uint32_t kAcerStateVersion = 1;
}  // namespace

// Layout: the episode state (worker_state.h), u8 has_replay, then the replay
// (TrajectoryReplay::Save) when has_replay.
void AcerWorker::SaveState(ByteWriter& w) const {
  WriteEpisodeState(w, kAcerStateVersion, rng_, *env_, obs_, episode_return_, episode_length_);
  w.WriteBool(options_.include_replay);
  if (options_.include_replay) replay_.Save(w);
}

void AcerWorker::RestoreState(ByteReader& r) {
  const EpisodeState e = ReadEpisodeState(r, "acer", kAcerStateVersion, static_cast<int>(obs_.size()));
  const bool has_replay = r.ReadBool();
  // the replay checks everything before it changes; the rest changes only after it
  if (has_replay) {
    replay_.Restore(r);
  } else {
    replay_.Clear();
  }
  env_->RestoreState(e.env_state);
  rng_.set_state(e.rng);
  obs_ = e.obs;
  episode_return_ = e.episode_return;
  episode_length_ = e.episode_length;
}

}  // namespace asyncrl::algo
