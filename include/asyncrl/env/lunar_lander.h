// LunarLander-v3 and LunarLanderContinuous-v3 as in Gymnasium
// (gymnasium/envs/box2d/lunar_lander.py), simulated with Box2D 2.4.1: a lander starts at
// the top centre with a random push and must come to rest on the pad between the flags.
//
// Observation Box(8) float32 [x, y, vx, vy, angle, angular velocity, leg 0 contact,
// leg 1 contact], positions and velocities scaled as Gymnasium scales them (x = 0 and
// y = 0 at the pad with the legs down). Actions: LunarLander-v3 Discrete(4): 0 noop,
// 1 left engine, 2 main engine, 3 right engine; LunarLanderContinuous-v3 Box(2) in
// [-1, 1]: main throttle (off for <= 0, 50..100 % for (0, 1]) and side engines (off for
// |a1| <= 0.5, left for a1 < -0.5, right for a1 > 0.5); values outside [-1, 1] are
// clipped, non-finite ones are rejected (InputError).
//
// Reward: the change of the shaping potential
//   -100 |(x, y)| - 100 |(vx, vy)| - 100 |angle| + 10 leg0 + 10 leg1
// minus 0.3 per frame of full main engine and 0.03 per frame of side engine. Terminated
// with -100 when the lander body touches the ground or |x| >= 1, with +100 when it comes
// to rest (its Box2D body falls asleep). Make wraps it in a TimeLimit of 1000 steps.
//
// The observation bounds are Gymnasium v3's declared ones (+-2.5, +-2.5, +-10, +-10,
// +-2 pi, +-10, [0, 1], [0, 1]); values are not clipped to them. As in Gymnasium the angle
// is not wrapped, so a lander that spins more than a full turn, or one flying above
// about 20 m (y > 2.5), leaves the box; random and heuristic play stay inside it.
//
// Faithfulness to Gymnasium: constants, terrain, bodies, joints (with the leg joints'
// reference angle of +-0.05 that pybox2d sets implicitly), RNG draw order, engine
// impulses (with the 17/14 side-engine offset asymmetry), reward and termination follow
// the Python source. Not bit-identical: the RNG is asyncrl's xoshiro stream rather than
// numpy's PCG64, and Box2D 2.4.1's revolute-joint solver differs numerically from the
// 2.3 that pybox2d bundles. The statistical check is Gymnasium's heuristic controller,
// whose mean returns match the published 1000-episode means (tests/env/lunar_lander_test).
// Decorative particles are not simulated (Gymnasium creates them only when rendering and
// they cannot touch the lander).
//
// A new Box2D world is built on every Reset, as Gymnasium v3 does: a reused world keeps
// broad-phase and contact ordering from earlier episodes, which makes a seed's trajectory
// depend on history. So Reset allocates (the world, and Box2D's pools with malloc). Step
// allocates nothing itself for episodes up to 1024 steps (the action log's reserve);
// inside b2World::Step, Box2D's pool allocator mallocs about once per episode (measured:
// 1993 mallocs in 200,000 random steps over 2094 episodes): the fresh world's pool taking
// a block size it has not needed before.
//
// SaveState/RestoreState: Box2D's world cannot be serialised exactly, so the state holds
// what determines it: the RNG state at the start of the current episode's Reset, the
// actions of the episode so far, and the current RNG state and observation. RestoreState
// rebuilds the world by replaying them (Box2D is deterministic for the same calls on the
// same binary), then checks that the replay reaches the saved RNG state and observation;
// bytes that do not (corrupt, or saved by another build) are rejected with InputError.
// Cost: O(episode length) world steps on restore (about 1000 for a full episode, a few
// tens of milliseconds), and 8 bytes per step of the episode in memory and in the state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

struct LunarLanderOptions {
  bool continuous = false;        // LunarLanderContinuous-v3 when true
  double gravity = -10.0;         // m/s^2, must lie in (-12, 0)
  bool enable_wind = false;       // wind and turbulence while neither leg touches ground
  double wind_power = 15.0;       // peak lateral wind force; Gymnasium recommends [0, 20]
  double turbulence_power = 1.5;  // peak torque; Gymnasium recommends [0, 2]
};

class LunarLander final : public Env {
 public:
  static constexpr double kFps = 50.0;
  static constexpr double kScale = 30.0;  // pixels per metre
  static constexpr double kMainEnginePower = 13.0;
  static constexpr double kSideEnginePower = 0.6;
  static constexpr double kInitialRandom = 1000.0;  // initial force ~ U(-1000, 1000)^2
  static constexpr double kLegAway = 20.0;          // pixels
  static constexpr double kLegDown = 18.0;
  static constexpr double kLegW = 2.0;
  static constexpr double kLegH = 8.0;
  static constexpr double kLegSpringTorque = 40.0;
  static constexpr double kSideEngineHeight = 14.0;
  static constexpr double kSideEngineAway = 12.0;
  static constexpr double kMainEngineYLocation = 4.0;
  static constexpr int kViewportW = 600;
  static constexpr int kViewportH = 400;
  static constexpr double kW = kViewportW / kScale;  // 20 m
  static constexpr double kH = kViewportH / kScale;  // 13.333 m
  static constexpr int kChunks = 11;
  static constexpr double kHelipadY = kH / 4;
  static constexpr double kMainFuel = 0.30;  // reward per frame of full main engine
  static constexpr double kSideFuel = 0.03;
  static constexpr int kVelocityIterations = 6 * 30;
  static constexpr int kPositionIterations = 2 * 30;
  static constexpr uint32_t kStateVersion = 1;
  static constexpr std::size_t kObsSize = 8;
  static constexpr int kNumActions = 4;  // discrete

  // id LunarLander-v3 / LunarLanderContinuous-v3, max_episode_steps 1000, reward_threshold 200.
  static const EnvSpec& Spec();
  static const EnvSpec& ContinuousSpec();

  // Throws InputError for gravity outside (-12, 0) or non-finite powers.
  explicit LunarLander(const LunarLanderOptions& options = {});
  ~LunarLander() override;
  LunarLander(const LunarLander&) = delete;
  LunarLander& operator=(const LunarLander&) = delete;

  const EnvSpec& spec() const override;
  const Space& observation_space() const override;
  const Space& action_space() const override;
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  // Gymnasium's picture at 600x400: black sky, white ground, yellow flags on white poles,
  // lander and legs in purple with dark outlines. All black before the first Reset.
  cv::Mat Render() const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  const LunarLanderOptions& options() const { return options_; }

  // Read-only views of the simulation, for tests and tools; valid after the first Reset.
  struct BodyState {
    double x = 0, y = 0;    // metres, origin bottom left
    double vx = 0, vy = 0;  // m/s
    double angle = 0;       // radians, counter-clockwise, not wrapped
    double angular_velocity = 0;
    bool awake = true;
  };
  BodyState lander_state() const;
  bool leg_contact(int leg) const;  // leg 0 is the one on the +x side
  bool game_over() const;           // the lander body has touched the ground
  // Terrain heights at the 11 chunk edges, x = 2 m * i (the pad spans chunks 4..6).
  std::span<const double> terrain_heights() const;
  double prev_shaping() const;
  // Steps since the last Reset (the Reset's own physics step not counted).
  int64_t episode_steps() const;

 private:
  struct Episode;  // everything a Reset replaces (world, RNG, action log), in the .cc

  LunarLanderOptions options_;
  std::unique_ptr<Episode> episode_;
};

}  // namespace asyncrl::env
