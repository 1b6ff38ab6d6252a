#include "asyncrl/runtime/trainer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "asyncrl/env/env.h"
#include "asyncrl/io/checkpoint.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/runtime/distributed.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/session.h"
#include "asyncrl/runtime/transfer.h"
#include "asyncrl/util/build_info.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

// One training session: a fresh run (resume == nullptr) or the continuation of one.
TrainResult RunSession(const io::Config& config, const TrainOptions& options, const io::Checkpoint* resume,
                       const std::string& resume_what, std::vector<std::string> notes) {
  // the workers are the parallelism: OpenCV (pixel preprocessing) runs on the calling thread
  cv::setNumThreads(0);
  RunPlan plan = MakeRunPlan(config);
  const World& world = TheWorld();
  if (world.size > 1) {
    CheckSameJob(config);
    if (world.rank != 0) {
      // rank 0 decides when the job stops, checkpoints and evaluates: a follower stops when
      // rank 0 tells it (or on its own error or signal)
      io::Config& c = plan.config;
      c.runtime.max_steps = 0;
      c.runtime.max_seconds = 0.0;
      c.runtime.target_return = NAN;
      c.runtime.stop_on_target = false;
      c.eval.every_steps = 0;
      c.checkpoint.every_seconds = 0.0;
      c.checkpoint.every_steps = 0;
    }
  }
  Session session(plan, options, resume, resume_what, std::move(notes));
  return session.Run();
}

}  // namespace
io::Config Resolve(const io::Config& config) {
  io::Config c = config;
  const env::EnvSpec spec = env::SpecOf(c.env.id);
  if (std::isnan(c.runtime.target_return) && spec.has_reward_threshold) c.runtime.target_return = spec.reward_threshold;
  // the horizon of the lr schedule and of entropy annealing is fixed when the run starts
  const bool annealed = c.optim.lr_schedule == "linear" || std::isfinite(c.a3c.entropy_final);
  if (annealed && c.optim.lr_anneal_steps == 0) c.optim.lr_anneal_steps = c.runtime.max_steps;
  // model.init_from: a run directory becomes its newest checkpoint, the file config.yaml names
  c.model.init_from = ResolveInitFrom(c.model.init_from);
  if (AlgoOf(c.algo) == Algo::kDqn && c.dqn.prioritized && c.dqn.priority_beta_steps == 0) {
    c.dqn.priority_beta_steps = c.runtime.max_steps;
  }
  return c;
}

void CheckRunnable(const io::Config& config) {
  io::Validate(config);
  ConfigureAleFor(config);  // an ALE id's ROM, before the id is looked up
  std::unique_ptr<env::Env> env;
  try {
    env::SpecOf(config.env.id);
  } catch (const InputError& e) {
    throw InputError(std::string("env.id: ") + e.what());
  }
  env = MakeEnv(config);
  const env::Space& actions = env->action_space();
  nn::Model model(MakeModelSpec(config, actions), nn::Shape{env->observation_space().shape},
                  actions.discrete() ? actions.n : actions.Size());
  AuxFor(config);
  const io::Config resolved = Resolve(config);
  optim::LrSchedule(optim::LrSchedule::Parse(resolved.optim.lr_schedule), resolved.optim.lr,
                    resolved.optim.lr_anneal_steps, resolved.optim.lr_warmup_steps);
}

int ExitCode(const TrainResult& result) {
  if (result.stop_reason == "signal") return 130;
  if (result.stop_reason == "nonfinite" || result.stop_reason == "error") return 1;  // "callback": 0
  return 0;
}

TrainResult Train(const io::Config& raw_config, const TrainOptions& options) {
  CheckRunnable(raw_config);
  return RunSession(Resolve(raw_config), options, nullptr, "", {});
}

bool IsRunLengthKey(const std::string& key) {
  return key == "runtime.max_steps" || key == "runtime.max_seconds" || key == "runtime.target_return" ||
         key == "runtime.stop_on_target" || key == "runtime.threads";
}

namespace {
// A follower rank's part of `resume`: rank 0 has found the checkpoint and the config it
// resumes with (RUN_DIR need not be on this rank's disk) and sends both.
TrainResult ResumeFollower(const ResumeOptions& options) {
  const std::string yaml = BroadcastFromRoot({});
  const std::string what = BroadcastFromRoot({});
  const std::string file = BroadcastFromRoot({});
  const io::Config config = io::ParseConfig(yaml, what + " (config from rank 0)");
  const io::Checkpoint ckpt = io::DecodeCheckpoint(
      std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(file.data()), file.size()), what + " (from rank 0)");
  TrainOptions train;
  train.run_dir = options.run_dir;
  train.console = options.console;
  train.handle_signals = options.handle_signals;
  return RunSession(config, train, &ckpt, what, {});
}
}  // namespace

TrainResult Resume(const ResumeOptions& options) {
  if (TheWorld().size > 1 && TheWorld().rank != 0) return ResumeFollower(options);
  std::error_code ec;
  const fs::path dir(options.run_dir);
  if (!fs::is_directory(dir, ec)) throw InputError("run directory '" + options.run_dir + "' does not exist");
  if (fs::is_empty(dir, ec)) throw InputError("run directory '" + options.run_dir + "' is empty");
  std::string path;
  std::vector<std::string> skipped;
  const io::Checkpoint ckpt = io::LoadNewestCheckpoint((dir / "checkpoints").string(), &path, &skipped);
  std::vector<std::string> notes;
  for (const auto& s : skipped) notes.push_back("skipping damaged " + s);
  // allowed, but exactness is only promised on the same build and CPU
  if (const std::string change = DescribeProvenanceChange(ckpt.header.provenance, ThisBuild()); !change.empty()) {
    notes.push_back(change);
  }
  const std::string what = "checkpoint " + path;
  if (std::find(Algorithms().begin(), Algorithms().end(), ckpt.header.algo) == Algorithms().end()) {
    throw InputError(what + ": algo '" + ckpt.header.algo + "' is not supported by this build");
  }
  io::Config config = io::ParseConfig(ckpt.header.config_yaml, what + " (config)");
  // config.yaml of the run directory: only run-length keys may have been edited
  const fs::path yaml = dir / "config.yaml";
  if (fs::exists(yaml, ec)) {
    const io::Config on_disk = io::LoadConfigFile(yaml.string());
    std::vector<std::string> changed;
    for (const auto& key : io::DifferingKeys(config, on_disk)) {
      if (!IsRunLengthKey(key)) changed.push_back(key);
    }
    if (!changed.empty()) {
      std::string list;
      for (const auto& k : changed) list += (list.empty() ? "" : ", ") + k;
      throw InputError(yaml.string() + " differs from the checkpoint in keys that cannot change on resume: " + list +
                       " (only runtime.max_steps, runtime.max_seconds, runtime.target_return, runtime.stop_on_target and "
                       "runtime.threads may)");
    }
    config.runtime.max_steps = on_disk.runtime.max_steps;
    config.runtime.max_seconds = on_disk.runtime.max_seconds;
    config.runtime.target_return = on_disk.runtime.target_return;
    config.runtime.stop_on_target = on_disk.runtime.stop_on_target;
    config.runtime.threads = on_disk.runtime.threads;
  }
  if (options.max_steps) config.runtime.max_steps = *options.max_steps;
  if (options.max_seconds) config.runtime.max_seconds = *options.max_seconds;
  if (options.target_return) {
    config.runtime.target_return = *options.target_return;
    config.runtime.stop_on_target = true;
  }
  if (options.threads) config.runtime.threads = *options.threads;
  io::Validate(config);
  CheckRunnable(config);
  TrainOptions train;
  train.run_dir = options.run_dir;
  train.console = options.console;
  train.handle_signals = options.handle_signals;
  train.on_metrics_row = options.on_metrics_row;
  train.stop_requested = options.stop_requested;
  const io::Config resolved = Resolve(config);
  if (TheWorld().size > 1) {
    BroadcastFromRoot(io::ToYaml(resolved));
    BroadcastFromRoot(what);
    std::ifstream in(path, std::ios::binary);
    const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    BroadcastFromRoot(file);
  }
  return RunSession(resolved, train, &ckpt, what, notes);
}

}  // namespace asyncrl::runtime
