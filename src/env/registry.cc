// The built-in environments: each one registration through the public Register (registry.h),
// exactly as a plugin registers its own. Their order is the order `asyncrl envs` and
// RegisteredIds list them in.
#include "asyncrl/env/registry.h"

#include "asyncrl/env/acrobot.h"
#include "asyncrl/env/ale.h"
#include "asyncrl/env/car_racing.h"
#include "asyncrl/env/cartpole.h"
#include "asyncrl/env/lunar_lander.h"
#include "asyncrl/env/minatar/minatar_env.h"
#include "asyncrl/env/mountain_car.h"
#include "registry_internal.h"

namespace asyncrl::env::detail {

void RegisterBuiltinEnvs() {
  Register(CartPole::Spec(), [] { return std::make_unique<CartPole>(); });
  Register(Acrobot::Spec(), [] { return std::make_unique<Acrobot>(); });
  Register(MountainCar::Spec(), [] { return std::make_unique<MountainCar>(); });
  Register(LunarLander::Spec(), [] { return std::make_unique<LunarLander>(); });
  Register(LunarLander::ContinuousSpec(),
           [] { return std::make_unique<LunarLander>(LunarLanderOptions{.continuous = true}); });
  Register(CarRacing::Spec(), [] { return std::make_unique<CarRacing>(); });
  Register(CarRacing::DiscreteSpec(),
           [] { return std::make_unique<CarRacing>(CarRacingOptions{.continuous = false}); });
  minatar::RegisterMinAtarEnvs();
  // Atari games: the supported ROMs in $ALE_ROMS_DIR (none without the ALE)
  RegisterAleRomsDir();
}

}  // namespace asyncrl::env::detail
