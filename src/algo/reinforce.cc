#include "asyncrl/algo/reinforce.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/algo/a3c.h"
#include "asyncrl/algo/categorical.h"
#include "asyncrl/algo/worker_state.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/util/error.h"

namespace asyncrl::algo {

void PolicyGradientWeights(std::span<const float> returns, std::span<const float> values, bool normalize,
                           std::span<float> psi) {
  const size_t T = returns.size();
  ASYNCRL_CHECK_EQ(psi.size(), T);
  ASYNCRL_CHECK(values.empty() || values.size() == T);
  double sum = 0.0;
  for (size_t t = 0; t < T; ++t) {
    psi[t] = values.empty() ? returns[t] : returns[t] - values[t];
    sum += psi[t];
  }
  if (!normalize || T == 0) return;
  const double mean = sum / static_cast<double>(T);
  double sq = 0.0;
  for (size_t t = 0; t < T; ++t) sq += (psi[t] - mean) * (psi[t] - mean);
  // the small constant keeps a constant psi (std 0) at 0 instead of 0 / 0
  const double inv_std = 1.0 / (std::sqrt(sq / static_cast<double>(T)) + 1e-8);
  for (size_t t = 0; t < T; ++t) psi[t] = static_cast<float>((psi[t] - mean) * inv_std);
}

LossStats ReinforceLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int num_actions,
                               std::span<const int> actions, std::span<const float> psi, std::span<const float> returns,
                               double entropy_beta, double value_coef, nn::Buffer& grad) {
  const int T = static_cast<int>(actions.size());
  ASYNCRL_CHECK_EQ(output.rows(), num_actions + 1);
  ASYNCRL_CHECK_LE(T, output.cols());
  // psi empty: A3C's advantage returns - V, held constant in the policy term (a3c.h)
  const bool advantage = psi.empty();
  if (!advantage) ASYNCRL_CHECK_EQ(psi.size(), actions.size());
  if (advantage || value_coef > 0.0) ASYNCRL_CHECK_EQ(returns.size(), actions.size());
  grad.setZero(output.rows(), output.cols());
  LossStats stats;
  stats.samples = T;
  const float beta = static_cast<float>(entropy_beta);
  const float cv = static_cast<float>(value_coef);
  for (int t = 0; t < T; ++t) {
    // log softmax and entropy of column t, shifted by the column's maximum
    const float* z = output.col(t).data();
    float m = z[0];
    for (int i = 1; i < num_actions; ++i) m = std::max(m, z[i]);
    float s = 0.0f, sz = 0.0f;
    for (int i = 0; i < num_actions; ++i) {
      const float e = std::exp(z[i] - m);
      s += e;
      sz += e * (z[i] - m);
    }
    const float lse = std::log(s);
    const float h = lse - sz / s;
    const int a = actions[t];
    ASYNCRL_DCHECK(a >= 0 && a < num_actions);
    const float w = advantage ? returns[t] - output(num_actions, t) : psi[t];
    stats.policy_loss += -(z[a] - m - lse) * w - beta * h;
    stats.entropy += h;
    for (int i = 0; i < num_actions; ++i) {
      const float logp = z[i] - m - lse;
      const float p = std::exp(logp);
      // d(-log pi(a) psi)/dz_i = (p_i - [i == a]) psi;  d(-beta H)/dz_i = beta p_i (log p_i + H)
      grad(i, t) = (p - (i == a ? 1.0f : 0.0f)) * w + beta * p * (logp + h);
    }
    if (cv > 0.0f) {
      const float err = returns[t] - output(num_actions, t);
      stats.value_loss += cv * err * err;
      grad(num_actions, t) = -2.0f * cv * err;
    }
  }
  stats.entropy /= std::max(T, 1);
  return stats;
}

LossStats GaussianReinforceLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int action_dims,
                                       const nn::Matrix& actions, std::span<const float> psi,
                                       std::span<const float> returns, double entropy_beta, double value_coef,
                                       nn::Buffer& grad) {
  const int A = action_dims;
  const bool advantage = psi.empty();  // A3C's returns - V, as in the discrete loss
  const int T = static_cast<int>(advantage ? returns.size() : psi.size());
  ASYNCRL_CHECK_EQ(output.rows(), 2 * A + 1);
  ASYNCRL_CHECK_LE(T, output.cols());
  ASYNCRL_CHECK_EQ(actions.rows(), A);
  ASYNCRL_CHECK_LE(T, actions.cols());
  if (!advantage && value_coef > 0.0) ASYNCRL_CHECK_EQ(returns.size(), psi.size());
  grad.setZero(output.rows(), output.cols());
  constexpr double kHalfLog2Pi = 0.91893853320467274178;  // 0.5 log(2 pi)
  LossStats stats;
  stats.samples = T;
  for (int t = 0; t < T; ++t) {
    const double w = advantage ? returns[t] - static_cast<double>(output(2 * A, t)) : psi[t];
    double logp = 0.0, entropy = 0.0;
    for (int i = 0; i < A; ++i) {
      const double mu = output(i, t);
      const double log_std = output(A + i, t);
      const double sigma = std::exp(log_std);
      const double z = (actions(i, t) - mu) / sigma;
      logp += -0.5 * z * z - log_std - kHalfLog2Pi;
      entropy += log_std + kHalfLog2Pi + 0.5;
      // d(-logp psi)/d mu = -psi z / sigma;  d(-logp psi - beta H)/d log_std = -psi (z^2 - 1) - beta
      grad(i, t) = static_cast<float>(-w * z / sigma);
      grad(A + i, t) = static_cast<float>(-w * (z * z - 1.0) - entropy_beta);
    }
    stats.policy_loss += -logp * w - entropy_beta * entropy;
    stats.entropy += entropy;
    if (value_coef > 0.0) {
      const double err = returns[t] - output(2 * A, t);
      stats.value_loss += value_coef * err * err;
      grad(2 * A, t) = static_cast<float>(-2.0 * value_coef * err);
    }
  }
  stats.entropy /= std::max(T, 1);
  return stats;
}

ReinforceWorker::ReinforceWorker(const ReinforceOptions& options, const nn::ModelSpec& model_spec,
                                 std::unique_ptr<env::Env> env, uint64_t env_seed, uint64_t rng_seed)
    : options_(options),
      env_(std::move(env)),
      model_(model_spec, nn::Shape{env_->observation_space().shape},
             env_->action_space().discrete() ? env_->action_space().n : env_->action_space().Size()),
      rng_(rng_seed),
      continuous_(!env_->action_space().discrete()),
      num_actions_(model_.num_actions()) {
  if (model_spec.head != HeadFor(env_->action_space())) {
    throw InputError(Format("reinforce: env ", env_->spec().id, " has action space ", env_->action_space().ToString(),
                            "; it needs the ", nn::HeadName(HeadFor(env_->action_space())), " head, not ",
                            nn::HeadName(model_spec.head)));
  }
  if (model_.recurrent()) throw InputError("model.lstm: reinforce needs 0 (its workers keep no recurrent state)");
  const int cap = options_.max_steps_per_update;
  ASYNCRL_CHECK_LE(1, cap);
  if (continuous_) {
    continuous_actions_.resize(num_actions_, cap);
    env_action_.resize(num_actions_);
    action_low_ = env_->action_space().low;
    action_high_ = env_->action_space().high;
  }
  const int obs_size = env_->observation_space().Size();
  obs_.resize(obs_size);
  next_obs_.resize(obs_size);
  traj_obs_.resize(obs_size, cap + 1);
  actions_.reserve(cap);
  rewards_.reserve(cap);
  returns_.resize(cap);
  values_.resize(cap);
  psi_.resize(cap);
  probs_.resize(num_actions_);
  env_->Reset(env_seed, std::span<float>(obs_.data(), obs_size));
}

void ReinforceWorker::RunIteration(WorkerContext& ctx) {
  ctx.SyncParams(model_.params());
  actions_.clear();
  rewards_.clear();
  const auto obs_span = [](nn::Vector& v) { return std::span<float>(v.data(), static_cast<size_t>(v.size())); };

  bool terminal = false;
  bool done = false;
  int T = 0;
  double ended_return = 0.0;
  int64_t ended_length = 0;
  while (T < options_.max_steps_per_update) {
    ctx.MayPause();
    traj_obs_.col(T) = obs_;
    ctx.timer().Enter(Phase::kForward);
    const nn::MatrixMap& out = model_.Forward(obs_);
    env::Action act;
    if (continuous_) {
      // sample from N(mu, sigma); the env gets the sample clipped to its box, the loss the sample
      float* sample = continuous_actions_.col(T).data();
      for (int i = 0; i < num_actions_; ++i) {
        sample[i] = out(i, 0) + std::exp(out(num_actions_ + i, 0)) * static_cast<float>(rng_.Normal());
        env_action_[i] = std::clamp(sample[i], action_low_[i], action_high_[i]);
      }
      act.values = env_action_;
      actions_.push_back(0);
    } else {
      const float total = SoftmaxWeights(out.data(), num_actions_, probs_.data());
      act.index = SampleCategorical(probs_.data(), num_actions_, static_cast<float>(rng_.Uniform()) * total);
      actions_.push_back(act.index);
    }
    ctx.timer().Enter(Phase::kEnv);
    const env::StepResult res = env_->Step(act, obs_span(next_obs_));
    rewards_.push_back(static_cast<float>(res.reward));
    episode_return_ += env::RawReward(*env_, res);  // logged unclipped; trained on res.reward
    ++episode_length_;
    ++T;
    if (res.done()) {
      terminal = res.terminated;
      done = true;
      traj_obs_.col(T) = next_obs_;    // a truncated episode bootstraps from its final state
      ended_return = episode_return_;  // reported after the update (WorkerContext::MayPause)
      ended_length = episode_length_;
      episode_return_ = 0.0;
      episode_length_ = 0;
      env_->Reset(std::nullopt, obs_span(obs_));
      break;
    }
    obs_.swap(next_obs_);
  }
  if (!done) traj_obs_.col(T) = obs_;  // cut at the cap: the episode goes on next iteration

  // one batched forward over the trajectory (plus the bootstrap state), one backward
  const bool baseline = options_.baseline;
  ctx.timer().Enter(Phase::kForward);
  const nn::MatrixMap& out = model_.Forward(traj_obs_.leftCols(baseline ? T + 1 : T));
  const int value_row = continuous_ ? 2 * num_actions_ : num_actions_;
  const double bootstrap = baseline && !terminal ? static_cast<double>(out(value_row, T)) : 0.0;
  ctx.timer().Enter(Phase::kBackward);
  const std::span<float> returns(returns_.data(), T);
  NStepReturns(rewards_, bootstrap, options_.gamma, returns);
  const std::span<float> values(values_.data(), baseline ? T : 0);
  for (int t = 0; t < static_cast<int>(values.size()); ++t) values[t] = out(value_row, t);
  const std::span<float> psi(psi_.data(), T);
  PolicyGradientWeights(returns, values, options_.normalize, psi);
  const double cv = baseline ? options_.value_coef : 0.0;
  const LossStats stats = continuous_ ? GaussianReinforceLossAndGrad(out, num_actions_, continuous_actions_, psi,
                                                                     returns, options_.entropy_beta, cv, grad_out_)
                                      : ReinforceLossAndGrad(out, num_actions_, actions_, psi, returns,
                                                             options_.entropy_beta, cv, grad_out_);
  model_.ZeroGrads();
  model_.Backward(grad_out_);
  ctx.timer().Enter(Phase::kOther);
  ctx.MayPause();
  ctx.SubmitGradient(model_.grads(), T, stats);
  if (done) ctx.EpisodeFinished(ended_return, ended_length);
}

namespace {
constexpr uint32_t kReinforceStateVersion = 1;
}  // namespace

void ReinforceWorker::SaveState(ByteWriter& w) const {
  WriteEpisodeState(w, kReinforceStateVersion, rng_, *env_, obs_, episode_return_, episode_length_);
}

void ReinforceWorker::RestoreState(ByteReader& r) {
  const EpisodeState e = ReadEpisodeState(r, "reinforce", kReinforceStateVersion, static_cast<int>(obs_.size()));
  // everything decoded: now change the worker
  env_->RestoreState(e.env_state);
  rng_.set_state(e.rng);
  obs_ = e.obs;
  episode_return_ = e.episode_return;
  episode_length_ = e.episode_length;
}

}  // namespace asyncrl::algo
