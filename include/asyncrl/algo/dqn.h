// The DQN family on the shared runtime: one worker class, two modes.
//
// Replay mode (algo `dqn`; Mnih et al. 2015, Algorithm 1, with the successors below). The
// worker acts epsilon-greedily on Q(s, .; theta), stores every step in its own transition
// replay (replay/transition_replay.h) and, once the replay holds replay_start transitions,
// submits one gradient every update_every env steps, from a minibatch of batch_size
// transitions sampled uniformly or by priority (Schaul et al. 2016):
//
//   L = (1/B) sum_j w_j * l(Q(s_j, a_j; theta) - y_j)                                 (1)
//   y_j = R_j + d_j * b(s'_j)      R_j = sum_{k<m} gamma^k r_{j+k},  d_j = gamma^m or 0 (2)
//
// Asynchronous mode (algo `async_q`; Mnih et al. 2016, Algorithm 1 and Supp. Algorithm S2).
// No replay: the worker syncs theta, acts for up to t_max steps or to the episode end, and
// submits the gradient accumulated over the rollout, every state's target being the
// forward-view return of up to n_step steps within the rollout:
//
//   L = sum_{i<T} l(Q(s_i, a_i; theta) - y_i)                                           (3)
//   y_i = sum_{k<m} gamma^k r_{i+k} + gamma^m b(s_{i+m}),  m = min(n_step, T - i)        (4)
//
// so n_step = 1 is one-step Q-learning (or Sarsa) and n_step >= t_max is n-step Q-learning,
// each state taking the longest return the rollout offers. b(s_T) = 0 when s_T is terminal;
// a truncated episode (time limit) bootstraps from its final state.
//
// The bootstrap b(s') reads the target network theta^- (the runtime's shared auxiliary
// vector, runtime::AuxFor: a hard copy every target_update env steps or a soft update):
//   kMax     b = max_a Q(s', a; theta^-)                          (Mnih et al. 2015)
//   kDouble  b = Q(s', argmax_a Q(s', a; theta); theta^-)         (van Hasselt et al. 2016)
//   kSarsa   b = Q(s', a'; theta^-), a' the action taken in s'    (Mnih et al. 2016, async Sarsa)
// and l is the Huber loss with delta (the DQN paper's error clipping to [-1, 1] at delta 1)
// or 0.5 x^2. A dueling network is the kDuelingQ head, Q = V + (A - mean A) (Wang et al.
// 2016, eq. 9).
//
// Exploration: epsilon falls linearly from epsilon_start to the worker's final epsilon over
// epsilon_steps of the global step counter T; the final epsilon is epsilon_final, or with
// epsilon_draw one of {0.1, 0.01, 0.5} drawn per worker with probabilities {0.4, 0.3, 0.3}
// (Mnih et al. 2016, Supp. §8). In replay mode the steps before replay_start are uniformly
// random (the DQN paper's replay start); with anneal_from_learning the epsilon and beta
// schedules count from the global step at which the worker's learning began (the first step
// after its warm-up), as DeepMind's DQN code counts from learn_start, else from T = 0.
// With ez_greedy (Dabney, Ostrovski & Barreto 2021, "Temporally-extended epsilon-greedy
// exploration") a random action, once epsilon picks it, is repeated for n env steps in all,
// n ~ P(n) = n^-mu / sum_{k<=N} k^-mu on 1..N = ez_max_duration; no greedy choice is made
// while it is held, and an episode's end ends it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/env/env.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/replay/transition_replay.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::algo {

enum class DqnTarget { kMax, kDouble, kSarsa };
enum class DqnLoss { kHuber, kMse };

struct DqnOptions {
  bool replay = true;  // replay mode (algo dqn) or asynchronous mode (algo async_q)
  DqnTarget target = DqnTarget::kMax;
  DqnLoss loss = DqnLoss::kHuber;
  double huber_delta = 1.0;
  double gamma = 0.99;
  int n_step = 1;
  // replay mode
  int64_t replay_capacity = 100000;
  int64_t replay_start = 10000;
  int batch_size = 32;
  int update_every = 4;
  bool prioritized = false;
  double priority_alpha = 0.6;
  double priority_beta = 0.4;  // annealed linearly to 1 over priority_beta_steps of T
  int64_t priority_beta_steps = 1000000;
  double priority_eps = 1e-6;
  bool include_replay = true;     // SaveState writes the replay
  int frame_stack = 1;            // pixel observations: frames per observation (replay storage)
  bool quantized_frames = false;  // pixel observations: frames are k / 255, stored as uint8
  // asynchronous mode
  int t_max = 5;
  // exploration
  double epsilon_start = 1.0;
  double epsilon_final = 0.1;
  int64_t epsilon_steps = 1000000;
  bool epsilon_draw = false;
  // ez-greedy: a random action is held for n ~ zeta(ez_mu) steps, n <= ez_max_duration
  bool ez_greedy = false;
  double ez_mu = 2.0;
  int64_t ez_max_duration = 10000;
  // replay mode: epsilon and beta count T from the global step at which this worker's
  // learning began (its replay reached replay_start), not from T = 0
  bool anneal_from_learning = false;
};

// Linear from start at t = 0 to end at t = steps, then end (steps <= 0: end).
double LinearSchedule(double start, double end, int64_t steps, int64_t t);

// A final epsilon from {0.1, 0.01, 0.5} with probabilities {0.4, 0.3, 0.3}: one uniform draw.
double DrawFinalEpsilon(Rng& rng);

// The cumulative distribution of the truncated zeta distribution P(n) ~ n^-mu on 1..N:
// cdf[n - 1] = P(duration <= n), cdf[N - 1] = 1.
std::vector<double> ZetaCdf(double mu, int64_t max_n);
// n in 1..cdf.size() with P(n) from ZetaCdf: the smallest n with cdf[n - 1] > u, u uniform in [0, 1).
int64_t SampleDuration(const std::vector<double>& cdf, double u);

// Index of the largest of q[0..n) (the first on ties).
int Argmax(const float* q, int n);

// b(s') for the first B = out.size() columns j of the next-state Q values (A rows, the
// target network's): kMax: max_a q_target(a, j); kDouble: q_target(argmax_a q_online(a, j), j);
// kSarsa: q_target(next_actions[j], j). q_online is read by kDouble only, next_actions by
// kSarsa only (pass anything to the others).
void BootstrapValues(DqnTarget kind, const Eigen::Ref<const nn::Matrix>& q_target,
                     const Eigen::Ref<const nn::Matrix>& q_online, std::span<const int> next_actions,
                     std::span<float> out);

// Forward-view targets of eq. (4) over a rollout of T = rewards.size() steps:
// bootstraps[i] = b(s_{i+1}) for i < T (the caller zeroes b(s_T) for a terminal s_T), and
// out[i] = sum_{k<m} gamma^k r_{i+k} + gamma^m bootstraps[i+m-1], m = min(n, T - i).
void NStepTargets(std::span<const float> rewards, std::span<const float> bootstraps, int n, double gamma,
                  std::span<float> out);

// The TD loss sum_j scale * w_j * l(q(a_j, j) - y_j) over the first B = actions.size()
// columns of q (A rows), and its gradient with respect to q written into grad (q's shape;
// only the rows of the taken actions are non-zero, columns >= B are zero). weights empty:
// all 1. td_errors (size B) receives q(a_j, j) - y_j. stats.value_loss is the weighted loss
// before scale, summed over the samples.
LossStats TdLossAndGrad(const Eigen::Ref<const nn::Matrix>& q, std::span<const int> actions, std::span<const float> targets,
                        std::span<const float> weights, DqnLoss loss, double huber_delta, double scale,
                        nn::Matrix& grad, std::span<float> td_errors);

class DqnWorker : public Worker {
 public:
  // Takes ownership of env (Discrete actions); seeds the first Reset with env_seed, draws
  // actions and minibatches from rng_seed. The model needs a kQ or kDuelingQ head.
  DqnWorker(const DqnOptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
            uint64_t env_seed, uint64_t rng_seed);

  void RunIteration(WorkerContext& ctx) override;
  size_t num_params() const override { return model_.num_params(); }
  nn::Model& model() override { return model_; }
  // RNG, env, the running episode, steps not yet counted in T, Sarsa's next action, and
  // (include_replay) the replay with its priorities. Restoring bytes written without the
  // replay leaves the replay empty; it fills again from the next episode start.
  void SaveState(ByteWriter& w) const override;
  void RestoreState(ByteReader& r) override;

  double final_epsilon() const { return final_epsilon_; }
  // ez-greedy: env steps the held random action is still taken after the next decision
  int64_t hold_left() const { return hold_left_; }
  // epsilon at global step t (counted from learning_start() with anneal_from_learning)
  double Epsilon(int64_t t) const;
  // replay mode: the global step at which this worker's first post-warm-up step was taken
  // (-1 while it is still warming up)
  int64_t learning_start() const { return learning_start_; }
  const replay::TransitionReplay* transition_replay() const { return replay_.get(); }

 private:
  void RunReplayIteration(WorkerContext& ctx);
  void RunAsyncIteration(WorkerContext& ctx);
  // epsilon-greedy: on given Q values, or on the local network's Q(obs_) (computed only
  // when the greedy action is taken)
  int Act(double epsilon, const float* q);
  int ActOnObs(double epsilon);
  // ez-greedy: a held action (true, in a) or none; with a random action just drawn, start its hold
  bool Held(int& a);
  int Explore();
  // one env step from obs_ into next_obs_, with the episode and replay bookkeeping of both modes
  env::StepResult StepEnv(int action);
  void EndEpisode(WorkerContext& ctx);
  // global step t as the epsilon and beta schedules count it
  int64_t AnnealSteps(int64_t t) const;
  std::span<float> Obs(nn::Vector& v) { return std::span<float>(v.data(), static_cast<size_t>(v.size())); }

  DqnOptions options_;
  std::unique_ptr<env::Env> env_;
  nn::Model model_;
  nn::Model target_;
  Rng rng_;
  int num_actions_;
  double final_epsilon_;
  std::unique_ptr<replay::TransitionReplay> replay_;
  // the running episode
  nn::Vector obs_, next_obs_;
  double episode_return_ = 0.0;
  int64_t episode_length_ = 0;
  int64_t pending_steps_ = 0;  // env steps taken and not yet handed to the runtime
  bool recording_ = true;      // replay: the running episode is being stored
  int next_action_ = -1;       // Sarsa: the action already chosen for obs_ (-1: none)
  // ez-greedy: the random action being held and the steps it is still held after the
  // next decision (hold_left_ = 0: none held)
  int hold_action_ = 0;
  int64_t hold_left_ = 0;
  std::vector<double> ez_cdf_;  // ZetaCdf(ez_mu, ez_max_duration) with ez_greedy, else empty
  int64_t learning_start_ = -1;  // see learning_start()
  // scratch, allocated once
  replay::TransitionBatch batch_;
  nn::Matrix rollout_obs_;  // obs_size x (t_max + 1)
  std::vector<int> actions_, next_actions_;
  std::vector<float> rewards_, bootstraps_, targets_, td_errors_;
  nn::Matrix q_target_, grad_out_;
};

}  // namespace asyncrl::algo
