// The run configuration: one struct per YAML section, every field with a default.
// A single field table (config.cc) drives YAML parsing, --set overrides, validation,
// the resolved config.yaml of a run and docs/CONFIG.md.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace asyncrl::io {

struct EnvConfig {
  std::string id = "CartPole-v1";
  std::vector<std::string> plugins;  // env plugins loaded before id is looked up (absolute in config.yaml)
  int max_episode_steps = 0;  // 0: the registry's limit for the id
  // learning from pixels: the rendered screen, grayscale, resized, skipped and stacked
  bool pixels = false;
  int pixel_size = 84;
  int action_repeat = 4;
  int frame_stack = 4;
  bool clip_reward = true;
  double reward_scale = 1.0;  // training reward x this (after clipping); logged returns unscaled
  bool rescale_obs = false;   // vector observations: finite-bounded elements mapped onto [-1, 1]
  int vector_action_repeat = 1;  // vector observations: env steps per agent step (pixels: action_repeat)
  int noop_max = 30;
  double sticky_actions = NAN;  // NaN (YAML "auto"): 0.1 for MinAtar, 0 for pixels
  // LunarLander-v3 / LunarLanderContinuous-v3 variants, as gym.make("LunarLander-v3", ...)
  double gravity = -10.0;
  bool enable_wind = false;
  double wind_power = 15.0;
  double turbulence_power = 1.5;
  bool ramping = true;  // MinAtar's difficulty ramp
  // the ALE's Atari games (include/asyncrl/env/ale.h)
  std::string rom_path;              // a ROM file registering its ALE/<Game>-v5 (absolute in config.yaml)
  bool full_action_space = false;    // all 18 actions instead of the game's minimal set
  bool episodic_life = false;        // a lost life ends the episode (the game goes on)
  std::string ale_obs_type = "grayscale";  // grayscale | rgb screen
};

struct ModelConfig {
  std::string torso = "mlp";
  std::vector<int> hidden = {128};
  std::string activation = "relu";
  int lstm = 0;
  std::string init = "orthogonal";  // orthogonal | xavier | he
  float policy_gain = 0.01f;
  float value_gain = 1.0f;
  float log_std_init = 0.0f;  // Gaussian policies (continuous actions)
  // transfer (runtime/transfer.h): a fresh run starts from another run's network
  std::string init_from;                           // empty: off; a run directory or a checkpoint file
  std::vector<std::string> init_layers = {"all"};  // all | torso | layer names (torso.0, lstm, head)
  std::vector<std::string> freeze;                 // loaded layers whose gradients are not applied
};

struct A3CConfig {
  int t_max = 5;
  double gamma = 0.99;
  double entropy_beta = 0.01;
  double entropy_final = NAN;  // NaN (YAML "auto"): no annealing
  double value_coef = 0.5;
};

struct AcerConfig {
  int t_max = 20;  // k
  double gamma = 0.99;
  double replay_ratio = 4.0;
  int64_t replay_capacity = 50000;  // steps per worker
  int64_t replay_start = 1000;      // steps per worker
  double truncation_c = 10.0;
  double entropy_beta = 0.001;
  double q_coef = 0.5;
  bool trust_region = true;
  double trust_region_delta = 1.0;
  double average_alpha = 0.99;
};

// The DQN family: algo dqn (replay) and algo async_q (no replay); see docs/DQN.md.
struct DqnConfig {
  std::string target = "max";  // max | double | sarsa
  bool dueling = false;
  int n_step = 1;
  double gamma = 0.99;
  std::string loss = "huber";  // huber | mse
  double huber_delta = 1.0;
  int64_t target_update = 10000;  // env steps between hard target copies
  double tau = 0.0;               // > 0: soft target update instead
  // dqn (replay)
  int64_t replay_capacity = 100000;
  int64_t replay_start = 10000;
  int batch_size = 32;
  int update_every = 4;
  bool prioritized = false;
  double priority_alpha = 0.6;
  double priority_beta = 0.4;
  int64_t priority_beta_steps = 0;  // 0: runtime.max_steps
  double priority_eps = 1e-6;
  // async_q
  int t_max = 5;
  // exploration
  double epsilon_start = 1.0;
  double epsilon_final = 0.1;
  int64_t epsilon_steps = 1000000;
  bool epsilon_draw = false;
  bool ez_greedy = false;          // temporally extended epsilon-greedy (Dabney et al. 2021)
  double ez_mu = 2.0;              // its durations: P(n) proportional to n^-mu
  int64_t ez_max_duration = 10000;  // ... for n = 1..ez_max_duration
  double eval_epsilon = 0.05;
  std::string anneal_from = "start";  // start | learning: the clock of epsilon and PER beta
};

// REINFORCE (algo reinforce): Monte Carlo policy gradient, algo/reinforce.h.
struct ReinforceConfig {
  int max_steps_per_update = 1000;  // the trajectory cap
  double gamma = 0.99;
  std::string baseline = "value";  // none | value
  bool normalize = false;          // standardise the policy-gradient weights per update
  double entropy_beta = 0.01;
  double value_coef = 0.5;
};

struct OptimConfig {
  double lr = 7e-4;
  std::string lr_schedule = "constant";  // constant | linear
  int64_t lr_anneal_steps = 0;           // linear: 0 means the run's max_steps
  int64_t lr_warmup_steps = 0;           // lr rises linearly from 0 over these steps; 0: off
  double rms_decay = 0.99;
  double rms_eps = 0.1;
  double clip_norm = 40.0;  // 0 disables clipping
};

struct RuntimeConfig {
  int threads = 16;
  uint64_t seed = 0;
  int64_t max_steps = 0;       // 0: no limit
  double max_seconds = 0.0;    // 0: no limit
  double target_return = NAN;  // NaN (YAML "auto"): the env's reward threshold
  bool stop_on_target = true;
  std::string run_dir;         // empty: runs/<config name>-<UTC timestamp>
  double log_every_s = 1.0;
  int max_nonfinite = 100;     // consecutive non-finite updates before the run stops
  bool phase_timers = true;
  bool pin = false;            // worker i on core i mod ncores
  std::string episode_log = "auto";  // auto | all | none: rows of episodes.csv
  double episode_log_rate = 50.0;    // rows/s of episodes.csv in auto
};

struct CheckpointConfig {
  double every_seconds = 300.0;  // 0: no time trigger
  int64_t every_steps = 0;       // 0: no step trigger
  int keep = 3;
  bool include_replay = true;
  bool check_free_space = true;  // skip a periodic checkpoint that cannot fit
  std::string pause_within_iteration = "auto";  // auto | on | off
  std::string compression = "auto";             // auto | none | zstd | zlib (io::CheckpointWriteOptions)
};

// Evaluation during training (runtime/periodic_eval.h): an evaluator thread of its own
// plays `episodes` episodes each time the global step count passes a multiple of
// every_steps and appends a row to RUN_DIR/eval.csv.
struct EvalConfig {
  int64_t every_steps = 0;  // 0: off
  int episodes = 10;
  uint64_t seed = 0;  // start states as `asyncrl eval --seed` draws them
};

// Multi-process training (runtime/distributed.h, docs/DISTRIBUTED.md): used only when the
// job runs on more than one MPI rank (`mpirun -np R asyncrl train ...`).
struct MpiConfig {
  double exchange_every_ms = 20.0;  // a follower's exchange with rank 0
  double peer_timeout_s = 10.0;     // silence after which a rank is lost
  double start_timeout_s = 120.0;   // the first exchange (rank 0 still building its workers)
};

struct Config {
  std::string algo = "a3c";
  EnvConfig env;
  ModelConfig model;
  A3CConfig a3c;
  AcerConfig acer;
  DqnConfig dqn;
  ReinforceConfig reinforce;
  OptimConfig optim;
  RuntimeConfig runtime;
  CheckpointConfig checkpoint;
  EvalConfig eval;
  MpiConfig mpi;
};

// Parses YAML text (source names the file in messages), then applies "key.path=value"
// overrides in order, then validates. Throws InputError naming the full key path: for
// unknown keys with the nearest valid key ("a3c.tmax: unknown key (did you mean
// a3c.t_max?)"), wrong types, and out-of-range values with the allowed range.
Config ParseConfig(const std::string& yaml_text, const std::string& source,
                   const std::vector<std::string>& overrides = {});
// Reads and parses a file; a missing or unreadable file is an InputError naming it.
Config LoadConfigFile(const std::string& path, const std::vector<std::string>& overrides = {});
// Applies one "key.path=value" override (value parsed as YAML scalar or flow sequence).
void ApplyOverride(Config& config, const std::string& assignment);
// Checks every range and cross-field rule; throws InputError on the first violation.
void Validate(const Config& config);
// The fully resolved config as YAML, every key present; ParseConfig(ToYaml(c)) == c.
std::string ToYaml(const Config& config);
// The keys (full paths) whose values differ between a and b, in table order.
std::vector<std::string> DifferingKeys(const Config& a, const Config& b);
// Markdown reference of every key: path, type, default, allowed values, description.
std::string ConfigReferenceMarkdown();
// The same reference as plain text for `asyncrl config`: each key with its default, type
// and allowed values, its description on the next line. With a prefix only the keys whose
// path starts with it ("dqn", "dqn.eps"); an InputError when none does.
std::string ConfigReferenceText(const std::string& prefix = "");
// Every key path ("algo", "env.id", ..., "checkpoint.include_replay"), in ToYaml order.
std::vector<std::string> ConfigKeys();

// Field-by-field equality over every key; NaN equals NaN (target_return "auto").
bool operator==(const Config& a, const Config& b);

}  // namespace asyncrl::io
