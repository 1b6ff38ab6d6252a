#include "asyncrl/algo/dqn.h"
#include "asyncrl/algo/worker_state.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/env/pixels.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/nn/functional.h"
#include "asyncrl/util/error.h"

namespace asyncrl::algo {

double LinearSchedule(double start, double end, int64_t steps, int64_t t) {
  if (steps <= 0 || t >= steps) return end;
  if (t <= 0) return start;
  return start + (end - start) * (static_cast<double>(t) / static_cast<double>(steps));
}

double DrawFinalEpsilon(Rng& rng) {
  const double u = rng.Uniform();
  if (u < 0.4) return 0.1;
  if (u < 0.7) return 0.01;
  return 0.5;
}

std::vector<double> ZetaCdf(double mu, int64_t max_n) {
  if (!(mu > 0.0) || max_n < 1) throw InputError(Format("ez-greedy: mu ", mu, " and max duration ", max_n,
                                                        " must be > 0 and >= 1"));
  std::vector<double> cdf(static_cast<size_t>(max_n));
  double sum = 0.0;
  for (int64_t n = 1; n <= max_n; ++n) {
    sum += std::pow(static_cast<double>(n), -mu);
    cdf[static_cast<size_t>(n - 1)] = sum;
  }
  for (double& c : cdf) c /= sum;
  cdf.back() = 1.0;
  return cdf;
}

int64_t SampleDuration(const std::vector<double>& cdf, double u) {
  const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
  return std::min<int64_t>(static_cast<int64_t>(it - cdf.begin()) + 1, static_cast<int64_t>(cdf.size()));
}

int Argmax(const float* q, int n) {
  int best = 0;
  for (int i = 1; i < n; ++i) {
    if (q[i] > q[best]) best = i;
  }
  return best;
}

void BootstrapValues(DqnTarget kind, const Eigen::Ref<const nn::Matrix>& q_target,
                     const Eigen::Ref<const nn::Matrix>& q_online, std::span<const int> next_actions,
                     std::span<float> out) {
  const int a = static_cast<int>(q_target.rows());
  const Eigen::Index b = static_cast<Eigen::Index>(out.size());
  ASYNCRL_CHECK_LE(b, q_target.cols());
  for (Eigen::Index j = 0; j < b; ++j) {
    const float* qt = q_target.col(j).data();
    switch (kind) {
      case DqnTarget::kMax:
        out[j] = qt[Argmax(qt, a)];
        break;
      case DqnTarget::kDouble:
        ASYNCRL_DCHECK(q_online.rows() == a && q_online.cols() >= b);
        out[j] = qt[Argmax(q_online.col(j).data(), a)];
        break;
      case DqnTarget::kSarsa: {
        const int next = next_actions[static_cast<size_t>(j)];
        ASYNCRL_DCHECK(next >= 0 && next < a);
        out[j] = qt[next];
        break;
      }
    }
  }
}

void NStepTargets(std::span<const float> rewards, std::span<const float> bootstraps, int n, double gamma,
                  std::span<float> out) {
  const size_t t_len = rewards.size();
  ASYNCRL_CHECK_EQ(bootstraps.size(), t_len);
  ASYNCRL_CHECK_EQ(out.size(), t_len);
  ASYNCRL_CHECK(n >= 1, "n_step ", n);
  for (size_t i = 0; i < t_len; ++i) {
    const size_t m = std::min(static_cast<size_t>(n), t_len - i);
    double y = 0.0, g = 1.0;
    for (size_t k = 0; k < m; ++k) {
      y += g * rewards[i + k];
      g *= gamma;
    }
    out[i] = static_cast<float>(y + g * bootstraps[i + m - 1]);
  }
}

LossStats TdLossAndGrad(const Eigen::Ref<const nn::Matrix>& q, std::span<const int> actions, std::span<const float> targets,
                        std::span<const float> weights, DqnLoss loss, double huber_delta, double scale,
                        nn::Matrix& grad, std::span<float> td_errors) {
  const int b = static_cast<int>(actions.size());
  ASYNCRL_CHECK_LE(b, q.cols());
  ASYNCRL_CHECK_EQ(targets.size(), actions.size());
  ASYNCRL_CHECK_EQ(td_errors.size(), actions.size());
  ASYNCRL_CHECK(weights.empty() || weights.size() == actions.size(), "weights ", weights.size());
  grad.setZero(q.rows(), q.cols());
  nn::Matrix x(1, b), g;
  for (int j = 0; j < b; ++j) {
    ASYNCRL_DCHECK(actions[j] >= 0 && actions[j] < q.rows());
    x(0, j) = q(actions[j], j) - targets[j];
    td_errors[j] = x(0, j);
  }
  const float delta = static_cast<float>(huber_delta);
  if (loss == DqnLoss::kHuber) {
    nn::Huber(x, delta, &g);
  } else {
    nn::Mse(x, &g);
  }
  LossStats stats;
  stats.samples = b;
  for (int j = 0; j < b; ++j) {
    const double w = weights.empty() ? 1.0 : weights[j];
    const double l = loss == DqnLoss::kHuber ? nn::Huber(x.col(j), delta, nullptr) : nn::Mse(x.col(j), nullptr);
    stats.value_loss += w * l;
    grad(actions[j], j) = static_cast<float>(scale * w * g(0, j));
  }
  return stats;
}

namespace {

int ObsSize(const env::Env& env) { return env.observation_space().Size(); }

replay::TransitionReplayOptions ReplayOptions(const DqnOptions& o, int obs_size) {
  if (o.frame_stack < 1 || obs_size % o.frame_stack != 0) {
    throw InputError(Format("dqn: an observation of ", obs_size, " floats is not ", o.frame_stack, " stacked frames"));
  }
  replay::TransitionReplayOptions r;
  r.capacity = o.replay_capacity;
  r.frame_size = obs_size / o.frame_stack;
  r.stack = o.frame_stack;
  r.quantized = o.quantized_frames;
  r.n_step = o.n_step;
  r.gamma = o.gamma;
  r.prioritized = o.prioritized;
  r.alpha = o.priority_alpha;
  return r;
}

int DiscreteActions(const env::Env& env, const char* algo) {
  if (!env.action_space().discrete()) {
    throw InputError(Format(algo, ": env ", env.spec().id, " has action space ", env.action_space().ToString(),
                            "; Q-learning needs discrete actions"));
  }
  return env.action_space().n;
}

}  // namespace

DqnWorker::DqnWorker(const DqnOptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
                     uint64_t env_seed, uint64_t rng_seed)
    : options_(options),
      env_(std::move(env)),
      model_(model_spec, nn::Shape{env_->observation_space().shape},
             DiscreteActions(*env_, options.replay ? "dqn" : "async_q")),
      target_(model_spec, nn::Shape{env_->observation_space().shape}, env_->action_space().n),
      rng_(rng_seed),
      num_actions_(env_->action_space().n) {
  if (model_spec.head != nn::HeadKind::kQ && model_spec.head != nn::HeadKind::kDuelingQ) {
    throw InputError(Format("dqn: the model needs a q or dueling_q head, not ", nn::HeadName(model_spec.head)));
  }
  if (model_.recurrent()) {
    throw InputError(Format("dqn: recurrent models (model.lstm = ", model_spec.lstm,
                            ") are not supported: the replay keeps no recurrent state"));
  }
  if (options.replay && options.target == DqnTarget::kSarsa) {
    throw InputError("dqn: the sarsa target needs the action taken in s' and is for algo async_q only");
  }
  if (options.n_step < 1 || options.t_max < 1 || options.batch_size < 1 || options.update_every < 1) {
    throw InputError(Format("dqn: n_step ", options.n_step, ", t_max ", options.t_max, ", batch_size ",
                            options.batch_size, ", update_every ", options.update_every, " must all be >= 1"));
  }
  // the final epsilon comes from a stream of its own, so it does not shift the action draws
  if (options.ez_greedy) ez_cdf_ = ZetaCdf(options.ez_mu, options.ez_max_duration);
  Rng eps_rng(DeriveSeed(rng_seed, 1));
  final_epsilon_ = options.epsilon_draw ? DrawFinalEpsilon(eps_rng) : options.epsilon_final;
  const int obs_size = ObsSize(*env_);
  obs_.resize(obs_size);
  next_obs_.resize(obs_size);
  if (options.replay) {
    replay_ = std::make_unique<replay::TransitionReplay>(ReplayOptions(options, obs_size));
    targets_.resize(options.batch_size);
    bootstraps_.resize(options.batch_size);
    td_errors_.resize(options.batch_size);
  } else {
    rollout_obs_.resize(obs_size, options.t_max + 1);
    actions_.reserve(options.t_max);
    next_actions_.reserve(options.t_max);
    rewards_.reserve(options.t_max);
    bootstraps_.reserve(options.t_max);
    targets_.reserve(options.t_max);
    td_errors_.reserve(options.t_max);
  }
  env_->Reset(env_seed, Obs(obs_));
  if (replay_) replay_->BeginEpisode(Obs(obs_));
}

int64_t DqnWorker::AnnealSteps(int64_t t) const {
  if (!options_.anneal_from_learning || !replay_) return t;
  return learning_start_ < 0 ? 0 : t - learning_start_;
}

double DqnWorker::Epsilon(int64_t t) const {
  return LinearSchedule(options_.epsilon_start, final_epsilon_, options_.epsilon_steps, AnnealSteps(t));
}

bool DqnWorker::Held(int& a) {
  if (hold_left_ <= 0) return false;
  --hold_left_;
  a = hold_action_;
  return true;
}

int DqnWorker::Explore() {
  const int a = static_cast<int>(rng_.Below(static_cast<uint64_t>(num_actions_)));
  if (!ez_cdf_.empty()) {
    // ez-greedy: this step and hold_left_ more (a third draw, only with ez_greedy)
    hold_action_ = a;
    hold_left_ = SampleDuration(ez_cdf_, rng_.Uniform()) - 1;
  }
  return a;
}

int DqnWorker::Act(double epsilon, const float* q) {
  // one uniform draw per decision, a second one only for a random action
  int a = 0;
  if (Held(a)) return a;
  if (rng_.Uniform() < epsilon) return Explore();
  return Argmax(q, num_actions_);
}

int DqnWorker::ActOnObs(double epsilon) {
  int a = 0;
  if (Held(a)) return a;
  if (rng_.Uniform() < epsilon) return Explore();
  return Argmax(model_.Forward(obs_).data(), num_actions_);
}

env::StepResult DqnWorker::StepEnv(int action) {
  env::Action act;
  act.index = action;
  const env::StepResult res = env_->Step(act, Obs(next_obs_));
  episode_return_ += env::RawReward(*env_, res);  // logged unclipped; trained on res.reward
  ++episode_length_;
  ++pending_steps_;
  if (replay_ && recording_) {
    replay_->Add(action, static_cast<float>(res.reward), res.terminated, res.truncated, Obs(next_obs_));
  }
  return res;
}

void DqnWorker::EndEpisode(WorkerContext& ctx) {
  ctx.EpisodeFinished(episode_return_, episode_length_);
  episode_return_ = 0.0;
  episode_length_ = 0;
  next_action_ = -1;
  hold_left_ = 0;  // a held random action ends with its episode
  env_->Reset(std::nullopt, Obs(obs_));
  if (replay_) {
    replay_->BeginEpisode(Obs(obs_));
    recording_ = true;
  }
}

void DqnWorker::RunIteration(WorkerContext& ctx) {
  if (replay_) {
    RunReplayIteration(ctx);
  } else {
    RunAsyncIteration(ctx);
  }
}

void DqnWorker::RunReplayIteration(WorkerContext& ctx) {
  ctx.SyncParams(model_.params());
  const int64_t learn_start = std::max<int64_t>(options_.replay_start, options_.batch_size);
  for (int k = 0; k < options_.update_every; ++k) {
    // before replay_start: uniformly random actions (Mnih et al. 2015, "replay start size")
    const bool warm_up = replay_->sampleable() < learn_start;
    if (!warm_up && learning_start_ < 0) learning_start_ = ctx.GlobalSteps() + pending_steps_;
    const double epsilon = warm_up ? 1.0 : Epsilon(ctx.GlobalSteps() + pending_steps_);
    ctx.timer().Enter(Phase::kForward);
    const int a = ActOnObs(epsilon);
    ctx.timer().Enter(Phase::kEnv);  // the step, and storing it in the replay
    const env::StepResult res = StepEnv(a);
    if (res.done()) {
      EndEpisode(ctx);
    } else {
      obs_.swap(next_obs_);
    }
  }
  if (replay_->sampleable() < learn_start) {
    ctx.AddSteps(pending_steps_);
    pending_steps_ = 0;
    return;
  }

  // one minibatch update, eqs. (1) and (2)
  ctx.SyncAux(target_.params());
  const int64_t t = ctx.GlobalSteps() + pending_steps_;
  ctx.timer().Enter(Phase::kReplay);
  if (options_.prioritized) {
    const double beta = LinearSchedule(options_.priority_beta, 1.0, options_.priority_beta_steps, AnnealSteps(t));
    replay_->SamplePrioritized(options_.batch_size, beta, rng_, batch_);
  } else {
    replay_->SampleUniform(options_.batch_size, rng_, batch_);
  }
  ctx.timer().Enter(Phase::kForward);
  const nn::MatrixMap& q_next_target = target_.Forward(batch_.next_obs);
  if (options_.target == DqnTarget::kDouble) {
    const nn::MatrixMap& q_next_online = model_.Forward(batch_.next_obs);
    BootstrapValues(options_.target, q_next_target, q_next_online, {}, bootstraps_);
  } else {
    BootstrapValues(options_.target, q_next_target, q_next_target, {}, bootstraps_);
  }
  const int b = options_.batch_size;
  for (int j = 0; j < b; ++j) targets_[j] = batch_.returns[j] + batch_.discounts[j] * bootstraps_[j];
  const nn::MatrixMap& q = model_.Forward(batch_.obs);
  const std::span<const float> weights =
      options_.prioritized ? std::span<const float>(batch_.weights) : std::span<const float>();
  ctx.timer().Enter(Phase::kBackward);
  const LossStats stats = TdLossAndGrad(q, batch_.actions, targets_, weights, options_.loss, options_.huber_delta,
                                        1.0 / b, grad_out_, td_errors_);
  model_.ZeroGrads();
  model_.Backward(grad_out_);
  ctx.SubmitGradient(model_.grads(), pending_steps_, stats);
  pending_steps_ = 0;
  if (options_.prioritized) {
    ctx.timer().Enter(Phase::kReplay);
    replay_->UpdatePriorities(batch_.entries, td_errors_, options_.priority_eps);
    ctx.timer().Enter(Phase::kOther);
  }
}

void DqnWorker::RunAsyncIteration(WorkerContext& ctx) {
  ctx.SyncParams(model_.params());
  ctx.SyncAux(target_.params());
  actions_.clear();
  rewards_.clear();
  bool terminal = false, done = false;
  int T = 0;
  while (T < options_.t_max) {
    rollout_obs_.col(T) = obs_;
    ctx.timer().Enter(Phase::kForward);
    const int a = next_action_ >= 0 ? next_action_ : ActOnObs(Epsilon(ctx.GlobalSteps() + pending_steps_));
    next_action_ = -1;
    actions_.push_back(a);
    ctx.timer().Enter(Phase::kEnv);
    const env::StepResult res = StepEnv(a);
    rewards_.push_back(static_cast<float>(res.reward));
    ++T;
    if (res.done()) {
      terminal = res.terminated;
      done = true;
      rollout_obs_.col(T) = next_obs_;  // a truncated episode bootstraps from its final state
      EndEpisode(ctx);
      break;
    }
    obs_.swap(next_obs_);
  }
  if (!done) rollout_obs_.col(T) = obs_;  // cut at t_max: bootstrap from the current state

  // one batched forward over s_0..s_T (s_T only for argmax / Sarsa's a_T), eqs. (3) and (4)
  ctx.timer().Enter(Phase::kForward);
  const nn::MatrixMap& q = model_.Forward(rollout_obs_.leftCols(T + 1));
  if (options_.target == DqnTarget::kSarsa) {
    next_actions_.assign(actions_.begin() + 1, actions_.end());
    int a_last = 0;
    if (!terminal) {
      // a_T ~ epsilon-greedy(Q(s_T)): executed first in the next rollout unless the episode
      // was truncated (then it only serves the bootstrap, and starts no ez-greedy hold in
      // the episode that follows: the draw is plain epsilon-greedy)
      const double eps = Epsilon(ctx.GlobalSteps() + pending_steps_);
      if (!done) {
        a_last = Act(eps, q.col(T).data());
        next_action_ = a_last;
      } else {
        a_last = rng_.Uniform() < eps ? static_cast<int>(rng_.Below(static_cast<uint64_t>(num_actions_)))
                                      : Argmax(q.col(T).data(), num_actions_);
      }
    }
    next_actions_.push_back(a_last);
  }
  const nn::MatrixMap& q_next_target = target_.Forward(rollout_obs_.middleCols(1, T));
  bootstraps_.resize(T);
  BootstrapValues(options_.target, q_next_target, q.middleCols(1, T), next_actions_, bootstraps_);
  if (terminal) bootstraps_[T - 1] = 0.0f;
  targets_.resize(T);
  td_errors_.resize(T);
  NStepTargets(rewards_, bootstraps_, options_.n_step, options_.gamma, targets_);
  ctx.timer().Enter(Phase::kBackward);
  const LossStats stats =
      TdLossAndGrad(q, actions_, targets_, {}, options_.loss, options_.huber_delta, 1.0, grad_out_, td_errors_);
  model_.ZeroGrads();
  model_.Backward(grad_out_);
  ctx.SubmitGradient(model_.grads(), pending_steps_, stats);
  pending_steps_ = 0;
}

namespace {
// 2: the learning start (anneal_from learning) after Sarsa's next action; a version-1
// state reads as one whose learning start is not known yet (-1). 3: the ez-greedy hold
// (action, steps left) after it; an older state holds nothing.
constexpr uint32_t kDqnStateVersion = 3;
constexpr uint32_t kDqnOldestStateVersion = 1;
}  // namespace

void DqnWorker::SaveState(ByteWriter& w) const {
  WriteEpisodeState(w, kDqnStateVersion, rng_, *env_, obs_, episode_return_, episode_length_);
  w.WriteI64(pending_steps_);
  w.WriteF64(final_epsilon_);
  w.WriteI32(next_action_);
  w.WriteI64(learning_start_);
  w.WriteI32(hold_action_);
  w.WriteI64(hold_left_);
  w.WriteBool(recording_);
  w.WriteBool(replay_ != nullptr);
  if (replay_) {
    w.WriteBool(options_.include_replay);
    if (options_.include_replay) replay_->Save(w);
  }
}

void DqnWorker::RestoreState(ByteReader& r) {
  const EpisodeState e =
      ReadEpisodeState(r, "dqn", kDqnStateVersion, static_cast<int>(obs_.size()), kDqnOldestStateVersion);
  const int64_t pending_steps = r.ReadI64();
  const double final_epsilon = r.ReadF64();
  const int next_action = r.ReadI32();
  const int64_t learning_start = e.version >= 2 ? r.ReadI64() : -1;
  const int hold_action = e.version >= 3 ? r.ReadI32() : 0;
  const int64_t hold_left = e.version >= 3 ? r.ReadI64() : 0;
  const bool recording = r.ReadBool();
  const bool has_replay = r.ReadBool();
  if (pending_steps < 0) r.Fail("negative step count");
  if (!(final_epsilon >= 0.0 && final_epsilon <= 1.0)) r.Fail(Format("final epsilon ", final_epsilon));
  if (next_action < -1 || next_action >= num_actions_) r.Fail(Format("next action ", next_action));
  if (learning_start < -1) r.Fail(Format("learning start ", learning_start));
  if (hold_action < 0 || hold_action >= num_actions_ || hold_left < 0 || hold_left >= 1000000) {
    r.Fail(Format("ez-greedy hold of action ", hold_action, " for ", hold_left, " more steps"));
  }
  if (has_replay != (replay_ != nullptr)) {
    r.Fail(has_replay ? "the state has a replay, this worker (async_q) has none"
                      : "the state has no replay, this worker (dqn) needs one");
  }
  bool replay_restored = false;
  if (has_replay) {
    replay_restored = r.ReadBool();
    if (replay_restored) replay_->Restore(r);  // checks its bytes before changing anything
  }
  // everything decoded: now change the worker
  env_->RestoreState(e.env_state);
  rng_.set_state(e.rng);
  obs_ = e.obs;
  episode_return_ = e.episode_return;
  episode_length_ = e.episode_length;
  pending_steps_ = pending_steps;
  final_epsilon_ = final_epsilon;
  next_action_ = next_action;
  learning_start_ = learning_start;
  hold_action_ = hold_action;
  hold_left_ = hold_left;
  recording_ = recording;
  if (replay_ && !replay_restored) {
    // saved without its replay: start empty, recording from the next episode start (an
    // episode's first observation must be its first entry for the frame stacks)
    replay_->Clear();
    recording_ = episode_length_ == 0;
    if (recording_) replay_->BeginEpisode(Obs(obs_));
  }
}

}  // namespace asyncrl::algo
