// Where the runtime meets the algorithms: the one place that maps a config to an env, a
// model and a worker. Adding an algorithm means a branch in each function here
// (src/runtime/factory.cc) and a Worker in algo/; the threads, the parameter server,
// checkpoints and logging stay the same for every algorithm (DESIGN.md, "one runtime").
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/env/env.h"
#include "asyncrl/io/config.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/optim/param_server.h"
#include "asyncrl/runtime/transfer.h"

namespace asyncrl::runtime {

// Seed streams, so that every derived seed is distinct.
inline constexpr uint64_t kStreamInit = 1;
inline constexpr uint64_t kStreamEnv = 1000;
inline constexpr uint64_t kStreamWorker = 100000;
inline constexpr uint64_t kStreamEval = 10000000;
inline constexpr uint64_t kStreamEpisodeLog = 20000000;  // which episodes episodes.csv samples

// The algorithms this build implements (config key `algo`).
const std::vector<std::string>& Algorithms();
enum class Algo { kA3C, kAcer, kDqn, kAsyncQ, kReinforce };
// The algorithm a config's `algo` names; throws InputError listing Algorithms() otherwise.
Algo AlgoOf(const std::string& name);

// The env of a worker: the registered env, or its pixel version (env.pixels).
std::unique_ptr<env::Env> MakeEnv(const io::Config& config);

// Hands the config's ALE keys (env.rom_path, env.full_action_space, env.episodic_life,
// env.ale_obs_type) to env::ConfigureAle (include/asyncrl/env/ale.h), registering the ROM's
// id. CheckRunnable and LoadPolicy call it before env.id is looked up.
void ConfigureAleFor(const io::Config& config);

// The network: config.model with the head the algorithm needs for the env's action space.
nn::ModelSpec MakeModelSpec(const io::Config& config, const env::Space& action_space);

// The shared auxiliary network the algorithm keeps beside the global parameters: none for
// A3C and REINFORCE, the average policy network for ACER, the target network for the DQN family.
optim::AuxOptions AuxFor(const io::Config& config);

// The epsilon of an epsilon-greedy evaluation of a run: dqn.eval_epsilon for the DQN
// family (0.05 in the DQN papers), 0 for the others.
double EvalEpsilonFor(const io::Config& config);

// Everything a session needs before it starts, derived from the resolved config once: the
// network (spec, signature, size), the auxiliary network, and where workers may pause.
struct RunPlan {
  io::Config config;  // resolved (trainer.h Resolve)
  Algo algo = Algo::kA3C;
  nn::ModelSpec model_spec;
  std::string model_signature;
  size_t num_params = 0;
  optim::AuxOptions aux;
  // checkpoint.pause_within_iteration resolved: auto is on for A3C and REINFORCE with pixels or a CNN
  bool pause_within_iteration = false;
  // model.freeze: the parameter ranges whose gradients are zeroed (runtime/transfer.h)
  std::vector<ParamRange> frozen;
};
// Throws InputError for a config that cannot run (the env, the model against its spaces).
RunPlan MakeRunPlan(const io::Config& resolved);

// Worker i of a run (its env seeded from the run seed, stream kStreamEnv + i; its own RNG
// from stream kStreamWorker + i). Throws InputError for an unknown algorithm.
std::unique_ptr<algo::Worker> MakeWorker(const io::Config& config, const nn::ModelSpec& spec, int i);
inline std::unique_ptr<algo::Worker> MakeWorker(const RunPlan& plan, int i) {
  return MakeWorker(plan.config, plan.model_spec, i);
}

}  // namespace asyncrl::runtime
