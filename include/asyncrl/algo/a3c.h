// A3C: asynchronous advantage actor-critic (Mnih et al. 2016, Supplementary Algorithm S3,
// with the entropy regularisation of §4 / Supp. §8).
//
// Each iteration a worker syncs its local parameters from the server, acts for up to
// t_max steps (or to the episode end) sampling a ~ pi(.|s), and computes one gradient of
//
//   L = sum_t [ -log pi(a_t|s_t) * A_t  -  beta * H(pi(.|s_t))  +  c_v * (R_t - V(s_t))^2 ]
//
//   R_t = r_t + gamma * R_{t+1},  R_T = 0 if s_T is terminal, else V(s_T)   (n-step return)
//   A_t = R_t - V(s_t), treated as a constant in the policy term
//
// A truncated episode (time limit) is not terminal: it bootstraps from V(s_T) of the
// final observation. With c_v = 0.5 the value gradient is -(R_t - V(s_t)) dV, i.e. the
// ∂(R - V)^2/∂θ_v of Algorithm S3 scaled by 1/2, as in the common reimplementations.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/env/env.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::algo {

struct A3COptions {
  int t_max = 5;
  double gamma = 0.99;
  double entropy_beta = 0.01;
  double value_coef = 0.5;
  // entropy annealing: from entropy_beta at T = 0 linearly to entropy_final at T =
  // entropy_horizon, constant after; NaN entropy_final: no annealing
  double entropy_final = NAN;
  int64_t entropy_horizon = 0;
  double EntropyAt(int64_t t) const {
    if (std::isnan(entropy_final) || entropy_horizon <= 0) return entropy_beta;
    const double f = std::min(1.0, static_cast<double>(t) / static_cast<double>(entropy_horizon));
    return entropy_beta + (entropy_final - entropy_beta) * f;
  }
};

// out[t] = r_t + gamma * out[t+1], with out[T] = bootstrap (T = rewards.size()).
void NStepReturns(std::span<const float> rewards, double bootstrap, double gamma, std::span<float> out);

// The A3C loss over the first T columns of a policy_value output (A + 1 rows: logits,
// value), and its gradient with respect to those outputs written into grad (same shape
// as output; columns >= T are zeroed). Returns the summed losses.
LossStats A3CLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int num_actions, std::span<const int> actions,
                         std::span<const float> returns, double entropy_beta, double value_coef, nn::Buffer& grad);

// The Gaussian-policy A3C loss for continuous actions (Mnih et al. 2016, §5 MuJoCo; the
// paper's differential entropy) over the first T columns of a kGaussianValue output
// (2A + 1 rows: mean, log_std, value) with actions an (A x T) matrix of the sampled,
// unclipped actions:
//   log pi(a|s) = sum_i [ -0.5 ((a_i - mu_i) / sigma_i)^2 - log sigma_i - 0.5 log(2 pi) ]
//   H(pi(.|s))  = sum_i [ log sigma_i + 0.5 log(2 pi e) ]
// with the same policy, entropy and value terms as the discrete loss.
LossStats GaussianA3CLossAndGrad(const Eigen::Ref<const nn::Matrix>& output, int action_dims, const nn::Matrix& actions,
                                 std::span<const float> returns, double entropy_beta, double value_coef,
                                 nn::Buffer& grad);

// The head A3C needs for an env's action space.
nn::HeadKind HeadFor(const env::Space& action_space);

class A3CWorker : public Worker {
 public:
  // Takes ownership of env; seeds the first Reset with env_seed and draws actions from rng.
  // A Discrete(n) env needs a kPolicyValue head, a Box(d) env a kGaussianValue head
  // (ModelSpec::head is set accordingly by HeadFor).
  A3CWorker(const A3COptions& options, const nn::ModelSpec& model_spec, std::unique_ptr<env::Env> env,
            uint64_t env_seed, uint64_t rng_seed);

  void RunIteration(WorkerContext& ctx) override;
  size_t num_params() const override { return model_.num_params(); }
  void SaveState(ByteWriter& w) const override;
  void RestoreState(ByteReader& r) override;

  nn::Model& model() override { return model_; }

 private:
  int SampleAction(const float* logits);
  void SampleGaussian(const float* mean, const float* log_std, float* out);

  A3COptions options_;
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
  bool episode_start_ = true;
  nn::RecurrentState state_;
  // rollout scratch, allocated once
  nn::Matrix rollout_obs_;  // obs_size x (t_max + 1): the last column is the bootstrap state
  std::vector<uint8_t> rollout_starts_;
  std::vector<int> actions_;
  nn::Matrix continuous_actions_;  // A x t_max, unclipped samples
  std::vector<float> env_action_;  // the clipped action sent to the env
  std::vector<float> action_low_, action_high_;
  std::vector<float> rewards_;
  std::vector<float> returns_;
  nn::Buffer grad_out_;
  nn::RecurrentState train_state_;
  std::vector<float> probs_;
};

}  // namespace asyncrl::algo
