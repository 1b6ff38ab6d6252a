#include "asyncrl/io/config.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <variant>

#include "asyncrl/util/error.h"
#include "asyncrl/util/strings.h"

namespace asyncrl::io {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// the values a numeric field (or each element of a list field) accepts
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = true;
  bool hi_open = true;

  bool Contains(double v) const {
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;  // false for NaN
  }
};

Range Closed(double lo, double hi) { return {lo, hi, false, false}; }
Range Open(double lo, double hi) { return {lo, hi, true, true}; }
Range AtLeast(double lo) { return {lo, kInf, false, true}; }
Range Above(double lo) { return {lo, kInf, true, true}; }
Range LeftOpen(double lo, double hi) { return {lo, hi, true, false}; }   // (lo, hi]
Range RightOpen(double lo, double hi) { return {lo, hi, false, true}; }  // [lo, hi)
Range Finite() { return {}; }

// where a field lives inside Config; the variant alternative is the field's type
using Ref = std::variant<int*, int64_t*, uint64_t*, float*, double*, bool*, std::string*, std::vector<int>*,
                         std::vector<std::string>*>;
using RefFn = Ref (*)(Config&);

template <auto kSection>
struct In {
  template <auto kMember>
  static Ref At(Config& c) {
    return &((c.*kSection).*kMember);
  }
};

template <auto kMember>
Ref Top(Config& c) {
  return &(c.*kMember);
}

// one row of a section table
struct Field {
  std::string key;   // "t_max"
  std::string path;  // "a3c.t_max"; filled in by Sections()
  RefFn ref = nullptr;
  Range range;                       // numbers; list fields: each element
  std::vector<std::string> choices;  // strings: non-empty means one of these
  bool auto_allowed = false;         // a double that may be "auto" (NaN)
  std::string description;
};

struct Section {
  std::string name;  // empty for the top-level keys
  std::string description;
  std::vector<Field> fields;
};

Field Number(std::string key, RefFn ref, Range range, std::string description) {
  Field f;
  f.key = std::move(key);
  f.ref = ref;
  f.range = range;
  f.description = std::move(description);
  return f;
}

Field Text(std::string key, RefFn ref, std::string description) {
  return Number(std::move(key), ref, Finite(), std::move(description));
}

Field Flag(std::string key, RefFn ref, std::string description) {
  return Text(std::move(key), ref, std::move(description));
}

// a list of names; a single name may be written without brackets ("all" = [all])
Field Names(std::string key, RefFn ref, std::string description) {
  return Text(std::move(key), ref, std::move(description));
}

Field Choice(std::string key, RefFn ref, std::vector<std::string> choices, std::string description) {
  Field f = Text(std::move(key), ref, std::move(description));
  f.choices = std::move(choices);
  return f;
}

Field NumberOrAuto(std::string key, RefFn ref, std::string description) {
  Field f = Text(std::move(key), ref, std::move(description));
  f.auto_allowed = true;
  return f;
}

// ---- the tables: one per section, in the order of config.yaml and docs/CONFIG.md ----
// An algorithm (acer, dqn) adds its struct to config.h, a table here, a row in
// Sections() and its name to the choices of "algo".

std::vector<Field> TopFields() {
  return {
      Choice("algo", Top<&Config::algo>, {"a3c", "acer", "dqn", "async_q", "reinforce"},
             "Learning algorithm; its section (e.g. `a3c`) holds its hyperparameters, the "
             "other sections are shared. `a3c`: asynchronous advantage actor-critic, "
             "Mnih et al. 2016, \"Asynchronous Methods for Deep Reinforcement Learning\". "
             "`acer`: actor-critic with experience replay (discrete actions), Wang et al. "
             "2017, \"Sample Efficient Actor-Critic with Experience Replay\" (docs/ACER.md). "
             "`dqn`: DQN with a per-worker transition replay (Mnih et al. 2015) and its "
             "Double, Dueling, n-step and prioritized variants; `async_q`: the same Q-learning "
             "without replay, asynchronous one-step Q, n-step Q or one-step Sarsa (Mnih et al. "
             "2016). Both read the `dqn` section (docs/DQN.md). `reinforce`: Monte Carlo policy "
             "gradient (Williams 1992), one update per episode, with or without a learned value "
             "baseline (the `reinforce` section)."),
  };
}

std::vector<Field> EnvFields() {
  using S = In<&Config::env>;
  return {
      Text("id", S::At<&EnvConfig::id>,
           "Environment id, e.g. `CartPole-v1`. Checked against the environment registry "
           "when the run starts."),
      Text("plugins", S::At<&EnvConfig::plugins>,
           "Env plugins (shared libraries, docs/ENVS.md) loaded before `id` is looked up, e.g. "
           "`[build/libpendulum.so]`; `--plugin P` on the command line appends to it. The "
           "resolved config.yaml records absolute paths, which `resume` and `eval` load."),
      Number("max_episode_steps", S::At<&EnvConfig::max_episode_steps>, AtLeast(0),
             "Step limit per episode; an episode that reaches it is truncated (the return "
             "bootstraps from V(s')), not terminated. 0: the registry's limit for the id "
             "(500 for CartPole-v1)."),
      Flag("pixels", S::At<&EnvConfig::pixels>,
           "Learn from the rendered screen instead of the state vector: grayscale "
           "(cv::COLOR_RGB2GRAY), resized with INTER_AREA, action repeat with a max over the "
           "last two frames, frame stack (Mnih et al. 2015). Use with a CNN torso."),
      Number("pixel_size", S::At<&EnvConfig::pixel_size>, Closed(8, 1024),
             "Pixels: side of the square observation frame (84 in the DQN and A3C papers)."),
      Number("action_repeat", S::At<&EnvConfig::action_repeat>, Closed(1, 64),
             "Pixels: env steps per agent step, rewards summed (4 in the papers; 1: off)."),
      Number("frame_stack", S::At<&EnvConfig::frame_stack>, Closed(1, 64),
             "Pixels: frames stacked into one observation (4 in the papers; 1: off)."),
      Flag("clip_reward", S::At<&EnvConfig::clip_reward>,
           "Pixels: train on the sign of the reward (episode returns are logged unclipped)."),
      Number("reward_scale", S::At<&EnvConfig::reward_scale>, Above(0),
             "Factor on the reward the agent trains on (after `clip_reward`), with or without "
             "pixels; episode returns, mean100 and `target_return` stay in the env's own units. "
             "Keeps value targets of envs with large returns (CarRacing's ~900) near 1-100."),
      Flag("rescale_obs", S::At<&EnvConfig::rescale_obs>,
           "Vector observations: map each element whose declared bounds are finite affinely onto "
           "[-1, 1] (`2 (x - low) / (high - low) - 1`; unbounded elements pass unchanged), e.g. "
           "MountainCar's velocity in [-0.07, 0.07]. A fixed map, nothing to checkpoint. Not with "
           "`pixels` (frames are in [0, 1] already)."),
      Number("vector_action_repeat", S::At<&EnvConfig::vector_action_repeat>, Closed(1, 64),
             "Vector observations: env steps per agent step, the rewards summed, stopping at the "
             "episode's end (1: off); env steps, episode lengths and `runtime.max_steps` then count "
             "agent steps. Frame skip for the state-vector envs, e.g. 8 on MountainCar, where "
             "random actions repeated 8 times reach the flag in ~1% of episodes and single ones "
             "never. With `pixels`, `action_repeat` is the repeat."),
      Number("noop_max", S::At<&EnvConfig::noop_max>, Closed(0, 1000),
             "Pixels: up to this many no-op steps after reset, for envs with a no-op action (30)."),
      NumberOrAuto("sticky_actions", S::At<&EnvConfig::sticky_actions>,
                   "Probability of repeating the previous action instead of the chosen one "
                   "(Machado et al. 2018 use 0.25), for pixels (in [0, 1)) and the MinAtar ids "
                   "(in [0, 1], drawn as the original does, docs/ENVS.md). `auto`: 0.1 for "
                   "MinAtar (its default), 0 (off) for pixels."),
      Number("gravity", S::At<&EnvConfig::gravity>, Open(-12, 0),
             "LunarLander-v3 and LunarLanderContinuous-v3 only: gravity in m/s^2, as "
             "Gymnasium's `gym.make(\"LunarLander-v3\", gravity=...)`, which requires (-12, 0)."),
      Flag("enable_wind", S::At<&EnvConfig::enable_wind>,
           "LunarLander only: a lateral wind (tanh of a sum of sines, peak `wind_power`) and a "
           "rotational turbulence (peak `turbulence_power`) act while neither leg touches the "
           "ground, as Gymnasium's `enable_wind`."),
      Number("wind_power", S::At<&EnvConfig::wind_power>, Closed(0, 20),
             "LunarLander with `enable_wind`: peak lateral wind force (Gymnasium: 15, recommended "
             "range [0, 20], the range allowed here)."),
      Number("turbulence_power", S::At<&EnvConfig::turbulence_power>, Closed(0, 2),
             "LunarLander with `enable_wind`: peak rotational turbulence (Gymnasium: 1.5, "
             "recommended range [0, 2], the range allowed here)."),
      Flag("ramping", S::At<&EnvConfig::ramping>,
           "MinAtar only: difficulty ramping (Asterix speeds up over time, Seaquest on each "
           "surfacing, SpaceInvaders on each cleared wave), on in the original."),
      Text("rom_path", S::At<&EnvConfig::rom_path>,
           "ALE ids only: an Atari 2600 ROM file (e.g. `roms/pong.bin`); registers its "
           "`ALE/<Game>-v5` id, before a ROM of the same game in the folder $ALE_ROMS_DIR. The "
           "ALE must support the file's MD5 (README, Atari). config.yaml records the absolute path."),
      Flag("full_action_space", S::At<&EnvConfig::full_action_space>,
           "ALE ids only: all 18 joystick actions instead of the game's minimal set (Gymnasium's "
           "`full_action_space`, false in v5)."),
      Flag("episodic_life", S::At<&EnvConfig::episodic_life>,
           "ALE ids only: a lost life ends the episode (terminated) and the next episode goes on "
           "with the same game; the game resets at game over (baselines' EpisodicLifeEnv, the "
           "DQN papers' training protocol). Episode returns are then per life."),
      Choice("ale_obs_type", S::At<&EnvConfig::ale_obs_type>, {"grayscale", "rgb"},
             "ALE ids only: the screen the env observes, the ALE's grayscale palette (Gymnasium's "
             "`obs_type=\"grayscale\"`) or RGB; with `pixels` it is what the frames are made of "
             "(grayscale: exactly the ALE's luminance), without, the observation (1 or 3 x 210 x 160)."),
  };
}

std::vector<Field> ModelFields() {
  using S = In<&Config::model>;
  return {
      Choice("torso", S::At<&ModelConfig::torso>, {"mlp", "nature_cnn", "a3c_cnn", "minatar_cnn"},
             "Network body shared by the policy and value heads. `mlp`: fully connected "
             "layers of `model.hidden` on vector observations. `nature_cnn`: the conv stack "
             "of Mnih et al. 2015 (32 8x8/4, 64 4x4/2, 64 3x3/1) on stacked 84x84 frames. "
             "`a3c_cnn`: the smaller stack of Mnih et al. 2016 (16 8x8/4, 32 4x4/2). "
             "`minatar_cnn`: the MinAtar network of Young & Tian 2019 (16 3x3/1) for 10x10 grids."),
      Number("hidden", S::At<&ModelConfig::hidden>, Closed(1, 65536),
             "Widths of the fully connected hidden layers of the `mlp` torso, input to output; "
             "must not be empty for `mlp`. The CNN torsos ignore it: they end in the papers' "
             "own fully connected layer (512 units for nature_cnn, 256 for a3c_cnn, 128 for minatar_cnn). "
             "On the command line: `--set model.hidden=[64,64]`."),
      Choice("activation", S::At<&ModelConfig::activation>, {"relu", "tanh"},
             "Nonlinearity after every hidden layer of the torso. The A3C paper uses "
             "rectifiers; tanh is a common choice for small control MLPs."),
      Number("lstm", S::At<&ModelConfig::lstm>, Closed(0, 4096),
             "Cells of an LSTM between the torso and the heads; 0: feed-forward. The A3C "
             "paper's recurrent agent uses 256 cells after a 256-unit fully connected layer."),
      Choice("init", S::At<&ModelConfig::init>, {"orthogonal", "xavier", "he"},
             "Weight initialisation of the torso: `orthogonal` (Saxe et al. 2014, the usual "
             "actor-critic choice), `xavier` (Glorot & Bengio 2010) or `he` (He et al. 2015)."),
      Number("policy_gain", S::At<&ModelConfig::policy_gain>, AtLeast(0),
             "Scale of the policy head's initial weights. A small gain (0.01, as in OpenAI "
             "Baselines) makes the initial policy close to uniform, which helps early "
             "exploration."),
      Number("value_gain", S::At<&ModelConfig::value_gain>, AtLeast(0),
             "Scale of the value head's initial weights, and of ACER's Q rows (1.0, as in "
             "OpenAI Baselines)."),
      Number("log_std_init", S::At<&ModelConfig::log_std_init>, Closed(-20, 2),
             "Continuous actions: initial log standard deviation of the Gaussian policy, a "
             "learned state-independent parameter per action dimension (0: sigma = 1)."),
      Text("init_from", S::At<&ModelConfig::init_from>,
           "Transfer: a fresh run starts its network from a trained one, a run directory (its "
           "newest valid checkpoint) or a checkpoint file (`asyncrl train --init-from`). Only "
           "the parameters are taken, matched layer by layer by name and shape; optimizer "
           "statistics, counters and replay start fresh. The resolved config.yaml records the "
           "checkpoint file read, summary.json the source run. Empty: off. A resumed run "
           "continues from its own checkpoint and does not read it again."),
      Names("init_layers", S::At<&ModelConfig::init_layers>,
            "Transfer: the layers to load from `init_from`: `all`, `torso` (every torso layer), "
            "or a list of layer names (`torso.0`, `torso.1`, ... the torso's layers with "
            "parameters in order, `lstm`, `head`), which may mix in `torso`. Every layer is "
            "reported as loaded, kept fresh or shape mismatch; a layer named in the list must "
            "exist in both networks with the same shape, and something must load."),
      Names("freeze", S::At<&ModelConfig::freeze>,
            "Transfer: loaded layers (names as in `init_layers`, or `torso`) whose gradients "
            "are zeroed before clipping, so their parameters stay bit-identical; each must be "
            "loaded from `init_from`. Empty: none."),
  };
}

std::vector<Field> A3CFields() {
  using S = In<&Config::a3c>;
  return {
      Number("t_max", S::At<&A3CConfig::t_max>, Closed(1, 10000),
             "Rollout length: each worker acts for up to t_max steps (fewer at the end of an "
             "episode), then computes one update from n-step returns bootstrapped with "
             "V(s_t+n). 5 in Mnih et al. 2016; longer rollouts give less biased, "
             "higher-variance returns and fewer updates per step."),
      Number("gamma", S::At<&A3CConfig::gamma>, Closed(0, 1),
             "Discount factor of the returns; 0.99 in Mnih et al. 2016."),
      Number("entropy_beta", S::At<&A3CConfig::entropy_beta>, AtLeast(0),
             "Weight beta of the policy-entropy bonus that discourages early convergence to a "
             "deterministic policy; 0.01 in Mnih et al. 2016."),
      NumberOrAuto("entropy_final", S::At<&A3CConfig::entropy_final>,
                   "Entropy weight reached at the end of the learning-rate horizon "
                   "(optim.lr_anneal_steps, else runtime.max_steps), moving linearly from "
                   "entropy_beta with the global step T; `auto`: no annealing (entropy_beta "
                   "throughout). A high weight early keeps exploration, a low one late lets the "
                   "policy settle."),
      Number("value_coef", S::At<&A3CConfig::value_coef>, AtLeast(0),
             "Weight of the value (critic) regression loss against the policy loss, for the "
             "torso they share. The paper does not state one; 0.5 is the usual "
             "reimplementation choice (OpenAI Baselines)."),
  };
}

std::vector<Field> AcerFields() {
  using S = In<&Config::acer>;
  return {
      Number("t_max", S::At<&AcerConfig::t_max>, Closed(1, 10000),
             "k: each on-policy call acts for up to k steps (fewer at an episode end) and "
             "stores them as one trajectory in the worker's replay; 20 in Wang et al. 2017."),
      Number("gamma", S::At<&AcerConfig::gamma>, Closed(0, 1),
             "Discount factor of the Retrace targets; 0.99 in Wang et al. 2017."),
      Number("replay_ratio", S::At<&AcerConfig::replay_ratio>, Closed(0, 64),
             "Replay calls after each on-policy call: n ~ Poisson(replay_ratio), each on a "
             "trajectory drawn uniformly from the worker's replay. 4 in Wang et al. 2017 "
             "(they test 0, 1, 4, 8); 0 makes ACER an on-policy A3C with a Q critic."),
      Number("replay_capacity", S::At<&AcerConfig::replay_capacity>, Closed(1, 1e9),
             "Steps each worker's replay holds (a ring: the oldest whole trajectories are "
             "evicted); 50,000 frames per thread in Wang et al. 2017. Memory is about "
             "replay_capacity x threads x bytes per step (docs/ACER.md)."),
      Number("replay_start", S::At<&AcerConfig::replay_start>, AtLeast(0),
             "Steps a worker's replay must hold before its replay calls begin. Not stated in "
             "the paper; 1000 as in the stable-baselines ACER."),
      Number("truncation_c", S::At<&AcerConfig::truncation_c>, Above(0),
             "c of the truncated importance weight min(c, rho) and of the bias correction "
             "[1 - c / rho(a)]_+ (eq. 9); 10 in Wang et al. 2017."),
      Number("entropy_beta", S::At<&AcerConfig::entropy_beta>, AtLeast(0),
             "Weight of the policy-entropy bonus; 0.001 in Wang et al. 2017 (Atari)."),
      Number("q_coef", S::At<&AcerConfig::q_coef>, AtLeast(0),
             "Weight of the critic loss 1/2 (Q_ret - Q(x, a))^2 against the policy loss; "
             "0.5 as in the stable-baselines ACER (the paper does not state one)."),
      Flag("trust_region", S::At<&AcerConfig::trust_region>,
           "The efficient trust region (eq. 12): the policy gradient w.r.t. the softmax "
           "probabilities is projected so that its component along the gradient of "
           "KL[pi_avg || pi] is at most trust_region_delta, pi_avg the average policy network."),
      Number("trust_region_delta", S::At<&AcerConfig::trust_region_delta>, Above(0),
             "delta of the trust region; 1 in Wang et al. 2017."),
      Number("average_alpha", S::At<&AcerConfig::average_alpha>, RightOpen(0, 1),
             "alpha of the average policy network theta_avg <- alpha theta_avg + (1 - alpha) "
             "theta, applied after every global update; 0.99 in Wang et al. 2017."),
  };
}

std::vector<Field> DqnFields() {
  using S = In<&Config::dqn>;
  return {
      Choice("target", S::At<&DqnConfig::target>, {"max", "double", "sarsa"},
             "Bootstrap of the TD target from s': `max` = max_a Q(s', a; target net) (Mnih et "
             "al. 2015); `double` = the target net's value of the online net's argmax (van "
             "Hasselt et al. 2016, Double DQN); `sarsa` = the target net's value of the action "
             "actually taken in s' (async_q only: asynchronous one-step Sarsa, Mnih et al. 2016)."),
      Flag("dueling", S::At<&DqnConfig::dueling>,
           "Dueling head: Q = V + (A - mean A) from one value and one advantage stream "
           "(Wang et al. 2016, eq. 9); false: one linear Q output per action."),
      Number("n_step", S::At<&DqnConfig::n_step>, Closed(1, 1000),
             "Steps of the return before bootstrapping. dqn: n-step transitions built from the "
             "replay (cut at episode ends). async_q: each rollout state takes up to n_step steps "
             "within its rollout: 1 is one-step Q / Sarsa (Mnih et al. 2016, Algorithm 1), "
             ">= dqn.t_max is n-step Q (Supp. Algorithm S2)."),
      Number("gamma", S::At<&DqnConfig::gamma>, Closed(0, 1), "Discount factor; 0.99 in the papers."),
      Choice("loss", S::At<&DqnConfig::loss>, {"huber", "mse"},
             "Loss of the TD error: `huber` with dqn.huber_delta (delta 1 is the DQN paper's "
             "clipping of the error term to [-1, 1]), or `mse` = 0.5 error^2."),
      Number("huber_delta", S::At<&DqnConfig::huber_delta>, Above(0),
             "Width of the Huber loss's quadratic zone; 1 in Mnih et al. 2015."),
      Number("target_update", S::At<&DqnConfig::target_update>, AtLeast(1),
             "Hard target update: the shared target network becomes a copy of the parameters "
             "whenever the global step count T passes a multiple of this (env steps, summed "
             "over workers). Mnih et al. 2015: every 10,000 updates = 40,000 env steps at "
             "update_every 4; Mnih et al. 2016: 40,000 frames. Unused when dqn.tau > 0."),
      Number("tau", S::At<&DqnConfig::tau>, Closed(0, 1),
             "Soft (Polyak) target update after every global update, target <- (1 - tau) "
             "target + tau theta; 0: hard copies every dqn.target_update steps."),
      Number("replay_capacity", S::At<&DqnConfig::replay_capacity>, Closed(2, 1e10),
             "dqn: entries (env steps, plus one per episode end) in each worker's transition "
             "replay, the oldest overwritten first. Mnih et al. 2015 keep 1,000,000 frames; "
             "pixel frames are stored once as uint8 (84x84: 7 KB per step)."),
      Number("replay_start", S::At<&DqnConfig::replay_start>, AtLeast(0),
             "dqn: learning starts once a worker's replay holds this many transitions (and at "
             "least dqn.batch_size), collected with uniformly random actions (50,000 in Mnih et "
             "al. 2015); at most half of dqn.replay_capacity."),
      Number("batch_size", S::At<&DqnConfig::batch_size>, Closed(1, 65536),
             "dqn: transitions per minibatch; 32 in Mnih et al. 2015."),
      Number("update_every", S::At<&DqnConfig::update_every>, Closed(1, 100000),
             "dqn: env steps per gradient (each worker); 4 in Mnih et al. 2015."),
      Flag("prioritized", S::At<&DqnConfig::prioritized>,
           "dqn: proportional prioritized replay (Schaul et al. 2016): a sum tree samples "
           "transition j with probability p_j^alpha / sum p^alpha, p = |TD error| + eps, and "
           "importance weights (N P(j))^-beta, normalised by the batch maximum, scale the loss."),
      Number("priority_alpha", S::At<&DqnConfig::priority_alpha>, Closed(0, 1),
             "dqn, prioritized: priority exponent alpha (0: uniform); 0.6 in Schaul et al. 2016."),
      Number("priority_beta", S::At<&DqnConfig::priority_beta>, Closed(0, 1),
             "dqn, prioritized: initial importance exponent beta, annealed linearly to 1 over "
             "dqn.priority_beta_steps; 0.4 in Schaul et al. 2016."),
      Number("priority_beta_steps", S::At<&DqnConfig::priority_beta_steps>, AtLeast(0),
             "dqn, prioritized: global steps over which beta reaches 1; 0: runtime.max_steps "
             "(one of the two must then be set)."),
      Number("priority_eps", S::At<&DqnConfig::priority_eps>, Above(0),
             "dqn, prioritized: added to |TD error| so that no transition's priority is 0."),
      Number("t_max", S::At<&DqnConfig::t_max>, Closed(1, 10000),
             "async_q: env steps per rollout; the gradient of the rollout (or of the episode's "
             "end, if sooner) is applied in one update. 5 in Mnih et al. 2016."),
      Number("epsilon_start", S::At<&DqnConfig::epsilon_start>, Closed(0, 1),
             "Exploration epsilon at T = 0; it falls linearly to the final epsilon over "
             "dqn.epsilon_steps global steps."),
      Number("epsilon_final", S::At<&DqnConfig::epsilon_final>, Closed(0, 1),
             "Final exploration epsilon of every worker (0.1 in Mnih et al. 2015), unless "
             "dqn.epsilon_draw."),
      Number("epsilon_steps", S::At<&DqnConfig::epsilon_steps>, AtLeast(0),
             "Global env steps over which epsilon is annealed (1,000,000 frames in Mnih et al. "
             "2015, 4,000,000 in Mnih et al. 2016); 0: the final epsilon from the start."),
      Flag("epsilon_draw", S::At<&DqnConfig::epsilon_draw>,
           "Each worker draws its own final epsilon from {0.1, 0.01, 0.5} with probabilities "
           "{0.4, 0.3, 0.3} (Mnih et al. 2016, the asynchronous methods); false: all use "
           "dqn.epsilon_final."),
      Flag("ez_greedy", S::At<&DqnConfig::ez_greedy>,
           "Temporally extended epsilon-greedy (ez-greedy, Dabney, Ostrovski & Barreto 2021): "
           "a random action, when epsilon picks one, is held for n env steps, n drawn from a "
           "zeta distribution P(n) ~ n^-dqn.ez_mu on 1..dqn.ez_max_duration (n = 1 is plain "
           "epsilon-greedy); the greedy choices in between are skipped. For sparse rewards "
           "that need long action sequences to reach (MountainCar). Also during the replay "
           "warm-up; the episode's end ends a held action. Evaluation stays plain "
           "epsilon-greedy."),
      Number("ez_mu", S::At<&DqnConfig::ez_mu>, Above(0),
             "ez_greedy: exponent mu of the duration distribution; 2 in Dabney et al. 2021 "
             "(larger: shorter holds)."),
      Number("ez_max_duration", S::At<&DqnConfig::ez_max_duration>, Closed(1, 1000000),
             "ez_greedy: the longest hold in env steps (the zeta distribution is truncated "
             "here and renormalised)."),
      Number("eval_epsilon", S::At<&DqnConfig::eval_epsilon>, Closed(0, 1),
             "Epsilon of the epsilon-greedy policy when a DQN run is evaluated (0.05 in the "
             "DQN papers)."),
      Choice("anneal_from", S::At<&DqnConfig::anneal_from>, {"start", "learning"},
             "dqn: where the epsilon and prioritized-replay beta schedules start counting. "
             "`start`: from T = 0, so the random replay warm-up uses up part of "
             "dqn.epsilon_steps; `learning`: from the global step T at which the worker's "
             "replay reached dqn.replay_start and its learning began (DeepMind's DQN code "
             "anneals from learn_start). No effect on async_q, which has no warm-up. Default "
             "measured in docs/DQN.md."),
  };
}

std::vector<Field> ReinforceFields() {
  using S = In<&Config::reinforce>;
  return {
      Number("max_steps_per_update", S::At<&ReinforceConfig::max_steps_per_update>, Closed(1, 1000000),
             "The trajectory cap: each worker plays one whole episode and then applies one "
             "update from its Monte Carlo returns; an episode longer than this is cut into "
             "updates of this many steps (the buffer holds this many observations, allocated "
             "once). A cut bootstraps from V(s) with `baseline: value`; without a baseline the "
             "returns of the cut segment stop at the cut, so keep this at or above the env's "
             "step limit (1000 covers every built-in env)."),
      Number("gamma", S::At<&ReinforceConfig::gamma>, Closed(0, 1), "Discount factor of the returns G_t."),
      Choice("baseline", S::At<&ReinforceConfig::baseline>, {"none", "value"},
             "`value`: REINFORCE with baseline (Williams 1992; Sutton & Barto 2018, 13.4): the "
             "policy term weighs log pi(a_t|s_t) by G_t - V(s_t), and the value head is trained "
             "on G_t with weight `value_coef`; an episode truncated by its time limit (or cut at "
             "max_steps_per_update) bootstraps G from V of its last state. `none`: plain "
             "REINFORCE, weighted by G_t; the value head is not trained, and a truncated or cut "
             "episode is treated as terminal (its last returns miss what would have followed)."),
      Flag("normalize", S::At<&ReinforceConfig::normalize>,
           "Standardise the policy-gradient weights (G_t, or G_t - V(s_t) with the baseline) "
           "over each update to mean 0 and standard deviation 1, a common variance reduction; "
           "the value targets stay unnormalised."),
      Number("entropy_beta", S::At<&ReinforceConfig::entropy_beta>, AtLeast(0),
             "Weight beta of the policy-entropy bonus, as in A3C (Williams & Peng 1991)."),
      Number("value_coef", S::At<&ReinforceConfig::value_coef>, AtLeast(0),
             "With `baseline: value`: weight of the value regression loss (G_t - V(s_t))^2 "
             "against the policy loss, for the torso they share; ignored without a baseline."),
  };
}

std::vector<Field> OptimFields() {
  using S = In<&Config::optim>;
  return {
      Number("lr", S::At<&OptimConfig::lr>, LeftOpen(0, 1),
             "Learning rate of the shared RMSProp. Mnih et al. 2016 sample it per run from "
             "LogUniform(1e-4, 1e-2); 7e-4 is a common fixed choice (OpenAI Baselines A2C)."),
      Choice("lr_schedule", S::At<&OptimConfig::lr_schedule>, {"constant", "linear"},
             "`constant`: lr throughout. `linear`: lr falls linearly with the global step "
             "to 0 at optim.lr_anneal_steps, as in Mnih et al. 2016."),
      Number("lr_anneal_steps", S::At<&OptimConfig::lr_anneal_steps>, AtLeast(0),
             "Global steps over which the linear schedule reaches 0; 0: runtime.max_steps "
             "(one of the two must then be set). Ignored by `constant`."),
      Number("lr_warmup_steps", S::At<&OptimConfig::lr_warmup_steps>, AtLeast(0),
             "Global steps over which the learning rate rises linearly from 0 to the "
             "schedule's value; 0: off (the papers). The shared RMSProp average starts at 0, "
             "so its first updates are up to 1/sqrt(1 - alpha) = 10x larger than later ones; a "
             "warm-up lets the average fill first (it kept LunarLander's policy from "
             "collapsing in its first second, docs/BENCHMARKS.md)."),
      Number("rms_decay", S::At<&OptimConfig::rms_decay>, RightOpen(0, 1),
             "RMSProp decay alpha of the shared squared-gradient average "
             "`g = alpha * g + (1 - alpha) * grad^2`; 0.99 in Mnih et al. 2016."),
      Number("rms_eps", S::At<&OptimConfig::rms_eps>, LeftOpen(0, 1),
             "RMSProp epsilon in `theta -= lr * grad / sqrt(g + epsilon)`. Not stated in the "
             "paper; 0.1 is the common reimplementation choice (a large epsilon bounds the "
             "step while g is still small). It sits inside the square root: where per-weight "
             "gradients are small (g << epsilon) the step is `lr * grad / sqrt(epsilon)`, plain "
             "SGD, so 0.1 makes a gradient of 1e-4 move its weight by 3e-4 lr instead of about "
             "lr. On MinAtar that left A3C's policy uniform for 5M frames (Freeway 0.1); the "
             "MinAtar configs use 1e-8 with decay 0.999, the MinAtar paper's actor-critic "
             "settings (its 1e-4 is added to sqrt(g); docs/MINATAR_RESULTS.md). An epsilon "
             "added outside the root, as PyTorch's RMSprop and Adam do, is about this one's "
             "square root."),
      Number("clip_norm", S::At<&OptimConfig::clip_norm>, AtLeast(0),
             "Each update's gradient is scaled down so its global L2 norm is at most this; "
             "0: no clipping. Not stated in the paper; 40 is the common A3C reimplementation "
             "choice."),
  };
}

std::vector<Field> RuntimeFields() {
  using S = In<&Config::runtime>;
  return {
      Number("threads", S::At<&RuntimeConfig::threads>, Closed(1, 1024),
             "Worker threads, each with its own environment, copy of the network and RNG; "
             "16 in Mnih et al. 2016. One thread with a fixed seed is bit-for-bit "
             "reproducible."),
      Number("seed", S::At<&RuntimeConfig::seed>, Closed(0, 18446744073709551615.0),
             "Base seed; every worker and environment derives its own generator from "
             "(seed, worker id)."),
      Number("max_steps", S::At<&RuntimeConfig::max_steps>, AtLeast(0),
             "Stop after this many global environment steps (summed over workers); 0: no "
             "limit."),
      Number("max_seconds", S::At<&RuntimeConfig::max_seconds>, AtLeast(0),
             "Stop after this much wall-clock time in seconds; 0: no limit."),
      NumberOrAuto("target_return", S::At<&RuntimeConfig::target_return>,
                   "Mean return over the last 100 finished episodes at which the run counts "
                   "as solved; `auto`: the environment's reward threshold (475 for "
                   "CartPole-v1)."),
      Flag("stop_on_target", S::At<&RuntimeConfig::stop_on_target>,
           "Stop the run once it is solved; false: record when it was solved and keep "
           "training until another limit."),
      Text("run_dir", S::At<&RuntimeConfig::run_dir>,
           "Run directory (config.yaml, metrics, checkpoints); empty: "
           "`runs/<config name>-<UTC timestamp>`."),
      Number("log_every_s", S::At<&RuntimeConfig::log_every_s>, Above(0),
             "Seconds between metrics.csv rows and console progress lines."),
      Number("max_nonfinite", S::At<&RuntimeConfig::max_nonfinite>, AtLeast(1),
             "Consecutive non-finite losses or gradients (each skips its update and is "
             "counted in metrics.csv) after which the run stops with an error."),
      Flag("phase_timers", S::At<&RuntimeConfig::phase_timers>,
           "Per-phase timers (env, forward, backward, apply, sync, replay, wait) on a sample "
           "of iterations: one in N, N chosen per worker so that timed iterations come about "
           "1 ms apart, at most 64 (a CartPole iteration is timed once in 64, a pixel one "
           "every time); their shares go to metrics.csv (`share_*`) and summary.json. Off: "
           "those columns are empty."),
      Flag("pin", S::At<&RuntimeConfig::pin>,
           "Pin worker i to CPU core i mod (cores available to the process)."),
      Choice("episode_log", S::At<&RuntimeConfig::episode_log>, {"auto", "all", "none"},
             "Rows of episodes.csv. `auto`: every finished episode of a session's first 10,000, "
             "then every one while they come at most `episode_log_rate` per second and beyond "
             "that a uniform random sample at that rate "
             "(its own RNG stream: training is unchanged); `all`: every episode (CartPole at "
             "millions of steps/s writes tens of GB a day); `none`: the header only. Whatever "
             "the mode, metrics.csv holds exact per-interval episode counts and return "
             "statistics over all episodes, and mean100, solved-at, plots and the report use "
             "those."),
      Number("episode_log_rate", S::At<&RuntimeConfig::episode_log_rate>, Above(0),
             "Rows per second of episodes.csv in `episode_log: auto` (about 5 MB per hour at "
             "the default 50)."),
  };
}

std::vector<Field> CheckpointFields() {
  using S = In<&Config::checkpoint>;
  return {
      Number("every_seconds", S::At<&CheckpointConfig::every_seconds>, AtLeast(0),
             "Wall seconds between checkpoints; 0: no time trigger. A crash, reboot or "
             "SIGKILL loses at most this much work."),
      Number("every_steps", S::At<&CheckpointConfig::every_steps>, AtLeast(0),
             "Env steps between checkpoints; 0: no step trigger. Both triggers may be on."),
      Number("keep", S::At<&CheckpointConfig::keep>, Closed(1, 1000),
             "Checkpoints kept in RUN_DIR/checkpoints; older ones are deleted after each write."),
      Flag("check_free_space", S::At<&CheckpointConfig::check_free_space>,
           "Before each periodic checkpoint, compare the free space of the run directory's "
           "file system with the checkpoint's size: warn when it gets short, and skip a "
           "checkpoint that cannot fit (the previous one stays, the run goes on). The final "
           "checkpoint is always attempted; a write that fails stops the run with exit 1."),
      Flag("include_replay", S::At<&CheckpointConfig::include_replay>,
           "Save each worker's replay buffer (ACER, DQN) so a resumed run is exact; off makes "
           "checkpoints small and resumed replays start empty."),
      Choice("pause_within_iteration", S::At<&CheckpointConfig::pause_within_iteration>, {"auto", "on", "off"},
             "Where workers may stop for a checkpoint snapshot. `off`: only between iterations "
             "(a worker first finishes its rollout and update). `on`: also between env steps "
             "inside a rollout; each worker then serialises its state at every iteration start, "
             "so the snapshot holds that state and a resumed run redoes the iteration. `auto`: "
             "`on` for A3C and REINFORCE with pixel envs or CNN torsos, where one iteration costs milliseconds "
             "and waiting for 16 of them would pause training for tens of ms; `off` otherwise "
             "(MLP iterations take microseconds; ACER and DQN workers would serialise their "
             "replay at every iteration start)."),
      Choice("compression", S::At<&CheckpointConfig::compression>, {"auto", "none", "zstd", "zlib"},
             "How sections are stored. `auto`: the worker sections, which hold the ACER and DQN "
             "replays (pixel frames shrink several-fold), with zstd, the parameters raw; `zstd` or "
             "`zlib`: every section with that codec; `none`: all raw. A section that does not get "
             "smaller stays raw. Compression runs after the workers are released: it lengthens "
             "the write, not the pause (figures in docs/BENCHMARKS.md)."),
  };
}

std::vector<Field> EvalFields() {
  using S = In<&Config::eval>;
  return {
      Number("every_steps", S::At<&EvalConfig::every_steps>, AtLeast(0),
             "Evaluate during training each time the global env step count passes another "
             "multiple of this; 0: off. An evaluator thread of its own, with its own env and "
             "model copy, reads the global parameters and plays `eval.episodes` episodes with "
             "the policy `asyncrl eval` uses (greedy; epsilon `dqn.eval_epsilon` for `dqn` and "
             "`async_q`), then appends a row to RUN_DIR/eval.csv. Multiples passed while it is "
             "still busy are evaluated once, at the latest. It never touches the workers' RNGs: "
             "training is the same with it on or off."),
      Number("episodes", S::At<&EvalConfig::episodes>, Closed(1, 100000),
             "Episodes per evaluation during training (10)."),
      Number("seed", S::At<&EvalConfig::seed>, Closed(0, 18446744073709551615.0),
             "Eval seed of the evaluations during training: episode i of every evaluation "
             "starts from the state `asyncrl eval --seed` with this seed gives its episode i, on "
             "a stream no training env uses."),
  };
}

std::vector<Field> MpiFields() {
  using S = In<&Config::mpi>;
  return {
      Number("exchange_every_ms", S::At<&MpiConfig::exchange_every_ms>, Closed(1, 60000),
             "Milliseconds between two exchanges of a rank > 0 with rank 0: it sends the change "
             "its workers made to its copy of the parameters since the last one (with its steps, "
             "episodes and loss statistics) and gets the global parameters back. No worker waits "
             "for it. Shorter: fresher parameters across ranks, more bytes (2 x 4 bytes x "
             "parameters per exchange); docs/DISTRIBUTED.md has the figures."),
      Number("peer_timeout_s", S::At<&MpiConfig::peer_timeout_s>, Closed(1, 3600),
             "A rank not heard from for this many seconds is lost: the job stops with a message "
             "naming it and exit code 1, without writing a final checkpoint (the newest complete "
             "one stays). Also bounds how long rank 0 waits for the others at a checkpoint."),
      Number("start_timeout_s", S::At<&MpiConfig::start_timeout_s>, Closed(1, 86400),
             "Seconds a rank > 0 waits for rank 0's first answer (rank 0 may still be building "
             "its workers or reading a large checkpoint) before it gives up."),
  };
}

const std::vector<Section>& Sections() {
  static const std::vector<Section> sections = [] {
    std::vector<Section> s = {
        {"", "Keys outside any section.", TopFields()},
        {"env", "The environment every worker runs its own copy of.", EnvFields()},
        {"model", "The actor-critic network: a torso shared by a policy and a value head.", ModelFields()},
        {"a3c",
         "Advantage actor-critic (Mnih et al. 2016, Algorithm S3); used when `algo` is "
         "`a3c`.",
         A3CFields()},
        {"acer",
         "Actor-critic with experience replay (Wang et al. 2017; docs/ACER.md); used when "
         "`algo` is `acer`.",
         AcerFields()},
        {"dqn",
         "The DQN family (docs/DQN.md); used when `algo` is `dqn` (replay: Mnih et al. 2015 "
         "with Double, Dueling, n-step and prioritized replay) or `async_q` (no replay: the "
         "asynchronous one-step Q, n-step Q and one-step Sarsa of Mnih et al. 2016).",
         DqnFields()},
        {"reinforce",
         "Monte Carlo policy gradient (Williams 1992; algo/reinforce.h): one update per "
         "episode; used when `algo` is `reinforce`.",
         ReinforceFields()},
        {"optim",
         "The shared RMSProp that every worker applies its gradients to without locks "
         "(Mnih et al. 2016, \"shared RMSProp\").",
         OptimFields()},
        {"runtime", "Threads, seeds, stop conditions and logging.", RuntimeFields()},
        {"checkpoint",
         "Crash-safe checkpoints in RUN_DIR/checkpoints, also written on SIGINT/SIGTERM and "
         "at the end; `asyncrl resume RUN_DIR` continues from the newest valid one.",
         CheckpointFields()},
        {"eval",
         "Evaluation during training: rows of RUN_DIR/eval.csv (`asyncrl eval` evaluates a "
         "checkpoint afterwards).",
         EvalFields()},
        {"mpi",
         "Several processes (MPI ranks, `mpirun -np R asyncrl train ...`) training one model; "
         "ignored by a run of one process (docs/DISTRIBUTED.md).",
         MpiFields()},
    };
    for (Section& section : s) {
      for (Field& f : section.fields) {
        f.path = section.name.empty() ? f.key : section.name + "." + f.key;
      }
    }
    return s;
  }();
  return sections;
}

const Section* FindSection(std::string_view name) {
  for (const Section& s : Sections()) {
    if (!s.name.empty() && s.name == name) return &s;
  }
  return nullptr;
}

const Field* FindField(const Section& section, std::string_view key) {
  for (const Field& f : section.fields) {
    if (f.key == key) return &f;
  }
  return nullptr;
}

const Field* FindPath(std::string_view path) {
  for (const Section& s : Sections()) {
    for (const Field& f : s.fields) {
      if (f.path == path) return &f;
    }
  }
  return nullptr;
}

// reading a field of a const Config through the shared accessor: the pointer is only read
Ref ConstRef(const Field& f, const Config& c) { return f.ref(const_cast<Config&>(c)); }

// ---- messages ----

template <typename... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <typename... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

// "file: " or "--set k=v: ", empty when nothing names the origin
std::string Prefix(const std::string& origin) { return origin.empty() ? "" : origin + ": "; }

[[noreturn]] void Fail(const std::string& origin, const std::string& path, const std::string& what) {
  throw InputError(Prefix(origin) + path + ": " + what);
}

template <typename T>
std::string ShortNumber(T v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string RangeText(const Range& r) {
  auto bound = [](double v) {
    if (std::isinf(v)) return std::string(v > 0 ? "inf" : "-inf");
    // whole bounds print as integers; the type limits are not exact doubles
    if (v >= 1.8e19) return std::to_string(std::numeric_limits<uint64_t>::max());
    if (v >= 9.2e18) return std::to_string(std::numeric_limits<int64_t>::max());
    if (v <= -9.2e18) return std::to_string(std::numeric_limits<int64_t>::min());
    if (v == std::trunc(v)) return std::to_string(static_cast<int64_t>(v));
    return ShortNumber(v);
  };
  return std::string(r.lo_open ? "(" : "[") + bound(r.lo) + ", " + bound(r.hi) + (r.hi_open ? ")" : "]");
}

std::string Join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

// a YAML value in flow style: [a, b], {k: v}
std::string FlowText(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  if (node.IsSequence()) {
    std::vector<std::string> items;
    for (const YAML::Node& item : node) items.push_back(FlowText(item));
    return "[" + Join(items, ", ") + "]";
  }
  if (node.IsMap()) {
    std::vector<std::string> items;
    for (const auto& item : node) items.push_back(FlowText(item.first) + ": " + FlowText(item.second));
    return "{" + Join(items, ", ") + "}";
  }
  return "~";
}

// what a YAML value looks like, for "expected X, got Y"
std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  std::string s = FlowText(node);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return node.IsScalar() ? "'" + s + "'" : s;
}

// every key path, in table order
std::vector<std::string> AllPaths() {
  std::vector<std::string> paths;
  for (const Section& s : Sections()) {
    for (const Field& f : s.fields) paths.push_back(f.path);
  }
  return paths;
}

std::string DidYouMean(const std::string& suggestion) {
  return suggestion.empty() ? "" : " (did you mean " + suggestion + "?)";
}

// the key a person most likely meant by section.key: the same key in another section
// ("a3c.lr" -> optim.lr), else the nearest key of the section, else the nearest path
std::string SuggestKey(const std::string& section, const std::string& key) {
  for (const Section& s : Sections()) {
    if (const Field* f = FindField(s, key)) return f->path;
  }
  if (const Section* s = FindSection(section)) {
    std::vector<std::string> keys;
    for (const Field& f : s->fields) keys.push_back(f.key);
    const std::string nearest = NearestMatch(key, keys);
    if (!nearest.empty()) return section + "." + nearest;
  }
  return NearestMatch(section.empty() ? key : section + "." + key, AllPaths());
}

// the nearest top-level name (a section or a top-level key) to an unknown one
std::string SuggestTopLevel(const std::string& name) {
  for (const Section& s : Sections()) {
    if (const Field* f = FindField(s, name)) return f->path;
  }
  std::vector<std::string> names;
  for (const Section& s : Sections()) {
    if (s.name.empty()) {
      for (const Field& f : s.fields) names.push_back(f.key);
    } else {
      names.push_back(s.name);
    }
  }
  return NearestMatch(name, names);
}

// ---- reading values ----

// the whole text as a number of type T (a leading '+' allowed)
template <typename T>
bool ParseNumber(std::string_view text, T& out) {
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && text.front() == '-') return false;
  }
  if (text.empty()) return false;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && ptr == text.data() + text.size();
}

enum class IntStatus { kOk, kNotANumber, kFractional, kTooLarge };

// an integer scalar: "5", "+5", "-3", or a whole number in any notation ("1e6", "5.0")
IntStatus ReadInteger(const std::string& text, int64_t& out) {
  if (ParseNumber(text, out)) return IntStatus::kOk;
  double d = 0;
  if (!ParseNumber(text, d) || !std::isfinite(d)) return IntStatus::kNotANumber;
  if (d != std::trunc(d)) return IntStatus::kFractional;
  if (std::fabs(d) >= 9.2e18) return IntStatus::kTooLarge;
  out = static_cast<int64_t>(d);
  return IntStatus::kOk;
}

// the declared range cut to what type T holds, for messages about values T cannot hold
template <typename T>
Range ClipToType(Range r) {
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  if (!(r.lo > lo)) r = {lo, r.hi, false, r.hi_open};
  if (!(r.hi < hi)) r = {r.lo, hi, r.lo_open, false};
  return r;
}

template <typename T>
T IntegerValue(const Field& f, const YAML::Node& node, const std::string& origin) {
  if (!node.IsScalar()) Fail(origin, f.path, "expected an integer, got " + Describe(node));
  const std::string& text = node.Scalar();
  if constexpr (std::is_same_v<T, uint64_t>) {
    uint64_t u = 0;
    if (ParseNumber(text, u)) return u;
  }
  int64_t v = 0;
  switch (ReadInteger(text, v)) {
    case IntStatus::kOk:
      break;
    case IntStatus::kNotANumber:
    case IntStatus::kFractional:
      Fail(origin, f.path, "expected an integer, got " + Describe(node));
    case IntStatus::kTooLarge:
      Fail(origin, f.path, text + " is out of range " + RangeText(ClipToType<T>(f.range)));
  }
  if constexpr (std::is_same_v<T, uint64_t>) {
    if (v < 0) Fail(origin, f.path, text + " is out of range " + RangeText(ClipToType<T>(f.range)));
  } else {
    if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
      Fail(origin, f.path, text + " is out of range " + RangeText(ClipToType<T>(f.range)));
    }
  }
  return static_cast<T>(v);
}

template <typename T>
T FloatValue(const Field& f, const YAML::Node& node, const std::string& origin) {
  T v{};
  if (node.IsScalar() && ParseNumber(node.Scalar(), v)) {
    if (!std::isfinite(v)) Fail(origin, f.path, "expected a finite number, got " + Describe(node));
    return v;
  }
  Fail(origin, f.path, "expected a number, got " + Describe(node));
}

// sets one field from a YAML value; type errors name the origin and the key
void Assign(const Field& f, Config& config, const YAML::Node& node, const std::string& origin) {
  std::visit(Overloaded{
                 [&](int* p) { *p = IntegerValue<int>(f, node, origin); },
                 [&](int64_t* p) { *p = IntegerValue<int64_t>(f, node, origin); },
                 [&](uint64_t* p) { *p = IntegerValue<uint64_t>(f, node, origin); },
                 [&](float* p) { *p = FloatValue<float>(f, node, origin); },
                 [&](double* p) {
                   if (f.auto_allowed) {
                     if (node.IsNull() || (node.IsScalar() && node.Scalar() == "auto")) {
                       *p = NAN;
                       return;
                     }
                     double v = 0;
                     if (!node.IsScalar() || !ParseNumber(node.Scalar(), v) || !std::isfinite(v)) {
                       Fail(origin, f.path, "expected a number or auto, got " + Describe(node));
                     }
                     *p = v;
                     return;
                   }
                   *p = FloatValue<double>(f, node, origin);
                 },
                 [&](bool* p) {
                   const std::string text = node.IsScalar() ? node.Scalar() : "";
                   if (text == "true" || text == "True" || text == "TRUE") {
                     *p = true;
                   } else if (text == "false" || text == "False" || text == "FALSE") {
                     *p = false;
                   } else {
                     Fail(origin, f.path, "expected true or false, got " + Describe(node));
                   }
                 },
                 [&](std::string* p) {
                   if (node.IsNull()) {
                     p->clear();
                   } else if (node.IsScalar()) {
                     *p = node.Scalar();
                   } else {
                     Fail(origin, f.path, "expected a string, got " + Describe(node));
                   }
                 },
                 [&](std::vector<int>* p) {
                   std::vector<int> values;
                   bool ok = node.IsSequence();
                   for (std::size_t i = 0; ok && i < node.size(); ++i) {
                     int64_t v = 0;
                     ok = node[i].IsScalar() && ReadInteger(node[i].Scalar(), v) == IntStatus::kOk &&
                          v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max();
                     values.push_back(static_cast<int>(v));
                   }
                   if (!ok) Fail(origin, f.path, "expected a list of integers, got " + Describe(node));
                   *p = std::move(values);
                 },
                 [&](std::vector<std::string>* p) {
                   std::vector<std::string> names;
                   bool ok = node.IsSequence() || node.IsScalar() || node.IsNull();
                   if (node.IsScalar()) names.push_back(node.Scalar());
                   for (std::size_t i = 0; ok && node.IsSequence() && i < node.size(); ++i) {
                     ok = node[i].IsScalar() && !node[i].Scalar().empty();
                     if (ok) names.push_back(node[i].Scalar());
                   }
                   if (!ok) Fail(origin, f.path, "expected a string or a list of strings, got " + Describe(node));
                   *p = std::move(names);
                 },
             },
             f.ref(config));
}

// which source set each key: a file name or "--set key=value"
using Origins = std::map<std::string, std::string>;

std::string KeyName(const YAML::Node& key, const std::string& origin, const std::string& where) {
  if (!key.IsScalar()) {
    throw InputError(Prefix(origin) + where + "keys must be plain names, got " + Describe(key));
  }
  return key.Scalar();
}

void ReadDocument(Config& config, const YAML::Node& root, const std::string& source, Origins& origins) {
  if (!root.IsDefined() || root.IsNull()) return;  // an empty file: all defaults
  if (!root.IsMap()) {
    throw InputError(Prefix(source) + "expected a map of sections at the top level, got " + Describe(root));
  }
  std::set<std::string> seen;
  for (const auto& item : root) {
    const std::string name = KeyName(item.first, source, "top level: ");
    if (!seen.insert(name).second) Fail(source, name, "duplicate key");
    const YAML::Node& value = item.second;
    if (const Field* f = FindField(Sections().front(), name)) {
      Assign(*f, config, value, source);
      origins[f->path] = source;
      continue;
    }
    const Section* section = FindSection(name);
    if (section == nullptr) {
      const bool looks_like_section = value.IsMap() || value.IsNull();
      Fail(source, name,
           std::string(looks_like_section ? "unknown section" : "unknown key") + DidYouMean(SuggestTopLevel(name)));
    }
    if (value.IsNull()) continue;  // "a3c:" with nothing below it
    if (!value.IsMap()) Fail(source, name, "expected a map of keys, got " + Describe(value));
    std::set<std::string> seen_keys;
    const std::string where = name + ": ";
    for (const auto& entry : value) {
      const std::string key = KeyName(entry.first, source, where);
      std::string path = name;
      path += '.';
      path += key;
      if (!seen_keys.insert(key).second) Fail(source, path, "duplicate key");
      const Field* f = FindField(*section, key);
      if (f == nullptr) Fail(source, path, "unknown key" + DidYouMean(SuggestKey(name, key)));
      Assign(*f, config, entry.second, source);
      origins[f->path] = source;
    }
  }
}

std::string Trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return std::string(s);
}

void Override(Config& config, const std::string& assignment, Origins* origins) {
  const std::string origin = "--set " + assignment;
  const std::size_t eq = assignment.find('=');
  const std::string key = Trim(std::string_view(assignment).substr(0, eq));
  if (eq == std::string::npos || key.empty()) {
    throw InputError(origin + ": expected key.path=value, e.g. --set a3c.t_max=20");
  }
  const std::string text = Trim(std::string_view(assignment).substr(eq + 1));
  const Field* f = FindPath(key);
  if (f == nullptr) {
    const std::size_t dot = key.find('.');
    if (dot == std::string::npos && FindSection(key) != nullptr) {
      Fail(origin, key, "is a section; name one of its keys, e.g. " + FindSection(key)->fields.front().path);
    }
    const std::string section = dot == std::string::npos ? "" : key.substr(0, dot);
    const std::string leaf = dot == std::string::npos ? key : key.substr(dot + 1);
    Fail(origin, key, "unknown key" + DidYouMean(SuggestKey(section, leaf)));
  }
  // strings are taken verbatim (a run_dir may hold '#' or ": "), unless quoted
  const bool is_string = std::holds_alternative<std::string*>(f->ref(config));
  YAML::Node value;
  if (is_string && !text.empty() && text.front() != '"' && text.front() != '\'') {
    value = YAML::Node(text);
  } else {
    try {
      value = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      Fail(origin, key, "cannot read value '" + text + "': " + e.msg);
    }
  }
  Assign(*f, config, value, origin);
  if (origins != nullptr) (*origins)[f->path] = origin;
}

// ---- validation ----

void ValidateWith(const Config& config, const Origins& origins, const std::string& fallback) {
  const auto origin = [&](const std::string& path) {
    const auto it = origins.find(path);
    return it != origins.end() ? it->second : fallback;
  };
  for (const Section& s : Sections()) {
    for (const Field& f : s.fields) {
      const auto check_number = [&](auto v, const std::string& path) {
        if (!f.range.Contains(static_cast<double>(v))) {
          Fail(origin(f.path), path, ShortNumber(v) + " is out of range " + RangeText(f.range));
        }
      };
      std::visit(Overloaded{
                     [&](const int* p) { check_number(*p, f.path); },
                     [&](const int64_t* p) { check_number(*p, f.path); },
                     [&](const uint64_t*) {},  // every value is valid
                     [&](const float* p) { check_number(*p, f.path); },
                     [&](const double* p) {
                       if (f.auto_allowed && std::isnan(*p)) return;
                       if (!std::isfinite(*p)) {
                         Fail(origin(f.path), f.path,
                              ShortNumber(*p) + " is not a finite number" + (f.auto_allowed ? " or auto" : ""));
                       }
                       check_number(*p, f.path);
                     },
                     [&](const bool*) {},
                     [&](const std::string* p) {
                       if (f.choices.empty()) return;
                       for (const std::string& c : f.choices) {
                         if (*p == c) return;
                       }
                       Fail(origin(f.path), f.path,
                            "'" + *p + "' is not one of " + Join(f.choices, ", ") +
                                (p->empty() ? "" : DidYouMean(NearestMatch(*p, f.choices))));
                     },
                     [&](const std::vector<int>* p) {
                       for (std::size_t i = 0; i < p->size(); ++i) {
                         check_number((*p)[i], f.path + "[" + std::to_string(i) + "]");
                       }
                     },
                     [&](const std::vector<std::string>* p) {
                       for (std::size_t i = 0; i < p->size(); ++i) {
                         if ((*p)[i].empty()) Fail(origin(f.path), f.path + "[" + std::to_string(i) + "]", "is empty");
                       }
                     },
                 },
                 ConstRef(f, config));
    }
  }

  // rules that span fields
  if (config.model.torso == "mlp" && config.model.hidden.empty()) {
    Fail(origin("model.hidden"), "model.hidden",
         "must not be empty when model.torso is mlp (the mlp torso is its hidden layers)");
  }
  if (std::isfinite(config.a3c.entropy_final) && config.a3c.entropy_final < 0) {
    Fail(origin("a3c.entropy_final"), "a3c.entropy_final", "must be >= 0 or auto");
  }
  if (std::isfinite(config.a3c.entropy_final) && config.optim.lr_anneal_steps == 0 && config.runtime.max_steps == 0) {
    Fail(origin("a3c.entropy_final"), "a3c.entropy_final",
         "annealing needs a horizon: set optim.lr_anneal_steps or runtime.max_steps (both are 0)");
  }
  // the LunarLander variants: keys of that env alone (Gymnasium's make rejects them elsewhere)
  const EnvConfig lander;
  const bool variant = config.env.gravity != lander.gravity || config.env.enable_wind != lander.enable_wind ||
                       config.env.wind_power != lander.wind_power ||
                       config.env.turbulence_power != lander.turbulence_power;
  if (variant && config.env.id != "LunarLander-v3" && config.env.id != "LunarLanderContinuous-v3") {
    const char* key = config.env.gravity != lander.gravity           ? "env.gravity"
                      : config.env.enable_wind != lander.enable_wind ? "env.enable_wind"
                      : config.env.wind_power != lander.wind_power   ? "env.wind_power"
                                                                     : "env.turbulence_power";
    Fail(origin(key), key,
         "applies to LunarLander-v3 and LunarLanderContinuous-v3 only (env.id is " + config.env.id + ")");
  }
  if (variant && config.env.pixels) {
    Fail(origin("env.pixels"), "env.pixels",
         "the LunarLander variant keys (env.gravity, env.enable_wind, ...) "
         "are for the state-vector env; set env.pixels to false");
  }
  // NaN is auto; pixels need a chance to act ([0, 1)), MinAtar allows the original's p = 1
  const double sticky = config.env.sticky_actions;
  if (!std::isnan(sticky) && !(sticky >= 0 && (config.env.pixels ? sticky < 1 : sticky <= 1))) {
    Fail(origin("env.sticky_actions"), "env.sticky_actions",
         config.env.pixels ? "must be in [0, 1) or auto" : "must be in [0, 1] or auto");
  }
  if (!config.model.init_from.empty() && config.model.init_layers.empty()) {
    Fail(origin("model.init_layers"), "model.init_layers", "must name something to load from model.init_from");
  }
  if (config.model.init_from.empty() && !config.model.freeze.empty()) {
    Fail(origin("model.freeze"), "model.freeze",
         "freezes loaded layers, but model.init_from is empty (nothing is loaded)");
  }
  const bool dqn = config.algo == "dqn";
  if (dqn && config.dqn.target == "sarsa") {
    Fail(origin("dqn.target"), "dqn.target",
         "sarsa bootstraps from the action taken in s' and is for algo async_q, not dqn");
  }
  if (dqn && config.dqn.prioritized && config.dqn.priority_beta_steps == 0 && config.runtime.max_steps == 0) {
    Fail(origin("dqn.priority_beta_steps"), "dqn.priority_beta_steps",
         "prioritized replay anneals beta to 1 over a horizon: set dqn.priority_beta_steps or "
         "runtime.max_steps (both are 0)");
  }
  const int64_t stack = config.env.pixels ? config.env.frame_stack : 1;
  if (dqn && config.dqn.replay_capacity <= stack + config.dqn.n_step) {
    Fail(origin("dqn.replay_capacity"), "dqn.replay_capacity",
         Format(config.dqn.replay_capacity, " must exceed the frame stack (", stack, ") + dqn.n_step (",
                config.dqn.n_step, ")"));
  }
  if (dqn && config.dqn.replay_start > config.dqn.replay_capacity / 2) {
    // episode ends and the newest steps are entries but not transitions: a replay_start
    // close to the capacity might never be reached
    Fail(origin("dqn.replay_start"), "dqn.replay_start",
         Format(config.dqn.replay_start, " is more than half of dqn.replay_capacity (",
                config.dqn.replay_capacity, ")"));
  }
  if (config.acer.replay_capacity < config.acer.t_max) {
    Fail(origin("acer.replay_capacity"), "acer.replay_capacity",
         Format(config.acer.replay_capacity, " is less than acer.t_max = ", config.acer.t_max,
                " (the replay must hold one trajectory)"));
  }
  if (config.optim.lr_schedule == "linear" && config.optim.lr_anneal_steps == 0 && config.runtime.max_steps == 0) {
    Fail(origin("optim.lr_schedule"), "optim.lr_schedule",
         "linear needs a horizon: set optim.lr_anneal_steps or runtime.max_steps (both are 0)");
  }
}

// ---- writing ----

// shortest text that reads back to the same value, always with a '.' so that every YAML
// reader takes it for a float
template <typename T>
std::string YamlFloat(T v) {
  char buf[128];
  const T a = std::fabs(v);
  const bool fixed = a == 0 || (a >= T(1e-4) && a < T(1e16));
  const auto r =
      std::to_chars(buf, buf + sizeof buf, v, fixed ? std::chars_format::fixed : std::chars_format::scientific);
  std::string s(buf, r.ptr);
  if (s.find('.') == std::string::npos) {
    const std::size_t e = s.find('e');
    s.insert(e == std::string::npos ? s.size() : e, ".0");
  }
  return s;
}

std::string YamlString(const std::string& s) {
  static const std::set<std::string> reserved = {"true", "false", "yes",  "no",   "on",  "off",
                                                 "y",    "n",     "null", "auto", "nan", "inf"};
  bool plain = !s.empty() && (std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_' || s[0] == '/');
  for (const char c : s) {
    plain = plain && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-' || c == '/');
  }
  std::string lower;
  for (const char c : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (plain && !reserved.count(lower)) return s;
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char hex[8];
          std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned char>(c));
          out += hex;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string YamlValue(const Field& f, const Config& config) {
  return std::visit(
      Overloaded{
          [](const int* p) { return std::to_string(*p); },
          [](const int64_t* p) { return std::to_string(*p); },
          [](const uint64_t* p) { return std::to_string(*p); },
          [](const float* p) { return YamlFloat(*p); },
          [&](const double* p) { return f.auto_allowed && std::isnan(*p) ? std::string("auto") : YamlFloat(*p); },
          [](const bool* p) { return std::string(*p ? "true" : "false"); },
          [](const std::string* p) { return YamlString(*p); },
          [](const std::vector<int>* p) {
            std::vector<std::string> items;
            for (const int v : *p) items.push_back(std::to_string(v));
            return "[" + Join(items, ", ") + "]";
          },
          [](const std::vector<std::string>* p) {
            std::vector<std::string> items;
            for (const std::string& v : *p) items.push_back(YamlString(v));
            return "[" + Join(items, ", ") + "]";
          },
      },
      ConstRef(f, config));
}

std::string TypeName(const Field& f) {
  return std::visit(Overloaded{
                        [](const int*) { return "integer"; },
                        [](const int64_t*) { return "integer"; },
                        [](const uint64_t*) { return "unsigned integer"; },
                        [](const float*) { return "number"; },
                        [&](const double*) { return f.auto_allowed ? "number or auto" : "number"; },
                        [](const bool*) { return "bool"; },
                        [](const std::string*) { return "string"; },
                        [](const std::vector<int>*) { return "list of integers"; },
                        [](const std::vector<std::string>*) { return "list of strings"; },
                    },
                    ConstRef(f, Config{}));
}

// the allowed values; `code` wraps literal values for Markdown
std::string AllowedText(const Field& f, bool code) {
  const auto lit = [&](const std::string& s) { return code ? "`" + s + "`" : s; };
  return std::visit(
      Overloaded{
          [&](const int*) { return RangeText(f.range); },
          [&](const int64_t*) { return RangeText(f.range); },
          [&](const uint64_t*) { return RangeText(f.range); },
          [&](const float*) { return RangeText(f.range); },
          [&](const double*) { return f.auto_allowed ? "any finite number, or " + lit("auto") : RangeText(f.range); },
          [&](const bool*) { return lit("true") + ", " + lit("false"); },
          [&](const std::string*) {
            if (f.choices.empty()) return std::string("any");
            std::vector<std::string> items;
            for (const std::string& c : f.choices) items.push_back(lit(c));
            return Join(items, ", ");
          },
          [&](const std::vector<int>*) { return "each in " + RangeText(f.range); },
          [&](const std::vector<std::string>*) { return std::string("see the description"); },
      },
      ConstRef(f, Config{}));
}

}  // namespace

Config ParseConfig(const std::string& yaml_text, const std::string& source, const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    std::string where = source.empty() ? std::string("config") : source;
    if (!e.mark.is_null()) {
      where += ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1);
    }
    throw InputError(where + ": YAML syntax error: " + e.msg);
  }
  Config config;
  Origins origins;
  ReadDocument(config, root, source, origins);
  for (const std::string& assignment : overrides) Override(config, assignment, &origins);
  ValidateWith(config, origins, source);
  return config;
}

Config LoadConfigFile(const std::string& path, const std::vector<std::string>& overrides) {
  const auto cannot_read = [&](int error) {
    return InputError("cannot read config file '" + path + "': " + std::strerror(error));
  };
  errno = 0;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) throw cannot_read(errno);
  std::string text;
  char buf[8192];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, file)) > 0) text.append(buf, n);
  const bool failed = std::ferror(file) != 0;
  const int error = errno;
  std::fclose(file);
  if (failed) throw cannot_read(error != 0 ? error : EIO);
  return ParseConfig(text, path, overrides);
}

void ApplyOverride(Config& config, const std::string& assignment) { Override(config, assignment, nullptr); }

void Validate(const Config& config) { ValidateWith(config, {}, ""); }

std::string ToYaml(const Config& config) {
  std::string out;
  for (const Section& s : Sections()) {
    const std::string indent = s.name.empty() ? "" : "  ";
    if (!s.name.empty()) out += s.name + ":\n";
    for (const Field& f : s.fields) out += indent + f.key + ": " + YamlValue(f, config) + "\n";
  }
  return out;
}

namespace {
// a table cell may not hold a bare '|'
std::string EscapePipes(const std::string& s) {
  std::string out;
  for (const char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}
}  // namespace

std::string ConfigReferenceMarkdown() {
  const Config defaults;
  std::ostringstream md;
  md << "# Configuration reference\n\n"
     << "<!-- Generated from the field tables in src/io/config.cc by "
        "scripts/gen_config_docs.sh; edit those, not this file. -->\n\n"
     << "A run is configured by one YAML file: the top-level key `algo` and one map per "
        "section below. Every key is optional and falls back to its default. An unknown "
        "key, a value of the wrong type or out of range, or an inconsistent combination "
        "stops `asyncrl` with exit code 2 and a message naming the file and the key, "
        "e.g. `configs/x.yaml: a3c.tmax: unknown key (did you mean a3c.t_max?)`. The "
        "`config.yaml` in a run directory is the fully resolved config, every key "
        "present; it reads back to the same values, floats bit for bit.\n\n"
     << "**Overrides.** `--set key.path=value` (repeatable) changes one key after the file "
        "is read and before the config is checked, in the order given. The value is read "
        "as a YAML scalar or flow sequence: `--set optim.lr=1e-3`, "
        "`--set model.hidden=[64,64]`, `--set runtime.stop_on_target=false`. String values "
        "are taken verbatim unless quoted.\n\n"
     << "**`auto`.** `runtime.target_return: auto` (or `null`) takes the environment's "
        "reward threshold as the return that counts as solved.\n\n"
     << "**Numbers.** Integer keys take whole numbers in any notation (`max_steps: 1e7`) "
        "but reject fractions; booleans are `true` or `false`.\n";
  for (const Section& s : Sections()) {
    md << "\n## " << (s.name.empty() ? "Top level" : "`" + s.name + "`") << "\n\n"
       << s.description << "\n\n"
       << "| key | type | default | allowed | description |\n"
       << "| --- | --- | --- | --- | --- |\n";
    for (const Field& f : s.fields) {
      std::string value = YamlValue(f, defaults);
      md << "| `" << f.path << "` | " << TypeName(f) << " | `" << value << "` | " << AllowedText(f, true) << " | "
         << EscapePipes(f.description) << " |\n";
    }
  }
  return md.str();
}

std::string ConfigReferenceText(const std::string& prefix) {
  const Config defaults;
  std::string out;
  for (const Section& s : Sections()) {
    for (const Field& f : s.fields) {
      if (f.path.rfind(prefix, 0) != 0) continue;
      out += "  " + f.path + " = " + YamlValue(f, defaults) + "  (" + TypeName(f) + ", " + AllowedText(f, false) +
             ")\n      " + f.description + "\n";
    }
  }
  if (out.empty()) throw InputError("config: no key starts with '" + prefix + "' (asyncrl config lists them all)");
  return out;
}

std::vector<std::string> ConfigKeys() { return AllPaths(); }

std::vector<std::string> DifferingKeys(const Config& a, const Config& b) {
  std::vector<std::string> keys;
  for (const Section& s : Sections()) {
    for (const Field& f : s.fields) {
      const bool same = std::visit(
          [&](auto* pa) {
            const auto* pb = std::get<decltype(pa)>(ConstRef(f, b));
            using T = std::remove_cvref_t<decltype(*pa)>;
            if constexpr (std::is_floating_point_v<T>) {
              return *pa == *pb || (std::isnan(*pa) && std::isnan(*pb));
            } else {
              return *pa == *pb;
            }
          },
          ConstRef(f, a));
      if (!same) keys.push_back(f.path);
    }
  }
  return keys;
}

bool operator==(const Config& a, const Config& b) { return DifferingKeys(a, b).empty(); }

}  // namespace asyncrl::io
