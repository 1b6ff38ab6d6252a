#include "asyncrl/env/registry.h"

#include <span>

#include "asyncrl/env/acrobot.h"
#include "asyncrl/env/car_racing.h"
#include "asyncrl/env/cartpole.h"
#include "asyncrl/env/lunar_lander.h"
#include "asyncrl/env/mountain_car.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/strings.h"

namespace asyncrl::env {

namespace {

struct Registration {
  const EnvSpec& (*spec)();
  std::unique_ptr<Env> (*make)();
};

template <typename E>
std::unique_ptr<Env> MakeEnv() {
  return std::make_unique<E>();
}

std::unique_ptr<Env> MakeLunarLanderContinuous() {
  return std::make_unique<LunarLander>(LunarLanderOptions{.continuous = true});
}

std::unique_ptr<Env> MakeCarRacingDiscrete() {
  return std::make_unique<CarRacing>(CarRacingOptions{.continuous = false});
}

// in the order RegisteredIds lists them
constexpr Registration kRegistry[] = {
    {&CartPole::Spec, &MakeEnv<CartPole>},
    {&Acrobot::Spec, &MakeEnv<Acrobot>},
    {&MountainCar::Spec, &MakeEnv<MountainCar>},
    {&LunarLander::Spec, &MakeEnv<LunarLander>},
    {&LunarLander::ContinuousSpec, &MakeLunarLanderContinuous},
    {&CarRacing::Spec, &MakeEnv<CarRacing>},
    {&CarRacing::DiscreteSpec, &MakeCarRacingDiscrete},
};

const Registration& Find(const std::string& id) {
  for (const Registration& r : kRegistry) {
    if (r.spec().id == id) return r;
  }
  const std::vector<std::string> ids = RegisteredIds();
  std::string message = "unknown env id '" + id + "'";
  const std::string nearest = NearestMatch(id, ids);
  if (!nearest.empty()) message += " (did you mean " + nearest + "?)";
  message += "; registered:";
  for (std::size_t i = 0; i < ids.size(); ++i) message += (i == 0 ? " " : ", ") + ids[i];
  throw InputError(message);
}

}  // namespace

std::vector<std::string> RegisteredIds() {
  std::vector<std::string> ids;
  for (const Registration& r : kRegistry) ids.push_back(r.spec().id);
  return ids;
}

EnvSpec SpecOf(const std::string& id) { return Find(id).spec(); }

std::unique_ptr<Env> MakeUnwrapped(const std::string& id) { return Find(id).make(); }

std::unique_ptr<Env> Make(const std::string& id, int max_episode_steps_override) {
  const Registration& r = Find(id);
  if (max_episode_steps_override < 0) {
    throw InputError(Format("max_episode_steps for ", id, " must be >= 0 (0: the default of ",
                            r.spec().max_episode_steps, "), got ", max_episode_steps_override));
  }
  const int steps = max_episode_steps_override > 0 ? max_episode_steps_override : r.spec().max_episode_steps;
  std::unique_ptr<Env> env = r.make();
  if (steps == 0) return env;
  return std::make_unique<TimeLimit>(std::move(env), steps);
}

}  // namespace asyncrl::env
