// ACER: actor-critic with experience replay (Wang et al. 2017, "Sample Efficient
// Actor-Critic with Experience Replay", ICLR 2017), discrete actions (§3).
//
// One network, two heads on a shared torso (HeadKind::kPolicyQ): a softmax policy
// pi(.|x) and Q(x, .); V(x) = sum_a pi(a|x) Q(x, a) (§3.1).
//
// Each iteration (Algorithm 1): one on-policy call and then n ~ Poisson(replay_ratio)
// replay calls. The on-policy call syncs theta' <- theta, acts for up to k = t_max steps
// (to the episode end at most) sampling a ~ mu = pi_theta'(.|x), stores the trajectory with
// mu in the worker's own replay and computes a gradient on it; each replay call syncs
// again and computes a gradient on a trajectory drawn uniformly from the replay. Per
// trajectory x_0 .. x_T (Algorithm 2), with rho_t(a) = pi(a|x_t) / mu(a|x_t):
//
//   Retrace target (eq. 5, with the appendix's trace rho_bar = min(1, rho)), backwards:
//     Q_ret = 0 if x_T is terminal, else V(x_T)         (a cut or a time limit bootstraps)
//     for t = T-1 .. 0:  Q_ret <- r_t + gamma Q_ret;  target_t = Q_ret;
//                        Q_ret <- rho_bar_t (Q_ret - Q(x_t, a_t)) + V(x_t)
//   Policy gradient with truncation and bias correction (eq. 9), c = truncation_c:
//     g_t = min(c, rho_t(a_t)) grad log pi(a_t|x_t) [target_t - V(x_t)]
//         + sum_a [1 - c / rho_t(a)]_+ pi(a|x_t) grad log pi(a|x_t) [Q(x_t, a) - V(x_t)]
//     plus entropy_beta grad H(pi(.|x_t)); the weights, targets and V are constants.
//   Critic (eq. 6): q_coef * 1/2 (target_t - Q(x_t, a_t))^2.
//   Efficient trust region (§3.3, eq. 12), switchable: with phi = pi(.|x_t) (the softmax
//     probabilities: the policy statistics), g the ascent direction above in phi and
//     k = d KL[pi_avg(.|x_t) || pi(.|x_t)] / d phi = -pi_avg / pi,
//       z* = g - max(0, (k.g - delta) / |k|^2) k,
//     and z* (not g) is backpropagated through the network, per state. pi_avg is the
//     average policy network theta_avg <- alpha theta_avg + (1 - alpha) theta, which the
//     runtime keeps beside the global parameters (runtime::AuxFor); the worker reads it.
//
// Losses are summed over the steps of a trajectory, like A3C's. The on-policy gradient
// advances the global step counter by the rollout's env steps, a replay gradient by 0, so
// T counts env steps.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/env/env.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/replay/trajectory_replay.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::algo {

struct AcerLossOptions {
  double gamma = 0.99;
  double truncation_c = 10.0;  // c
  double entropy_beta = 0.001;
  double q_coef = 0.5;
  bool trust_region = true;
  double trust_region_delta = 1.0;  // delta
};

struct AcerOptions {
  int t_max = 20;  // k
  double replay_ratio = 4.0;
  int64_t replay_capacity = 50000;  // steps per worker
  int64_t replay_start = 1000;      // steps in the replay before replay calls begin
  AcerLossOptions loss;
  // the replay's observation layout: pixel observations are stacks of uint8 frames
  int frame_stack = 1;
  bool uint8_frames = false;
  bool include_replay = true;  // SaveState writes the replay (checkpoint.include_replay)
};

// out[t] = Retrace target of step t (the recursion above), for T = rewards.size() steps:
// q_taken[t] = Q(x_t, a_t), values[t] = V(x_t), rho_bar[t] = min(1, rho_t(a_t)),
// bootstrap = 0 past a terminal, else V(x_T).
void RetraceTargets(std::span<const double> rewards, std::span<const double> q_taken, std::span<const double> values,
                    std::span<const double> rho_bar, double bootstrap, double gamma, std::span<double> out);

// min(c, rho): the truncated importance weight of the taken action.
double TruncatedWeight(double rho, double c);
// [1 - c / rho(a)]_+ with rho(a) = pi / mu, written c mu / pi so that mu = 0 gives 1;
// 0 where pi = 0.
double BiasCorrectionWeight(double pi, double mu, double c);

// The efficient trust-region projection of eq. 12, in place: g <- g - lambda k with
// lambda = max(0, (k.g - delta) / |k|^2). Returns lambda (0: the constraint k.g <= delta
// holds and g is unchanged; > 0: afterwards k.g = delta).
double TrustRegionProject(std::span<const double> k, std::span<double> g, double delta);

// Per-step quantities of one AcerLossAndGrad call (tests, diagnostics).
struct AcerTerms {
  std::vector<double> q_ret;   // target_t
  std::vector<double> value;   // V(x_t), t = 0 .. T (V(x_T) included)
  std::vector<double> rho;     // rho_t(a_t)
  std::vector<double> lambda;  // the trust-region lambda of each state (0: inactive)
  std::vector<double> scratch;  // working memory, kept so that a reused AcerTerms does not allocate
};

// The ACER loss of one trajectory over the first T + 1 columns of a kPolicyQ output
// (2A rows: logits, Q; column T is x_T) and its gradient w.r.t. those outputs, written into
// grad (same shape as output; columns >= T are zero). mu is A x T (column-major).
// average_output holds the average network's output on the same columns; it is read
// (logit rows only) iff options.trust_region. Returns the summed losses; terms, if given,
// receives the per-step quantities.
LossStats AcerLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, const Eigen::Ref<const nn::Matrix>* average_output, int num_actions,
                          std::span<const int> actions, std::span<const float> rewards, const float* mu,
                          bool terminated, const AcerLossOptions& options, nn::Matrix& grad,
                          AcerTerms* terms = nullptr);

// n ~ Poisson(lambda) by multiplying uniforms (Knuth); 0 for lambda <= 0.
int SamplePoisson(Rng& rng, double lambda);

// The trajectory replay options of an ACER worker on this env.
replay::TrajectoryReplayOptions AcerReplayOptions(const AcerOptions& options, const env::Space& observation_space,
                                                  int num_actions);

class AcerWorker : public Worker {
 public:
  // Takes ownership of env (Discrete actions; model_spec.head kPolicyQ, no LSTM); seeds
  // its first Reset with env_seed and draws actions, n and replayed trajectories from rng.
  AcerWorker(const AcerOptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
             uint64_t env_seed, uint64_t rng_seed);

  void RunIteration(WorkerContext& ctx) override;
  size_t num_params() const override { return model_.num_params(); }
  nn::Model& model() override { return model_; }
  // The replay is part of the state when options.include_replay; a state without it
  // restores with an empty replay.
  void SaveState(ByteWriter& w) const override;
  void RestoreState(ByteReader& r) override;

  const replay::TrajectoryReplay& replay() const { return replay_; }

 private:
  int SampleAction(const float* probs);
  // computes and submits the gradient of replay trajectory i
  void Update(WorkerContext& ctx, size_t i, int64_t env_steps);

  AcerOptions options_;
  std::unique_ptr<env::Env> env_;
  nn::Model model_;
  std::unique_ptr<nn::Model> average_;  // the average policy network's parameters (trust region)
  Rng rng_;
  int num_actions_;
  replay::TrajectoryReplay replay_;
  // the running episode
  nn::Vector obs_, next_obs_;
  double episode_return_ = 0.0;
  int64_t episode_length_ = 0;
  // scratch, allocated once
  std::vector<float> mu_;       // mu(.|x_t) of the acting step
  nn::Matrix batch_obs_;        // obs_size x (t_max + 1)
  std::vector<int> actions_;    // t_max
  std::vector<float> rewards_;  // t_max
  std::vector<float> batch_mu_; // A x t_max
  nn::Matrix grad_;
  AcerTerms terms_;
};

}  // namespace asyncrl::algo
