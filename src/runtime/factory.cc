#include "asyncrl/runtime/factory.h"

#include "asyncrl/algo/a3c.h"
#include "asyncrl/env/pixels.h"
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

[[noreturn]] void UnknownAlgo(const std::string& algo) {
  std::string list;
  for (const auto& a : Algorithms()) list += (list.empty() ? "" : ", ") + a;
  throw InputError("algo: '" + algo + "' is not one of " + list);
}

}  // namespace

const std::vector<std::string>& Algorithms() {
  static const std::vector<std::string> kAlgorithms = {"a3c"};
  return kAlgorithms;
}

std::unique_ptr<env::Env> MakeEnv(const io::Config& config) {
  if (!config.env.pixels) return env::Make(config.env.id, config.env.max_episode_steps);
  env::PixelOptions o;
  o.size = config.env.pixel_size;
  o.action_repeat = config.env.action_repeat;
  o.frame_stack = config.env.frame_stack;
  o.clip_reward = config.env.clip_reward;
  o.noop_max = config.env.noop_max;
  o.sticky_actions = config.env.sticky_actions;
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
  if (config.algo == "a3c") {
    spec.head = algo::HeadFor(action_space);
  } else {
    UnknownAlgo(config.algo);
  }
  return spec;
}

optim::AuxOptions AuxFor(const io::Config& config) {
  if (config.algo == "a3c") return {};
  UnknownAlgo(config.algo);
}

std::unique_ptr<algo::Worker> MakeWorker(const io::Config& config, const nn::ModelSpec& spec, int i) {
  const uint64_t env_seed = DeriveSeed(config.runtime.seed, kStreamEnv + i);
  const uint64_t worker_seed = DeriveSeed(config.runtime.seed, kStreamWorker + i);
  if (config.algo == "a3c") {
    return std::make_unique<algo::A3CWorker>(MakeA3COptions(config), spec, MakeEnv(config), env_seed, worker_seed);
  }
  UnknownAlgo(config.algo);
}

}  // namespace asyncrl::runtime
