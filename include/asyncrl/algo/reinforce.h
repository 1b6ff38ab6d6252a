// REINFORCE: Monte Carlo policy gradient (Williams 1992, "Simple Statistical Gradient-
// Following Algorithms for Connectionist Reinforcement Learning", the episodic REINFORCE of
// §4 with a reinforcement baseline; Sutton & Barto 2018, §13.3 and §13.4 "REINFORCE with
// Baseline"), on the same worker threads and shared RMSProp as A3C.
//
// Each iteration a worker syncs its local parameters, plays one whole episode sampling
// a ~ pi(.|s) (or up to max_steps_per_update steps of it: the cap that bounds the trajectory
// buffer), then computes one gradient of
//
//   L = sum_t [ -log pi(a_t|s_t) * psi_t  -  beta * H(pi(.|s_t))  +  c_v * (G_t - V(s_t))^2 ]
//
//   G_t = r_t + gamma * G_{t+1}                          (the Monte Carlo return)
//   G_T = 0 if s_T is terminal; otherwise (time limit, or the cap cut the episode)
//         V(s_T) with the value baseline, 0 without one
//   psi_t = G_t - V(s_t) with baseline: value (V trained on G_t by the c_v term),
//           G_t with baseline: none (no value term),
//         held constant in the policy term; optionally standardised over the update
//         (mean 0, standard deviation 1).
//
// The gamma^t factor of the discounted-objective gradient (Sutton & Barto eq. 13.8) is left
// out, as in Williams' episodic form and the common implementations: every step's action is
// weighted by the return from that step on.
//
// Without a baseline a cut episode (truncated by the env's time limit, or by the cap) is
// treated as terminal: the returns of its last steps miss what would have followed. Keep the
// cap at or above the env's step limit then, and read the bias at a time limit as part of
// what "none" is.
#pragma once

#include <cmath>
#include <memory>
#include <span>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/env/env.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::algo {

struct ReinforceOptions {
  int max_steps_per_update = 1000;  // the trajectory cap: steps per update at most
  double gamma = 0.99;
  bool baseline = true;    // learned value baseline V(s)
  bool normalize = false;  // standardise psi over each update
  double entropy_beta = 0.01;
  double value_coef = 0.5;  // with the baseline only
};

// psi_t of the update: returns minus the baseline values (values empty: no baseline),
// standardised over the T samples when normalize is set (T = 1 gives 0).
void PolicyGradientWeights(std::span<const float> returns, std::span<const float> values, bool normalize,
                           std::span<float> psi);

// The REINFORCE loss over the first T columns of a policy_value output (A + 1 rows: logits,
// value) and its gradient with respect to those outputs (same shape as output; columns >= T
// and, with value_coef 0, the value row are zero). psi holds the policy-gradient weights,
// returns the value targets G_t (read only when value_coef > 0). An empty psi means A3C's
// advantage, psi_t = returns_t - V(s_t) held constant (A3CLossAndGrad in a3c.h is this
// call). Returns the summed losses.
LossStats ReinforceLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int num_actions,
                               std::span<const int> actions, std::span<const float> psi, std::span<const float> returns,
                               double entropy_beta, double value_coef, nn::Buffer& grad);

// The same for a Gaussian policy (continuous actions) over the first T columns of a
// kGaussianValue output (2A + 1 rows: mean, log_std, value) with actions the (A x T) matrix
// of the sampled, unclipped actions; log pi and the differential entropy as in
// GaussianA3CLossAndGrad (a3c.h).
LossStats GaussianReinforceLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int action_dims,
                                       const nn::Matrix& actions, std::span<const float> psi,
                                       std::span<const float> returns, double entropy_beta, double value_coef,
                                       nn::Buffer& grad);

class ReinforceWorker : public Worker {
 public:
  // Takes ownership of env; seeds the first Reset with env_seed and draws actions from rng.
  // The model's head is the one A3C uses (HeadFor in a3c.h); recurrent models are not
  // supported (InputError).
  ReinforceWorker(const ReinforceOptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
                  uint64_t env_seed, uint64_t rng_seed);

  // One episode, or max_steps_per_update steps of it, then one gradient.
  void RunIteration(WorkerContext& ctx) override;
  size_t num_params() const override { return model_.num_params(); }
  // Between iterations the worker is at an episode start or, after a cut at the cap, inside
  // an episode: the state is the running episode's (worker_state.h); the trajectory buffer
  // is empty then, so there is nothing else to save.
  void SaveState(ByteWriter& w) const override;
  void RestoreState(ByteReader& r) override;

  nn::Model& model() override { return model_; }

 private:
  ReinforceOptions options_;
  std::unique_ptr<env::Env> env_;
  nn::Model model_;
  Rng rng_;
  bool continuous_;
  int num_actions_;  // Discrete: n; Box: action dimensions
  // the running episode
  nn::Vector obs_;
  nn::Vector next_obs_;
  double episode_return_ = 0.0;
  int64_t episode_length_ = 0;
  // the trajectory buffer, allocated once for max_steps_per_update steps
  nn::Matrix traj_obs_;  // obs_size x (cap + 1): the last used column is the bootstrap state
  std::vector<int> actions_;
  nn::Matrix continuous_actions_;  // A x cap, unclipped samples
  std::vector<float> env_action_;  // the clipped action sent to the env
  std::vector<float> action_low_, action_high_;
  std::vector<float> rewards_;
  std::vector<float> returns_;
  std::vector<float> values_;
  std::vector<float> psi_;
  nn::Buffer grad_out_;
  std::vector<float> probs_;
};

}  // namespace asyncrl::algo
