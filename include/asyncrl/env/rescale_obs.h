// RescaleObservation (env.rescale_obs): maps each element of a Box observation whose declared
// bounds are both finite affinely onto [-1, 1],
//
//   x' = 2 (x - low) / (high - low) - 1,
//
// and passes elements with an infinite bound unchanged (an element with low == high maps to 0).
// Gymnasium's RescaleObservation does the same for a whole Box; here only the elements that
// have finite bounds are touched, so LunarLander's unbounded-in-practice velocities keep their
// own units. What it is for: MountainCar's velocity lives in [-0.07, 0.07] and its position in
// [-1.2, 0.6], so an MLP fed the raw state barely sees the velocity that the swing-up policy
// depends on. The map is fixed (no running statistics): nothing to checkpoint, and the same
// in training, evaluation and every worker. A value outside the declared bounds (LunarLander's
// nominal bounds) maps outside [-1, 1], linearly.
#pragma once

#include <memory>
#include <vector>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

class RescaleObservation final : public Wrapper {
 public:
  // inner must have a Box observation space (InputError otherwise, naming the env).
  explicit RescaleObservation(std::unique_ptr<Env> inner);

  // The inner space with every finite-bounded element's bounds set to [-1, 1].
  const Space& observation_space() const override { return space_; }
  void Reset(std::optional<uint64_t> seed, std::span<float> obs) override;
  StepResult Step(const Action& action, std::span<float> obs) override;
  // Stateless: the inner env's state, as it is (a checkpoint of a run without the wrapper
  // restores into one with it, and back).

  // x' = (x - center) * scale per element, center = (low + high) / 2 and scale = 2 / (high - low)
  // (center 0 and scale 1 for unbounded ones): the middle of the bounds maps to exactly 0.
  const std::vector<float>& center() const { return center_; }
  const std::vector<float>& scale() const { return scale_; }

 private:
  void Apply(std::span<float> obs) const;

  Space space_;
  std::vector<float> center_;
  std::vector<float> scale_;
};

}  // namespace asyncrl::env
