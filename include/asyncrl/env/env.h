// The environment interface: Gymnasium semantics in C++.
//
// An environment is a spec (id, spaces, limits) plus Reset/Step writing observations
// into a buffer the caller owns. Each env owns its RNG; given the seed of the first
// Reset and the sequence of actions it is deterministic. Step returns reward,
// terminated (a terminal state of the MDP: do not bootstrap) and truncated (the episode
// was cut, e.g. by a time limit: bootstrap from V(s')) separately.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace asyncrl::env {

struct Space {
  enum class Kind { kDiscrete, kBox };
  Kind kind = Kind::kDiscrete;
  int n = 0;                // Discrete(n)
  std::vector<int> shape;   // Box: e.g. {4} or {4, 84, 84}
  std::vector<float> low;   // Box: per element (size = product of shape)
  std::vector<float> high;  // Box: per element; +-inf allowed

  static Space Discrete(int n);
  static Space Box(std::vector<int> shape, std::vector<float> low, std::vector<float> high);
  // Number of floats of an element: 1 for Discrete, product of shape for Box.
  int Size() const;
  bool discrete() const { return kind == Kind::kDiscrete; }
  std::string ToString() const;  // "Discrete(2)", "Box(4)", "Box(4x84x84)"
  // Whether x is an element: Discrete, one integral float in [0, n); Box, Size() floats
  // each within [low, high] (NaN never is).
  bool Contains(std::span<const float> x) const;
};

// An action: an index for Discrete spaces, a vector for Box spaces.
struct Action {
  int index = 0;
  std::span<const float> values;
};

struct StepResult {
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  bool done() const { return terminated || truncated; }
};

// What is known of an env without building it: its id, limits and the facts wrappers and
// tools need (registered with it, see registry.h). Fields are appended, never reordered:
// the built-ins and plugins set them by designated initialisers.
struct EnvSpec {
  std::string id;             // e.g. "CartPole-v1"; plugins may namespace it: "mylab/Gridworld-v0"
  int max_episode_steps = 0;  // 0 = no time limit
  double reward_threshold = 0.0;
  bool has_reward_threshold = false;
  // Real-time frames per second of Render (Gymnasium's metadata["render_fps"]): the default
  // rate of `asyncrl eval --video`.
  double render_fps = 30.0;
  // The action that does nothing, used by NoopReset (env.noop_max) and eval --noop-max;
  // has_noop false: the env has none and those options leave it alone. Discrete: the
  // index; Box: the values (action_space().Size() floats).
  bool has_noop = false;
  int noop_index = 0;
  std::vector<float> noop_values = {};
  // The size of Render() (rows x cols of a CV_8UC3 image), checked by asyncrl check-env.
  int render_height = 400;
  int render_width = 600;
  // Observation elements whose declared bounds are nominal ones the dynamics may leave
  // (LunarLander's unwrapped angle): check-env checks them only for being finite.
  std::vector<int> nominal_bound_elements = {};
  // The first observation of an episode depends on the seed little or not at all (MinAtar:
  // most games start in one fixed state): check-env's seeded_reset then asks that another
  // seed, or an unseeded Reset, changes the random-play trajectory instead.
  bool deterministic_reset = false;
  // The first observation after Reset is the same whatever the seed (an Atari cartridge's
  // power-on state: the ALE's games start deterministically, and randomness comes from
  // sticky actions and no-op starts around them): check-env's seeded_reset then checks only
  // that a seed reproduces it, not that other seeds and unseeded resets differ.
  bool seed_independent_start = false;
};

class Env {
 public:
  virtual ~Env() = default;

  virtual const EnvSpec& spec() const = 0;
  virtual const Space& observation_space() const = 0;
  virtual const Space& action_space() const = 0;

  // Starts a new episode and writes the first observation (observation_space().Size()
  // floats). With a seed the env's RNG is reseeded first; without one it continues.
  virtual void Reset(std::optional<uint64_t> seed, std::span<float> obs) = 0;

  // Advances one step and writes the next observation. Calling Step after the episode
  // ended without a Reset is an error (InternalError).
  virtual StepResult Step(const Action& action, std::span<float> obs) = 0;

  // An RGB image (CV_8UC3) of the current state.
  virtual cv::Mat Render() const = 0;
  // Render() into `out`, reusing its buffer when it already has the size and type. The
  // default copies Render(); an env that can draw in place overrides it, and a wrapper
  // forwards it, so that rendering every step does not allocate.
  virtual void RenderInto(cv::Mat& out) const { Render().copyTo(out); }
  // The RGB image (CV_8UC3) a pixel agent observes, into `out` like RenderInto. By default
  // the render itself; an env with a state view of its own (CarRacing's 96x96 car-centred
  // frame, Gymnasium's "state_pixels") returns that, so the pixel wrappers preprocess it
  // and videos keep the full-size render. Wrappers forward it.
  virtual void RenderObservationInto(cv::Mat& out) const { RenderInto(out); }

  // The full internal state (physics, RNG, step counters) as bytes; RestoreState of
  // those bytes on an env of the same id continues identically. RestoreState throws
  // InputError on bytes of the wrong size or another env.
  virtual std::vector<uint8_t> SaveState() const = 0;
  virtual void RestoreState(std::span<const uint8_t> bytes) = 0;
};

// The base of the wrappers (TimeLimit, the pixel stages, ...): owns the inner env and
// forwards every call to it, so that a wrapper overrides only what it changes. inner_ is
// set by the constructor and never null afterwards (the wrappers check).
class Wrapper : public Env {
 public:
  explicit Wrapper(std::unique_ptr<Env> inner) : inner_(std::move(inner)) {}

  const EnvSpec& spec() const override { return inner_->spec(); }
  const Space& observation_space() const override { return inner_->observation_space(); }
  const Space& action_space() const override { return inner_->action_space(); }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override { inner_->Reset(seed, obs); }
  StepResult Step(const Action& action, std::span<float> obs) override { return inner_->Step(action, obs); }
  cv::Mat Render() const override { return inner_->Render(); }
  void RenderInto(cv::Mat& out) const override { inner_->RenderInto(out); }
  void RenderObservationInto(cv::Mat& out) const override { inner_->RenderObservationInto(out); }
  std::vector<uint8_t> SaveState() const override { return inner_->SaveState(); }
  void RestoreState(std::span<const uint8_t> bytes) override { inner_->RestoreState(bytes); }

  Env& inner() { return *inner_; }
  const Env& inner() const { return *inner_; }

 protected:
  std::unique_ptr<Env> inner_;
};

// Makes a registered env, wrapped in a TimeLimit of max_episode_steps (spec default when
// max_episode_steps_override is 0). Throws InputError for an unknown id, naming the
// nearest registered one.
std::unique_ptr<Env> Make(const std::string& id, int max_episode_steps_override = 0);
std::vector<std::string> RegisteredIds();
// The spec of a registered id without building it; throws InputError for unknown ids.
EnvSpec SpecOf(const std::string& id);

}  // namespace asyncrl::env
