// The MinAtar envs: one env::Env around any minatar::Game (game.h), registered as
// MinAtar/<Game>-v0 (the full six actions n, l, u, r, d, f) and MinAtar/<Game>-v1 (the game's
// minimal set), from ../shared/reference/minatar.md section 1.
//
// Observation Box(C x 10 x 10) of 0/1 floats, channels first (element k*100 + r*10 + c is
// channel k of row r, column c; the spec indexes [r][c][k]). The wrapper owns the sticky
// rule of 1.4 and the one random stream of 1.5 that the rule and the game share, so that
// the trajectories of a seed agree bit for bit with the original's:
//  - every step first draws U; if U < sticky_actions the last executed action (a full-set
//    index, no-op at construction, kept across resets) replaces the agent's;
//  - Reset(seed) reseeds that stream with the seed (seeds below 2^32: std::mt19937(seed),
//    the original's RandomState(seed)); Reset without a seed continues it.
// Rewards are the game's integer rewards. Only a game's own end terminates: none has a step
// limit, except Freeway, whose 2501-step clock asyncrl reports as a truncation (registered
// with max_episode_steps 2501; the original reports it as termination, with the same steps
// and returns). Seaquest under a policy that never dives never ends: cap such runs with
// env.max_episode_steps.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/env/minatar/game.h"

namespace asyncrl::env::minatar {

struct MinAtarOptions {
  double sticky_actions = 0.1;  // spec 1.4, [0, 1]; 1: the agent never has control
  bool ramping = true;          // spec 1.6, the difficulty ramp of Asterix, Seaquest, SpaceInvaders
};

// A game this build has: its name in the ids, its rules, its minimal action set (spec 1.2,
// full-set indices) and the registered step limit (0: none).
struct GameEntry {
  const char* name;
  std::unique_ptr<Game> (*make)();
  std::vector<int> minimal_actions;
  int max_episode_steps = 0;
};
const std::vector<GameEntry>& Games();

// Whether `id` names a MinAtar env ("MinAtar/" prefix).
bool IsMinAtarId(std::string_view id);
// The env of a registered MinAtar id with those options, without a time limit. Throws
// InputError for an unknown id or options out of range.
std::unique_ptr<Env> MakeMinAtar(const std::string& id, const MinAtarOptions& options = {});
// Registers the two ids of every game of Games() (the built-ins call it).
void RegisterMinAtarEnvs();

class MinAtarEnv final : public Env {
 public:
  static constexpr uint32_t kStateVersion = 1;
  static constexpr int kRenderCell = 16;  // pixels per grid cell: Render() is 160 x 160

  // `action_set` maps agent indices to full-set actions (6 entries for v0).
  MinAtarEnv(EnvSpec spec, std::unique_ptr<Game> game, std::vector<int> action_set, const MinAtarOptions& options);

  const EnvSpec& spec() const override { return spec_; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const env::Action& action, std::span<float> obs) override;
  cv::Mat Render() const override;
  void RenderInto(cv::Mat& out) const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  // The original's act (spec 1.3, 1.4) with a full-set action: the sticky draw and the
  // last-action update happen on every call; once the game is terminal it returns
  // (0, true) and changes nothing else. Step is this plus the Env contract (the agent's
  // index mapped through the action set, an error after the end, the observation).
  struct ActResult {
    int reward = 0;
    bool terminal = false;
  };
  ActResult Act(int full_action);
  // The current observation (channels() * 100 floats).
  void Observe(std::span<float> obs) const;

  const Game& game() const { return *game_; }
  Game& game() { return *game_; }
  Stream& stream() { return stream_; }
  int last_action() const { return last_action_; }
  std::span<const int> action_set() const { return action_set_; }

 private:
  EnvSpec spec_;
  std::unique_ptr<Game> game_;
  std::vector<int> action_set_;
  MinAtarOptions options_;
  Space observation_space_;
  Space action_space_;
  std::size_t obs_size_;
  Stream stream_;
  int last_action_ = kNoop;  // spec 1.4: a full-set index, not changed by Reset
  bool needs_reset_ = true;
};

}  // namespace asyncrl::env::minatar
