#include "asyncrl/env/guard.h"

#include <cmath>

#include "asyncrl/util/error.h"

namespace asyncrl::env {

GuardedEnv::GuardedEnv(std::unique_ptr<Env> inner, int worker) : Wrapper(std::move(inner)), worker_(worker) {
  for (const Space* s : {&inner_->observation_space(), &inner_->action_space()}) {
    if (s->Size() <= 0) Fail(Format("its space ", s->ToString(), " is empty"));
    if (!s->discrete() &&
        (static_cast<int>(s->low.size()) != s->Size() || static_cast<int>(s->high.size()) != s->Size())) {
      Fail(Format("its space ", s->ToString(), " has ", s->low.size(), "/", s->high.size(), " bounds for ", s->Size(),
                  " elements"));
    }
  }
}

void GuardedEnv::Fail(const std::string& what) const {
  throw EnvFailure(Format("env ", inner_->spec().id, ", worker ", worker_, ", step ", steps_, ": ", what));
}

void GuardedEnv::CheckSize(std::span<const float> obs) const {
  if (static_cast<int>(obs.size()) != inner_->observation_space().Size()) {
    Fail(Format("an observation buffer of ", obs.size(), " floats for ", inner_->observation_space().ToString()));
  }
}

void GuardedEnv::CheckObservation(std::span<const float> obs, const char* after) const {
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(obs[i])) Fail(Format("observation element ", i, " is ", obs[i], " after ", after));
  }
}

void GuardedEnv::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  CheckSize(obs);
  try {
    inner_->Reset(seed, obs);
  } catch (const EnvFailure&) {
    throw;
  } catch (const std::exception& e) {
    Fail(std::string("Reset threw: ") + e.what());
  }
  CheckObservation(obs, "Reset");
}

StepResult GuardedEnv::Step(const Action& action, std::span<float> obs) {
  ++steps_;
  CheckSize(obs);
  StepResult r;
  try {
    r = inner_->Step(action, obs);
  } catch (const EnvFailure&) {
    throw;
  } catch (const InternalError&) {
    throw;  // Step after the end: a bug of the caller, not of the env
  } catch (const std::exception& e) {
    Fail(std::string("Step threw: ") + e.what());
  }
  CheckObservation(obs, "Step");
  if (!std::isfinite(r.reward)) Fail(Format("reward ", r.reward));
  return r;
}

}  // namespace asyncrl::env
