#include "asyncrl/runtime/factory.h"

#include <cmath>

#include "asyncrl/algo/a3c.h"
#include "asyncrl/algo/acer.h"
#include "asyncrl/algo/dqn.h"
#include "asyncrl/algo/reinforce.h"
#include "asyncrl/env/guard.h"
#include "asyncrl/env/lunar_lander.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/ale.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/env/rescale_obs.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::runtime {
namespace {

nn::InitKind ParseInit(const std::string& name) {
  if (name == "orthogonal") return nn::InitKind::kOrthogonal;
  if (name == "xavier") return nn::InitKind::kXavier;
  if (name == "he") return nn::InitKind::kHe;
  throw InputError("model.init: '" + name + "' is not one of orthogonal, xavier, he");
}

// LunarLander with env.gravity / env.enable_wind / env.wind_power / env.turbulence_power
// other than Gymnasium's defaults, under the registry's time limit; null for every other
// config (io::Validate allows those keys on the two LunarLander ids only)
std::unique_ptr<env::Env> MakeLanderVariant(const io::EnvConfig& e) {
  const io::EnvConfig defaults;
  const bool variant = e.gravity != defaults.gravity || e.enable_wind != defaults.enable_wind ||
                       e.wind_power != defaults.wind_power || e.turbulence_power != defaults.turbulence_power;
  if (!variant || (e.id != "LunarLander-v3" && e.id != "LunarLanderContinuous-v3")) return nullptr;
  env::LunarLanderOptions o;
  o.continuous = e.id == "LunarLanderContinuous-v3";
  o.gravity = e.gravity;
  o.enable_wind = e.enable_wind;
  o.wind_power = e.wind_power;
  o.turbulence_power = e.turbulence_power;
  std::unique_ptr<env::Env> env = std::make_unique<env::LunarLander>(o);
  const int steps = e.max_episode_steps > 0 ? e.max_episode_steps : env::SpecOf(e.id).max_episode_steps;
  return std::make_unique<env::TimeLimit>(std::move(env), steps);
}

// A MinAtar id with env.sticky_actions and env.ramping, under the registry's time limit (or
// env.max_episode_steps); null for every other id
std::unique_ptr<env::Env> MakeMinAtarEnv(const io::EnvConfig& e) {
  if (!env::minatar::IsMinAtarId(e.id)) return nullptr;
  const env::EnvSpec spec = env::SpecOf(e.id);  // an unknown id fails here, naming the nearest
  env::minatar::MinAtarOptions o;
  if (std::isfinite(e.sticky_actions)) o.sticky_actions = e.sticky_actions;
  o.ramping = e.ramping;
  std::unique_ptr<env::Env> env = env::minatar::MakeMinAtar(e.id, o);
  const int steps = e.max_episode_steps > 0 ? e.max_episode_steps : spec.max_episode_steps;
  if (steps == 0) return env;
  return std::make_unique<env::TimeLimit>(std::move(env), steps);
}

algo::A3COptions MakeA3COptions(const io::Config& config) {
  algo::A3COptions o;
  o.t_max = config.a3c.t_max;
  o.gamma = config.a3c.gamma;
  o.entropy_beta = config.a3c.entropy_beta;
  o.value_coef = config.a3c.value_coef;
  o.entropy_final = config.a3c.entropy_final;
  o.entropy_horizon = config.optim.lr_anneal_steps > 0 ? config.optim.lr_anneal_steps : config.runtime.max_steps;
  return o;
}

algo::ReinforceOptions MakeReinforceOptions(const io::Config& config) {
  const io::ReinforceConfig& r = config.reinforce;
  algo::ReinforceOptions o;
  o.max_steps_per_update = r.max_steps_per_update;
  o.gamma = r.gamma;
  o.baseline = r.baseline == "value";
  o.normalize = r.normalize;
  o.entropy_beta = r.entropy_beta;
  o.value_coef = r.value_coef;
  return o;
}

bool IsDqnFamily(Algo algo) { return algo == Algo::kDqn || algo == Algo::kAsyncQ; }

algo::DqnOptions MakeDqnOptions(const io::Config& config) {
  const io::DqnConfig& d = config.dqn;
  algo::DqnOptions o;
  o.replay = AlgoOf(config.algo) == Algo::kDqn;
  o.target = d.target == "double" ? algo::DqnTarget::kDouble
             : d.target == "sarsa" ? algo::DqnTarget::kSarsa
                                   : algo::DqnTarget::kMax;
  o.loss = d.loss == "mse" ? algo::DqnLoss::kMse : algo::DqnLoss::kHuber;
  o.huber_delta = d.huber_delta;
  o.gamma = d.gamma;
  o.n_step = d.n_step;
  o.replay_capacity = d.replay_capacity;
  o.replay_start = d.replay_start;
  o.batch_size = d.batch_size;
  o.update_every = d.update_every;
  o.prioritized = d.prioritized;
  o.priority_alpha = d.priority_alpha;
  o.priority_beta = d.priority_beta;
  o.priority_beta_steps = d.priority_beta_steps > 0 ? d.priority_beta_steps : config.runtime.max_steps;
  o.priority_eps = d.priority_eps;
  o.include_replay = config.checkpoint.include_replay;
  o.frame_stack = config.env.pixels ? config.env.frame_stack : 1;
  o.quantized_frames = config.env.pixels;
  o.t_max = d.t_max;
  o.epsilon_start = d.epsilon_start;
  o.epsilon_final = d.epsilon_final;
  o.epsilon_steps = d.epsilon_steps;
  o.epsilon_draw = d.epsilon_draw;
  o.ez_greedy = d.ez_greedy;
  o.ez_mu = d.ez_mu;
  o.ez_max_duration = d.ez_max_duration;
  o.anneal_from_learning = d.anneal_from == "learning";
  return o;
}

algo::AcerOptions MakeAcerOptions(const io::Config& config) {
  algo::AcerOptions o;
  o.t_max = config.acer.t_max;
  o.replay_ratio = config.acer.replay_ratio;
  o.replay_capacity = config.acer.replay_capacity;
  o.replay_start = config.acer.replay_start;
  o.loss.gamma = config.acer.gamma;
  o.loss.truncation_c = config.acer.truncation_c;
  o.loss.entropy_beta = config.acer.entropy_beta;
  o.loss.q_coef = config.acer.q_coef;
  o.loss.trust_region = config.acer.trust_region;
  o.loss.trust_region_delta = config.acer.trust_region_delta;
  // pixel observations are stacks of frames x / 255: the replay keeps each uint8 frame once
  o.frame_stack = config.env.pixels ? config.env.frame_stack : 1;
  o.uint8_frames = config.env.pixels;
  o.include_replay = config.checkpoint.include_replay;
  return o;
}

// A worker's env inside the guard that turns an env's failure at run time (a throwing step
// or reset, a non-finite observation or reward) into one line naming the env, the worker
// and the step, which stops the run with stop_reason "error" (its newest checkpoint kept).
std::unique_ptr<env::Env> WorkerEnv(const io::Config& config, int i) {
  return std::make_unique<env::GuardedEnv>(MakeEnv(config), i);
}

[[noreturn]] void UnknownAlgo(const std::string& algo) {
  std::string list;
  for (const auto& a : Algorithms()) list += (list.empty() ? "" : ", ") + a;
  throw InputError("algo: '" + algo + "' is not one of " + list);
}

}  // namespace

const std::vector<std::string>& Algorithms() {
  static const std::vector<std::string> kAlgorithms = {"a3c", "acer", "dqn", "async_q", "reinforce"};
  return kAlgorithms;
}

Algo AlgoOf(const std::string& name) {
  if (name == "a3c") return Algo::kA3C;
  if (name == "acer") return Algo::kAcer;
  if (name == "dqn") return Algo::kDqn;
  if (name == "async_q") return Algo::kAsyncQ;
  if (name == "reinforce") return Algo::kReinforce;
  UnknownAlgo(name);
}

void ConfigureAleFor(const io::Config& config) {
  env::ConfigureAle({.rom_path = config.env.rom_path,
                     .full_action_space = config.env.full_action_space,
                     .episodic_life = config.env.episodic_life,
                     .obs_type = config.env.ale_obs_type},
                    config.env.id);
}

std::unique_ptr<env::Env> MakeEnv(const io::Config& config) {
  if (!config.env.pixels) {
    std::unique_ptr<env::Env> env = MakeLanderVariant(config.env);
    if (!env) env = MakeMinAtarEnv(config.env);
    if (!env) env = env::Make(config.env.id, config.env.max_episode_steps);
    // inside ClipReward: RawReward reads the outermost wrapper
    if (config.env.rescale_obs) env = std::make_unique<env::RescaleObservation>(std::move(env));
    if (config.env.vector_action_repeat > 1) {
      env = std::make_unique<env::ActionRepeat>(std::move(env), config.env.vector_action_repeat, /*max_pool=*/false);
    }
    if (config.env.reward_scale != 1.0) {
      env = std::make_unique<env::ClipReward>(std::move(env), /*sign=*/false, config.env.reward_scale);
    }
    return env;
  }
  if (config.env.rescale_obs) {
    throw InputError("env.rescale_obs is for vector observations: with env.pixels the frames are in [0, 1] already");
  }
  if (config.env.vector_action_repeat != 1) {
    throw InputError("env.vector_action_repeat is for vector observations: with env.pixels set env.action_repeat");
  }
  env::PixelOptions o;
  o.size = config.env.pixel_size;
  o.action_repeat = config.env.action_repeat;
  o.frame_stack = config.env.frame_stack;
  o.clip_reward = config.env.clip_reward;
  o.reward_scale = config.env.reward_scale;
  o.noop_max = config.env.noop_max;
  o.sticky_actions = std::isfinite(config.env.sticky_actions) ? config.env.sticky_actions : 0.0;
  o.max_episode_steps = config.env.max_episode_steps;
  return env::MakePixelEnv(config.env.id, o);
}

nn::ModelSpec MakeModelSpec(const io::Config& config, const env::Space& action_space) {
  nn::ModelSpec spec;
  spec.torso = config.model.torso;
  spec.hidden = config.model.hidden;
  spec.activation = config.model.activation;
  spec.lstm = config.model.lstm;
  spec.init = ParseInit(config.model.init);
  spec.policy_gain = config.model.policy_gain;
  spec.value_gain = config.model.value_gain;
  spec.log_std_init = config.model.log_std_init;
  switch (AlgoOf(config.algo)) {
    case Algo::kA3C:
      spec.head = algo::HeadFor(action_space);
      break;
    case Algo::kAcer:
      if (!action_space.discrete()) {
        throw InputError("algo: acer needs a discrete action space; this env's is " + action_space.ToString());
      }
      if (config.model.lstm > 0) throw InputError("model.lstm: acer needs 0 (its replay keeps no recurrent state)");
      spec.head = nn::HeadKind::kPolicyQ;
      break;
    case Algo::kDqn:
    case Algo::kAsyncQ:
      if (!action_space.discrete()) {
        throw InputError("algo: " + config.algo + " needs discrete actions; the env's are " + action_space.ToString());
      }
      spec.head = config.dqn.dueling ? nn::HeadKind::kDuelingQ : nn::HeadKind::kQ;
      break;
    case Algo::kReinforce:
      if (config.model.lstm > 0) throw InputError("model.lstm: reinforce needs 0 (its workers keep no recurrent state)");
      spec.head = algo::HeadFor(action_space);
      break;
  }
  return spec;
}

optim::AuxOptions AuxFor(const io::Config& config) {
  switch (AlgoOf(config.algo)) {
    case Algo::kA3C:
    case Algo::kReinforce:
      return {};
    case Algo::kAcer:
      // the average policy network of the trust region
      if (!config.acer.trust_region) return {};
      return {optim::AuxOptions::Kind::kAverage, config.acer.average_alpha, 0, "average"};
    case Algo::kDqn:
    case Algo::kAsyncQ:
      // the target network: soft (Polyak) after every update, or a hard copy every
      // target_update env steps
      if (config.dqn.tau > 0.0) return {optim::AuxOptions::Kind::kAverage, 1.0 - config.dqn.tau, 0, "target"};
      return {optim::AuxOptions::Kind::kPeriodicCopy, 0.0, config.dqn.target_update, "target"};
  }
  UnknownAlgo(config.algo);
}

double EvalEpsilonFor(const io::Config& config) {
  return IsDqnFamily(AlgoOf(config.algo)) ? config.dqn.eval_epsilon : 0.0;
}

std::unique_ptr<algo::Worker> MakeWorker(const io::Config& config, const nn::ModelSpec& spec, int i) {
  const uint64_t env_seed = DeriveSeed(config.runtime.seed, kStreamEnv + i);
  const uint64_t worker_seed = DeriveSeed(config.runtime.seed, kStreamWorker + i);
  switch (AlgoOf(config.algo)) {
    case Algo::kA3C:
      return std::make_unique<algo::A3CWorker>(MakeA3COptions(config), spec, WorkerEnv(config, i), env_seed,
                                               worker_seed);
    case Algo::kAcer:
      return std::make_unique<algo::AcerWorker>(MakeAcerOptions(config), spec, WorkerEnv(config, i), env_seed,
                                                worker_seed);
    case Algo::kDqn:
    case Algo::kAsyncQ:
      return std::make_unique<algo::DqnWorker>(MakeDqnOptions(config), spec, WorkerEnv(config, i), env_seed,
                                               worker_seed);
    case Algo::kReinforce:
      return std::make_unique<algo::ReinforceWorker>(MakeReinforceOptions(config), spec, WorkerEnv(config, i),
                                                     env_seed, worker_seed);
  }
  UnknownAlgo(config.algo);
}

RunPlan MakeRunPlan(const io::Config& resolved) {
  RunPlan plan;
  plan.config = resolved;
  plan.algo = AlgoOf(resolved.algo);
  const std::unique_ptr<env::Env> env = MakeEnv(resolved);
  const env::Space& actions = env->action_space();
  plan.model_spec = MakeModelSpec(resolved, actions);
  const nn::Model model(plan.model_spec, nn::Shape{env->observation_space().shape},
                        actions.discrete() ? actions.n : actions.Size());
  plan.model_signature = model.Signature();
  plan.num_params = model.num_params();
  plan.frozen = FrozenRanges(resolved, model);
  plan.aux = AuxFor(resolved);
  // auto: A3C or REINFORCE with pixels or a CNN. The worker state is serialised at every iteration start
  // then, which costs nothing next to a CNN iteration but would copy a whole replay (ACER,
  // DQN) each time; those workers pause between iterations.
  const std::string& within = resolved.checkpoint.pause_within_iteration;
  plan.pause_within_iteration =
      within == "on" ||
      (within == "auto" && (plan.algo == Algo::kA3C || plan.algo == Algo::kReinforce) &&
       (resolved.env.pixels || resolved.model.torso != "mlp"));
  return plan;
}

}  // namespace asyncrl::runtime
