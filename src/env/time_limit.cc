#include "asyncrl/env/time_limit.h"

#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "common.h"

namespace asyncrl::env {

TimeLimit::TimeLimit(std::unique_ptr<Env> inner, int max_episode_steps) : Wrapper(std::move(inner)) {
  ASYNCRL_CHECK(inner_ != nullptr);
  if (max_episode_steps < 1) {
    throw InputError(Format("max_episode_steps of ", inner_->spec().id, " must be >= 1, got ", max_episode_steps));
  }
  spec_ = inner_->spec();
  spec_.max_episode_steps = max_episode_steps;
  state_name_ = "TimeLimit(" + spec_.id + ")";
}

void TimeLimit::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  inner_->Reset(seed, obs);
  elapsed_ = 0;
  needs_reset_ = false;
}

StepResult TimeLimit::Step(const Action& action, std::span<float> obs) {
  if (needs_reset_) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  StepResult r = inner_->Step(action, obs);
  ++elapsed_;
  if (elapsed_ >= spec_.max_episode_steps) r.truncated = true;
  needs_reset_ = r.done();
  return r;
}

std::vector<uint8_t> TimeLimit::SaveState() const {
  StateWriter w(state_name_, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteI32(spec_.max_episode_steps);
  p.WriteI32(elapsed_);
  p.WriteBool(needs_reset_);
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void TimeLimit::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, state_name_, kStateVersion);
  const int max_steps = r.ReadI32();
  if (max_steps != spec_.max_episode_steps) {
    r.Fail(Format("the state has a time limit of ", max_steps, " steps, this env ", spec_.max_episode_steps));
  }
  const int elapsed = r.ReadI32();
  if (elapsed < 0 || elapsed > max_steps) r.Fail(Format("elapsed steps ", elapsed, " outside [0, ", max_steps, "]"));
  const bool needs_reset = r.ReadBool();
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);  // checks its own bytes and changes nothing when it throws
  elapsed_ = elapsed;
  needs_reset_ = needs_reset;
}

}  // namespace asyncrl::env
