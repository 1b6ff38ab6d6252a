#include "asyncrl/algo/a3c.h"

#include <cmath>

#include "asyncrl/nn/functional.h"
#include "asyncrl/util/error.h"

namespace asyncrl::algo {

void NStepReturns(std::span<const float> rewards, double bootstrap, double gamma, std::span<float> out) {
  ASYNCRL_CHECK_EQ(rewards.size(), out.size());
  double r = bootstrap;
  for (size_t i = rewards.size(); i-- > 0;) {
    r = rewards[i] + gamma * r;
    out[i] = static_cast<float>(r);
  }
}

LossStats A3CLossAndGrad(const nn::Matrix& output, int num_actions, std::span<const int> actions,
                         std::span<const float> returns, double entropy_beta, double value_coef, nn::Matrix& grad) {
  const int T = static_cast<int>(actions.size());
  ASYNCRL_CHECK_EQ(output.rows(), num_actions + 1);
  ASYNCRL_CHECK_LE(T, output.cols());
  ASYNCRL_CHECK_EQ(returns.size(), actions.size());
  grad.setZero(output.rows(), output.cols());
  const auto logits = output.topLeftCorner(num_actions, T);
  nn::Matrix logp;
  nn::LogSoftmax(logits, logp);
  const Eigen::RowVectorXf entropy = nn::Entropy(logits);
  LossStats stats;
  stats.samples = T;
  const float beta = static_cast<float>(entropy_beta);
  const float cv = static_cast<float>(value_coef);
  for (int t = 0; t < T; ++t) {
    const int a = actions[t];
    ASYNCRL_DCHECK(a >= 0 && a < num_actions);
    const float v = output(num_actions, t);
    const float adv = returns[t] - v;
    const float h = entropy[t];
    stats.policy_loss += -logp(a, t) * adv - beta * h;
    stats.value_loss += cv * adv * adv;
    stats.entropy += h;
    for (int i = 0; i < num_actions; ++i) {
      const float p = std::exp(logp(i, t));
      // d(-log pi(a) * adv)/dz_i = (p_i - [i == a]) * adv;  d(-beta H)/dz_i = beta p_i (log p_i + H)
      grad(i, t) = (p - (i == a ? 1.0f : 0.0f)) * adv + beta * p * (logp(i, t) + h);
    }
    grad(num_actions, t) = -2.0f * cv * adv;
  }
  stats.entropy /= std::max(T, 1);
  return stats;
}

namespace {
nn::Shape ObsShape(const env::Space& space) { return nn::Shape{space.shape}; }
}  // namespace

A3CWorker::A3CWorker(const A3COptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
                     uint64_t env_seed, uint64_t rng_seed)
    : options_(options),
      env_(std::move(env)),
      model_(model_spec, ObsShape(env_->observation_space()), env_->action_space().n),
      rng_(rng_seed),
      num_actions_(env_->action_space().n) {
  if (!env_->action_space().discrete()) {
    throw InputError(Format("a3c: env ", env_->spec().id, " has a continuous action space (",
                            env_->action_space().ToString(), "); the discrete A3C needs Discrete(n)"));
  }
  const int obs_size = env_->observation_space().Size();
  obs_.resize(obs_size);
  next_obs_.resize(obs_size);
  rollout_obs_.resize(obs_size, options_.t_max + 1);
  rollout_starts_.assign(options_.t_max + 1, 0);
  actions_.reserve(options_.t_max);
  rewards_.reserve(options_.t_max);
  returns_.resize(options_.t_max);
  probs_.resize(num_actions_);
  if (model_.recurrent()) {
    state_.Reset(model_spec.lstm);
    train_state_.Reset(model_spec.lstm);
  }
  env_->Reset(env_seed, std::span<float>(obs_.data(), obs_size));
}

int A3CWorker::SampleAction(const float* logits) {
  float max_logit = logits[0];
  for (int i = 1; i < num_actions_; ++i) max_logit = std::max(max_logit, logits[i]);
  float total = 0.0f;
  for (int i = 0; i < num_actions_; ++i) {
    probs_[i] = std::exp(logits[i] - max_logit);
    total += probs_[i];
  }
  float u = static_cast<float>(rng_.Uniform()) * total;
  for (int i = 0; i < num_actions_ - 1; ++i) {
    if (u < probs_[i]) return i;
    u -= probs_[i];
  }
  return num_actions_ - 1;
}

void A3CWorker::RunIteration(WorkerContext& ctx) {
  ctx.SyncParams(model_.params());
  const bool recurrent = model_.recurrent();
  if (recurrent) train_state_ = state_;
  actions_.clear();
  rewards_.clear();
  const auto obs_span = [](nn::Vector& v) { return std::span<float>(v.data(), static_cast<size_t>(v.size())); };

  bool terminal = false;
  bool done = false;
  int T = 0;
  while (T < options_.t_max) {
    rollout_obs_.col(T) = obs_;
    rollout_starts_[T] = episode_start_ ? 1 : 0;
    episode_start_ = false;
    const nn::Matrix& out = model_.Forward(obs_, recurrent ? &state_ : nullptr);
    const int action = SampleAction(out.data());
    env::Action act;
    act.index = action;
    const env::StepResult res = env_->Step(act, obs_span(next_obs_));
    actions_.push_back(action);
    rewards_.push_back(static_cast<float>(res.reward));
    episode_return_ += res.reward;
    ++episode_length_;
    ++T;
    if (res.done()) {
      terminal = res.terminated;
      done = true;
      rollout_obs_.col(T) = next_obs_;  // a truncated episode bootstraps from its final state
      ctx.EpisodeFinished(episode_return_, episode_length_);
      episode_return_ = 0.0;
      episode_length_ = 0;
      episode_start_ = true;
      env_->Reset(std::nullopt, obs_span(obs_));
      if (recurrent) state_.Reset(model_.spec().lstm);
      break;
    }
    obs_.swap(next_obs_);
  }
  if (!done) rollout_obs_.col(T) = obs_;  // cut at t_max: bootstrap from the current state
  rollout_starts_[T] = 0;

  // one batched forward over the rollout plus the bootstrap state, one backward
  const nn::Matrix& out = model_.Forward(rollout_obs_.leftCols(T + 1), recurrent ? &train_state_ : nullptr,
                                         rollout_starts_.data());
  const double bootstrap = terminal ? 0.0 : static_cast<double>(out(num_actions_, T));
  NStepReturns(rewards_, bootstrap, options_.gamma, std::span<float>(returns_.data(), T));
  const LossStats stats = A3CLossAndGrad(out, num_actions_, actions_, std::span<const float>(returns_.data(), T),
                                         options_.entropy_beta, options_.value_coef, grad_out_);
  model_.ZeroGrads();
  model_.Backward(grad_out_);
  ctx.SubmitGradient(model_.grads(), T, stats);
}

}  // namespace asyncrl::algo
