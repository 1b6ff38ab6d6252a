// Atari 2600 games through the Arcade Learning Environment (Bellemare et al. 2013), as
// Gymnasium's `ALE/<Game>-v5` ids, for ROMs the user supplies.
//
// Built when CMake finds the ALE's C++ library (find_package(ale), option ASYNCRL_WITH_ALE;
// scripts/build_ale.sh builds it from source). Without it the functions below exist but
// register nothing, and ConfigureAle rejects an ALE id or a ROM path with one line.
//
// Where ROMs come from: every <game>.bin in the folder $ALE_ROMS_DIR (registered with the
// built-ins) and the file of the config key env.rom_path (ConfigureAle). A ROM is accepted
// only when its MD5 is one the ALE supports (ALE's own check, ALEInterface::isSupportedROM);
// its game name gives the id: space_invaders -> ALE/SpaceInvaders-v5.
//
// The env steps ONE emulator frame per Step (ALE frame_skip 1, no sticky actions inside
// the ALE). Gymnasium's v5 defaults are the pixel pipeline's stages (pixels.h), as the
// shipped Atari configs set them: env.action_repeat 4 (frame skip, max over the last two
// frames), env.sticky_actions 0.25 (per frame, as the ALE applies it), and the registered
// limit of 108,000 frames (TimeLimit, counted in frames); no-op starts (env.noop_max) and
// reward clipping as in the DQN and A3C papers. So `env.pixels: true` on ALE/Pong-v5 is
// what the papers trained on, and every stage is the one CartPole-from-pixels uses.
//
// Observation without the pixel pipeline: the screen, Box(1x210x160) grayscale (the ALE's
// own luminance palette, Gymnasium's obs_type="grayscale") or Box(3x210x160) RGB
// (env.ale_obs_type rgb), floats in [0, 1], channels first. RenderObservationInto (what the
// pixel pipeline preprocesses) is that screen as CV_8UC3: in grayscale mode the gray value
// in all three channels, so that COLOR_RGB2GRAY gives back exactly the ALE's grayscale.
// Render is the RGB screen, 210 rows x 160 columns.
//
// Determinism: Reset(seed) reseeds the emulator's RNG (the one that randomises RAM and the
// RIOT timer at power-on) from the seed and the id, then resets the game; given that seed
// and the actions, everything after is deterministic. SaveState holds the ALE's state
// (cloneState with its RNG, serialised), the emulator's system RNG, the screen, and the
// episode flags.
//
// Threads: each AleEnv owns its ALEInterface; instances share no mutable state in this ALE
// version (its static tables are built under std::call_once). Construction and loadROM
// take a process-wide mutex anyway: ALE releases before 0.9 filled TIA's and the CPU's
// static tables in the first constructor without synchronisation, and find_package may
// find such a release; it costs one lock per worker, at start.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"

namespace ale {
class ALEInterface;
}

namespace asyncrl::env {

// Whether this build has the ALE adapter.
bool AleAvailable();

// How every ALE env made after ConfigureAle is built (config keys env.*).
struct AleOptions {
  std::string rom_path;                // env.rom_path: a ROM file; registers its id (empty: none)
  bool full_action_space = false;      // env.full_action_space: all 18 actions, else the game's minimal set
  bool episodic_life = false;          // env.episodic_life: a lost life ends the episode (see AleEnv)
  std::string obs_type = "grayscale";  // env.ale_obs_type: grayscale | rgb
};

// The id of a game name, as Gymnasium spells it: "space_invaders" -> "ALE/SpaceInvaders-v5".
std::string AleGameId(const std::string& game);

// The ALE's name of the game of a ROM file ("tetris"), after checking that the file
// exists, is a plain file of a size an Atari 2600 cartridge can have (2 KiB .. 512 KiB)
// and has the MD5 of a ROM the ALE supports. InputError naming the file and the problem
// otherwise (also when this build has no ALE).
std::string AleRomGame(const std::string& path);

// Registers ALE/<Game>-v5 for each supported <game>.bin in $ALE_ROMS_DIR (others are left
// out, silently: `asyncrl envs` lists what was registered). Called with the built-ins;
// idempotent; never throws.
void RegisterAleRomsDir();

// Applies `options` to the ALE envs made from now on, registering the id of
// options.rom_path (which takes precedence over a ROM of the same game in $ALE_ROMS_DIR).
// `env_id` is the id the run asks for: an `ALE/...` id without a ROM, or a rom_path of
// another game, throws InputError saying where to put the ROM. Call before workers start.
void ConfigureAle(const AleOptions& options, const std::string& env_id);

// The lives left of the ALE env inside `env` (through the pixel, time-limit and guard
// wrappers the factory puts around it), or nullopt when there is none. Step results carry
// no info dict; this is where `lives()` is read.
std::optional<int> AleLivesOf(const Env& env);

class AleEnv;
// The AleEnv inside `env` (through the same wrappers), or nullptr.
const AleEnv* FindAleEnv(const Env& env);

class AleEnv final : public Env {
 public:
  static constexpr uint32_t kStateVersion = 1;
  static constexpr int kScreenHeight = 210;
  static constexpr int kScreenWidth = 160;
  static constexpr int kMaxFrames = 108000;  // Gymnasium v5: max_num_frames_per_episode

  // The spec of the id of `game` (max_episode_steps 108,000 frames, no-op action 0, render
  // 210x160 at 60 fps).
  static EnvSpec SpecFor(const std::string& game);

  // Loads `rom_path` (checked with AleRomGame first: the ALE exits the process on a ROM it
  // cannot load). InputError on a bad ROM or option.
  AleEnv(const std::string& rom_path, const AleOptions& options);
  ~AleEnv() override;

  const EnvSpec& spec() const override { return spec_; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  // One frame. terminated: game over, or with episodic_life a life lost (the next Reset
  // without a seed then continues the same game, as baselines' EpisodicLifeEnv; a real
  // reset happens at game over or on Reset with a seed).
  StepResult Step(const Action& action, std::span<float> obs) override;
  cv::Mat Render() const override;
  void RenderInto(cv::Mat& out) const override;
  void RenderObservationInto(cv::Mat& out) const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  int lives() const;
  // The ALE action of each action index (the minimal set, or all 18).
  const std::vector<int>& action_set() const { return action_set_; }
  const std::string& game() const { return game_; }
  // Frames since the start of the episode (the ALE's count).
  int episode_frame() const;
  // The emulator, for tests and tools that read what the ALE itself reports.
  ale::ALEInterface& ale() const { return *ale_; }

 private:
  void WriteObs(std::span<float> obs) const;

  std::unique_ptr<ale::ALEInterface> ale_;
  std::string game_;
  std::string md5_;
  EnvSpec spec_;
  Space observation_space_;
  Space action_space_;
  std::vector<int> action_set_;
  bool rgb_ = false;
  bool episodic_life_ = false;
  bool needs_reset_ = true;
  bool life_lost_ = false;  // the last episode ended with a life lost, not the game
  int lives_ = 0;
  mutable std::vector<uint8_t> pixels_;  // scratch: one screen, gray or RGB
};

}  // namespace asyncrl::env
