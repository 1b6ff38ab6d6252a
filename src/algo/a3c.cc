#include "asyncrl/algo/a3c.h"

#include "asyncrl/algo/reinforce.h"
#include "asyncrl/algo/worker_state.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/algo/categorical.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/env/state_io.h"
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

// A3C's loss is the policy-gradient loss with psi = R - V(s) (held constant) and the value
// regression: the one kernel in reinforce.cc, with psi left empty
LossStats A3CLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int num_actions, std::span<const int> actions,
                         std::span<const float> returns, double entropy_beta, double value_coef, nn::Buffer& grad) {
  return ReinforceLossAndGrad(output, num_actions, actions, {}, returns, entropy_beta, value_coef, grad);
}

LossStats GaussianA3CLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int action_dims, const nn::Matrix& actions,
                                 std::span<const float> returns, double entropy_beta, double value_coef,
                                 nn::Buffer& grad) {
  return GaussianReinforceLossAndGrad(output, action_dims, actions, {}, returns, entropy_beta, value_coef, grad);
}

nn::HeadKind HeadFor(const env::Space& action_space) {
  return action_space.discrete() ? nn::HeadKind::kPolicyValue : nn::HeadKind::kGaussianValue;
}

namespace {
nn::Shape ObsShape(const env::Space& space) { return nn::Shape{space.shape}; }
}  // namespace

A3CWorker::A3CWorker(const A3COptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
                     uint64_t env_seed, uint64_t rng_seed)
    : options_(options),
      env_(std::move(env)),
      model_(model_spec, ObsShape(env_->observation_space()),
             env_->action_space().discrete() ? env_->action_space().n : env_->action_space().Size()),
      rng_(rng_seed),
      continuous_(!env_->action_space().discrete()),
      num_actions_(model_.num_actions()) {
  if (model_spec.head != HeadFor(env_->action_space())) {
    throw InputError(Format("a3c: env ", env_->spec().id, " has action space ", env_->action_space().ToString(),
                            "; it needs the ", nn::HeadName(HeadFor(env_->action_space())), " head, not ",
                            nn::HeadName(model_spec.head)));
  }
  if (continuous_) {
    continuous_actions_.resize(num_actions_, options_.t_max);
    env_action_.resize(num_actions_);
    action_low_ = env_->action_space().low;
    action_high_ = env_->action_space().high;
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
  const float total = SoftmaxWeights(logits, num_actions_, probs_.data());
  return SampleCategorical(probs_.data(), num_actions_, static_cast<float>(rng_.Uniform()) * total);
}

void A3CWorker::SampleGaussian(const float* mean, const float* log_std, float* out) {
  for (int i = 0; i < num_actions_; ++i) {
    out[i] = mean[i] + std::exp(log_std[i]) * static_cast<float>(rng_.Normal());
  }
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
  bool episode_ended = false;
  double ended_return = 0.0;
  int64_t ended_length = 0;
  while (T < options_.t_max) {
    ctx.MayPause();
    rollout_obs_.col(T) = obs_;
    rollout_starts_[T] = episode_start_ ? 1 : 0;
    episode_start_ = false;
    ctx.timer().Enter(Phase::kForward);
    const nn::MatrixMap& out = model_.Forward(obs_, recurrent ? &state_ : nullptr);
    env::Action act;
    if (continuous_) {
      // sample from N(mu, sigma); the env gets the action clipped to its box, the loss the sample
      float* sample = continuous_actions_.col(T).data();
      SampleGaussian(out.data(), out.data() + num_actions_, sample);
      for (int i = 0; i < num_actions_; ++i) env_action_[i] = std::clamp(sample[i], action_low_[i], action_high_[i]);
      act.values = env_action_;
      actions_.push_back(0);
    } else {
      act.index = SampleAction(out.data());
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
      rollout_obs_.col(T) = next_obs_;  // a truncated episode bootstraps from its final state
      episode_ended = true;  // reported after the update (see WorkerContext::MayPause)
      ended_return = episode_return_;
      ended_length = episode_length_;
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
  ctx.timer().Enter(Phase::kForward);
  const nn::MatrixMap& out = model_.Forward(rollout_obs_.leftCols(T + 1), recurrent ? &train_state_ : nullptr,
                                         rollout_starts_.data());
  const int value_row = continuous_ ? 2 * num_actions_ : num_actions_;
  const double bootstrap = terminal ? 0.0 : static_cast<double>(out(value_row, T));
  ctx.timer().Enter(Phase::kBackward);
  NStepReturns(rewards_, bootstrap, options_.gamma, std::span<float>(returns_.data(), T));
  const std::span<const float> returns(returns_.data(), T);
  const double beta = options_.EntropyAt(ctx.GlobalSteps());
  const LossStats stats =
      continuous_ ? GaussianA3CLossAndGrad(out, num_actions_, continuous_actions_, returns, beta,
                                           options_.value_coef, grad_out_)
                  : A3CLossAndGrad(out, num_actions_, actions_, returns, beta, options_.value_coef,
                                   grad_out_);
  model_.ZeroGrads();
  model_.Backward(grad_out_);
  ctx.timer().Enter(Phase::kOther);
  ctx.MayPause();
  ctx.SubmitGradient(model_.grads(), T, stats);
  if (episode_ended) ctx.EpisodeFinished(ended_return, ended_length);
}

namespace {
constexpr uint32_t kA3CStateVersion = 1;
}  // namespace

void A3CWorker::SaveState(ByteWriter& w) const {
  WriteEpisodeState(w, kA3CStateVersion, rng_, *env_, obs_, episode_return_, episode_length_);
  w.WriteBool(episode_start_);
  w.WriteBool(model_.recurrent());
  if (model_.recurrent()) {
    WriteVector(w, state_.h);
    WriteVector(w, state_.c);
  }
}

void A3CWorker::RestoreState(ByteReader& r) {
  const EpisodeState e = ReadEpisodeState(r, "a3c", kA3CStateVersion, static_cast<int>(obs_.size()));
  const bool episode_start = r.ReadBool();
  const bool recurrent = r.ReadBool();
  if (recurrent != model_.recurrent()) r.Fail("recurrent state does not match the model");
  nn::RecurrentState state = state_;
  if (recurrent) {
    ReadVectorInto(r, state.h, "LSTM h");
    ReadVectorInto(r, state.c, "LSTM c");
  }
  // everything decoded: now change the worker
  env_->RestoreState(e.env_state);
  rng_.set_state(e.rng);
  obs_ = e.obs;
  episode_return_ = e.episode_return;
  episode_length_ = e.episode_length;
  episode_start_ = episode_start;
  state_ = state;
}

}  // namespace asyncrl::algo
