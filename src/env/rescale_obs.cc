#include "asyncrl/env/rescale_obs.h"

#include <cmath>

#include "asyncrl/util/error.h"

namespace asyncrl::env {

RescaleObservation::RescaleObservation(std::unique_ptr<Env> inner) : Wrapper(std::move(inner)) {
  ASYNCRL_CHECK(inner_ != nullptr);
  const Space& in = inner_->observation_space();
  if (in.discrete()) {
    throw InputError(Format("env.rescale_obs: ", inner_->spec().id, " has a ", in.ToString(),
                            " observation; rescaling needs a Box"));
  }
  space_ = in;
  const size_t n = in.low.size();
  center_.assign(n, 0.0f);
  scale_.assign(n, 1.0f);
  for (size_t i = 0; i < n; ++i) {
    const double low = in.low[i], high = in.high[i];
    if (!std::isfinite(low) || !std::isfinite(high)) continue;
    // in double: float32 bounds such as +-3.4e38 would overflow high - low in float
    const double width = high - low;
    center_[i] = static_cast<float>(0.5 * low + 0.5 * high);
    scale_[i] = width > 0.0 ? static_cast<float>(2.0 / width) : 0.0f;
    space_.low[i] = width > 0.0 ? -1.0f : 0.0f;
    space_.high[i] = width > 0.0 ? 1.0f : 0.0f;
  }
}

void RescaleObservation::Apply(std::span<float> obs) const {
  ASYNCRL_CHECK(obs.size() == scale_.size());
  for (size_t i = 0; i < obs.size(); ++i) obs[i] = (obs[i] - center_[i]) * scale_[i];
}

void RescaleObservation::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  inner_->Reset(seed, obs);
  Apply(obs);
}

StepResult RescaleObservation::Step(const Action& action, std::span<float> obs) {
  const StepResult r = inner_->Step(action, obs);
  Apply(obs);
  return r;
}

}  // namespace asyncrl::env
