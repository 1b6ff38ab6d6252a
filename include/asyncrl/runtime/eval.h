// Evaluation of a trained policy: N episodes on env instances of its own, with the
// policy of a checkpoint, optionally recorded to a video.
//
//   seeds    episode i resets its env with EvalEpisodeSeed(seed, i), a stream of its own
//            (the training envs use streams 1000 + worker), so eval episodes are fresh
//            start states; episode i is the same whatever the number of episodes.
//   actions  kGreedy (the default, the usual convention for reporting a trained policy):
//            argmax of the logits (or Q values); for a Gaussian policy its mean, clipped
//            to the action box. kSample: a ~ pi(.|s), as the workers act (the A3C paper's
//            policy-gradient convention). kRandom: uniformly random actions and no model,
//            the baseline. epsilon > 0: with that probability a uniformly random action
//            instead (the DQN convention is epsilon 0.05 with up to 30 no-op starts).
//   returns  raw: summed from RawReward, so unclipped even when the run trained on
//            clipped rewards.
//   no-ops   noop_max < 0 keeps the config's env (pixel envs have env.noop_max no-op
//            starts, vector envs none); noop_max >= 0 sets U{1..noop_max} no-op starts
//            (0: none) where the env has a no-op action.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/config.h"
#include "asyncrl/nn/model.h"

namespace asyncrl::runtime {

enum class EvalMode { kGreedy, kSample, kRandom };
const char* EvalModeName(EvalMode mode);  // "greedy", "sample", "random"

struct EvalOptions {
  int episodes = 30;  // >= 1
  uint64_t seed = 0;  // eval seeds derive from it (EvalEpisodeSeed)
  EvalMode mode = EvalMode::kGreedy;
  double epsilon = 0.0;  // [0, 1]
  int noop_max = -1;     // see the top of this file
  // video of the first video_episodes episodes (none when video_path is empty): frames
  // from Render() at its size, the episode, step and return drawn in the top left corner
  std::string video_path;
  int video_episodes = 1;  // >= 1
  double fps = 0.0;        // 0: the env's own rate (DefaultFps)
  std::string codec;       // a FOURCC; empty: by extension, with the MJPG AVI fallback
};

// Throws InputError naming the option (by its command-line flag) that is out of range.
void ValidateEvalOptions(const EvalOptions& options);

// The env seed of eval episode i.
uint64_t EvalEpisodeSeed(uint64_t seed, int episode);

// Frames per second that play an env's renders in real time: its simulation rate
// (CartPole 50, Acrobot 15, MountainCar 30, LunarLander 50, CarRacing 50, else 30), divided by the
// action repeat of a pixel env (one render per agent step).
double DefaultFps(const io::Config& config);

struct EpisodeOutcome {
  double ret = 0.0;  // raw return
  int64_t length = 0;
  bool truncated = false;  // ended by the time limit, not by a terminal state
  uint64_t seed = 0;
};

struct EvalStats {
  double mean = 0.0, std = 0.0, min = 0.0, max = 0.0;  // of the returns; std with 1/N
  double mean_length = 0.0;
};
EvalStats Summarise(const std::vector<EpisodeOutcome>& episodes);

struct EvalResult {
  std::vector<EpisodeOutcome> episodes;
  EvalStats stats;
  std::string policy;  // in words: what chose the actions and how episodes started
  double wall_s = 0.0;
  std::string video_path;   // the file written (the MJPG AVI fallback may change it)
  std::string video_codec;  // e.g. "H.264 (avc1)"
  int64_t video_frames = 0;
  int video_width = 0, video_height = 0;
  double video_fps = 0.0;
};

// A trained policy as a checkpoint holds it.
struct Policy {
  io::Config config;  // the run's resolved config (the checkpoint header's)
  io::CheckpointHeader header;
  std::vector<float> params;  // the global parameters ("params" section)
  std::string checkpoint_path;
  std::string run_dir;               // the run directory when the target was one, else empty
  std::vector<std::string> skipped;  // damaged checkpoints passed over, one line each
};

// Loads a run directory's newest valid checkpoint, or a checkpoint file. Throws
// InputError for a path that does not exist, a run directory without a valid checkpoint,
// a damaged file, or a header whose config does not parse.
Policy LoadPolicy(const std::string& target);

// The env and model of a config, and the episode loop. Building it checks that the
// config's env and model go together; Run does not allocate per step (video aside).
class Evaluator {
 public:
  explicit Evaluator(const io::Config& config);
  ~Evaluator();

  nn::Model& model() { return *model_; }
  const io::Config& config() const { return config_; }

  // Plays options.episodes episodes with these parameters (model().num_params() floats;
  // unused by kRandom). on_episode, when given, sees each finished episode (index from 0).
  // Throws InputError for invalid options, a video that cannot be opened (before any
  // episode is played) or kSample on a model without a policy head; a video is written
  // whole or not at all.
  EvalResult Run(std::span<const float> params, const EvalOptions& options,
                 const std::function<void(int, const EpisodeOutcome&)>& on_episode = {});

 private:
  io::Config config_;
  std::unique_ptr<nn::Model> model_;
  env::Space action_space_;
  nn::Shape obs_shape_;
};

// Evaluates a loaded policy: checks its parameters against the model its config builds
// (the checkpoint's model signature and parameter count), then Evaluator::Run.
EvalResult Evaluate(const Policy& policy, const EvalOptions& options,
                    const std::function<void(int, const EpisodeOutcome&)>& on_episode = {});

// The content of eval.json: what was evaluated (checkpoint, steps, env, policy, seed),
// the statistics and the per-episode returns and lengths.
std::string EvalJson(const Policy& policy, const EvalOptions& options, const EvalResult& result);

}  // namespace asyncrl::runtime
