// CarRacing-v3 as in Gymnasium (gymnasium/envs/box2d/car_racing.py and car_dynamics.py),
// simulated with Box2D 2.4.1: a top-down car on a random closed track, rewarded
// -0.1 per frame and +1000/N for every one of the N road tiles it touches first.
//
// Observation: the 96x96 RGB picture Gymnasium calls state_pixels (car-centred, rotated
// with the car, zooming in during the first second, with the indicator bar and score at
// the bottom), as Box({3, 96, 96}) floats in [0, 1]: channel-major (R, G, B planes) and
// byte / 255, the repository's pixel convention (pixels.h); Gymnasium's is the same bytes
// as a (96, 96, 3) uint8 array. state_frame() gives the bytes themselves.
//
// Actions: CarRacing-v3 Box(3) [steer, gas, brake] in [-1, 0, 0]..[1, 1, 1] (steer +1 is
// full right; gas is clipped to [0, 1] and ramps up by at most 0.1 per step; brake >= 0.9
// locks the wheels); values are used unclipped as Gymnasium uses them, non-finite ones
// are rejected (InputError). CarRacingDiscrete-v3 (Gymnasium's continuous=False)
// Discrete(5): 0 noop, 1 steer right (-0.6 to the car), 2 steer left, 3 gas 0.2, 4 brake 0.8.
//
// Episode end: terminated when every tile has been touched, or when the car enters tile 0
// for the first time with more than lap_complete_percent of the tiles touched; terminated
// with reward -100 (replacing the step's reward) when the hull leaves the square
// |x|, |y| <= 333.3 m. Make wraps it in a TimeLimit of 1000 steps.
//
// Faithfulness to Gymnasium: constants, the track generation (12 checkpoints, turn rate,
// the closed-loop slice, glue check, retries, border flags), the tiles as sensors with the
// friction detector, the car's bodies, joints, engine, brake, steering motor and tyre
// friction model, the reward and the end conditions follow the Python source (reference
// facts in docs/ENVS.md). Not bit-identical: the RNG is asyncrl's xoshiro stream instead of
// numpy's PCG64 (same draws in the same order), Box2D 2.4.1's revolute-joint solver differs
// numerically from the 2.3 pybox2d bundles, and a new Box2D world is built on every Reset
// (Gymnasium keeps one world, whose broad-phase order then depends on earlier episodes).
// The statistical check is the mean return of constant actions against envpool's figures
// for Gymnasium (tests/env/car_racing_test.cc). Skid marks are not simulated (visual only).
//
// The picture is drawn directly at 96x96 with exact-area anti-aliasing (src/env/raster.h),
// mapping Gymnasium's 1000x800 window onto it as pygame's smoothscale does (non-uniformly),
// instead of drawing 1000x800 and scaling down; the score is drawn as seven-segment digits.
// Render() draws the same scene at 600x400 (Gymnasium's rgb_array).
//
// Allocation: Reset allocates the world (and Box2D's pools, with malloc); Step allocates
// nothing for episodes up to 1024 steps (the action log's reserve).
//
// SaveState/RestoreState: as for LunarLander, the state holds the RNG at the start of the
// episode's Reset and the actions since; RestoreState rebuilds the world by replaying them
// and checks the replay against the saved RNG state, reward, time and hull pose (bytes that
// do not replay are rejected with InputError). Cost: O(episode length) physics steps on
// restore (no drawing until the last), 12 bytes per step (continuous) in the state.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <vector>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

struct CarRacingOptions {
  bool continuous = true;              // CarRacing-v3 when true, CarRacingDiscrete-v3 when false
  double lap_complete_percent = 0.95;  // fraction of tiles before re-entering tile 0 ends the lap, (0, 1]
  bool domain_randomize = false;       // random road, background and grass colours on every Reset
};

// Gymnasium's FrictionDetector bookkeeping of touched tiles, on its own so that the lap
// rule can be checked with a constructed case.
class LapProgress {
 public:
  // A track of n tiles, none touched.
  void Start(int n, double lap_complete_percent);
  // A wheel began touching tile idx. Returns whether it is the tile's first touch (worth
  // 1000 / n to the env); the first touch of tile 0 with more than lap_complete_percent of
  // the tiles touched (counting tile 0) completes the lap.
  bool Touch(int idx);
  bool visited(int idx) const { return visited_[static_cast<std::size_t>(idx)] != 0; }
  int tiles() const { return n_; }
  int visited_count() const { return visited_count_; }
  bool new_lap() const { return new_lap_; }
  // Gymnasium's end-of-lap condition: every tile touched, or new_lap().
  bool finished() const { return visited_count_ == n_ || new_lap_; }
  // Capacity for tracks of up to n tiles, so that Start allocates nothing.
  void Reserve(int n) { visited_.reserve(static_cast<std::size_t>(n)); }

 private:
  int n_ = 0;
  double lap_complete_percent_ = 0.95;
  std::vector<uint8_t> visited_;
  int visited_count_ = 0;
  bool new_lap_ = false;
};

class CarRacing final : public Env {
 public:
  static constexpr int kStateW = 96, kStateH = 96;
  static constexpr int kVideoW = 600, kVideoH = 400;
  static constexpr int kWindowW = 1000, kWindowH = 800;
  static constexpr double kScale = 6.0;
  static constexpr double kTrackRad = 900.0 / kScale;    // 150 m
  static constexpr double kPlayfield = 2000.0 / kScale;  // 333.3 m
  static constexpr double kFps = 50.0;
  static constexpr double kZoom = 2.7;
  static constexpr double kTrackDetailStep = 21.0 / kScale;  // 3.5 m
  static constexpr double kTrackTurnRate = 0.31;
  static constexpr double kTrackWidth = 40.0 / kScale;  // half-width, 6.67 m
  static constexpr double kBorder = 8.0 / kScale;
  static constexpr int kBorderMinCount = 4;
  static constexpr double kGrassDim = kPlayfield / 20.0;
  static constexpr int kCheckpoints = 12;
  static constexpr int kVelocityIterations = 6 * 30;
  static constexpr int kPositionIterations = 2 * 30;
  static constexpr int kNumActions = 5;  // discrete
  static constexpr uint32_t kStateVersion = 1;
  static constexpr std::size_t kObsSize = 3 * kStateW * kStateH;

  // ids CarRacing-v3 / CarRacingDiscrete-v3, max_episode_steps 1000, reward_threshold 900.
  static const EnvSpec& Spec();
  static const EnvSpec& DiscreteSpec();

  // Throws InputError for lap_complete_percent outside (0, 1].
  explicit CarRacing(const CarRacingOptions& options = {});
  ~CarRacing() override;
  CarRacing(const CarRacing&) = delete;
  CarRacing& operator=(const CarRacing&) = delete;

  const EnvSpec& spec() const override;
  const Space& observation_space() const override;
  const Space& action_space() const override;
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  // The scene at 600x400 (Gymnasium's rgb_array); black before the first Reset.
  cv::Mat Render() const override;
  void RenderInto(cv::Mat& out) const override;
  // The 96x96 state frame (a copy of state_frame(); black before the first Reset): what
  // the pixel wrappers preprocess.
  void RenderObservationInto(cv::Mat& out) const override;
  std::vector<uint8_t> SaveState() const override;
  void RestoreState(std::span<const uint8_t> bytes) override;

  const CarRacingOptions& options() const { return options_; }

  // Read-only views for tests and tools; valid after the first Reset.
  struct TrackPoint {
    double alpha = 0, beta = 0, x = 0, y = 0;  // polar angle of the point, heading angle, metres
  };
  // The closed track, one point per tile (tile i spans points i-1 and i).
  std::span<const TrackPoint> track() const;
  // Whether tile i has the red-white border (sharp turns).
  bool border(int tile) const;
  // Track generations tried by the last Reset (1 when the first succeeded).
  int track_attempts() const;
  const LapProgress& progress() const;
  struct BodyState {
    double x = 0, y = 0, angle = 0, vx = 0, vy = 0, angular_velocity = 0;
  };
  BodyState hull_state() const;
  struct WheelState {
    double gas = 0, brake = 0, steer = 0, phase = 0, omega = 0;
    double joint_angle = 0;  // steering angle relative to the hull, radians
    int tiles = 0;           // road tiles it touches
    double x = 0, y = 0;
  };
  WheelState wheel_state(int wheel) const;  // 0, 1 front (left, right), 2, 3 rear
  // Gymnasium's self.reward: the sum of the step rewards so far, including the tiles
  // touched during Reset's own step (credited to the first Step).
  double total_reward() const;
  double time() const;  // seconds simulated, 0.02 after Reset
  int64_t episode_steps() const;
  // The current observation as bytes: 96x96 CV_8UC3 RGB.
  const cv::Mat& state_frame() const;
  // The colours in use (RGB, 0..255, fractional under domain randomisation).
  struct Colors {
    double road[3], bg[3], grass[3];
  };
  Colors colors() const;

 private:
  struct Episode;  // everything a Reset replaces, in the .cc

  CarRacingOptions options_;
  std::unique_ptr<Episode> episode_;
};

}  // namespace asyncrl::env
