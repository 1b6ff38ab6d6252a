// The plugin: `asyncrl train CONFIG --plugin libpendulum.so` (or env.plugins) registers
// Pendulum-v1 through this one entry point.
#include <asyncrl/env/plugin.h>

#include "pendulum.h"

ASYNCRL_PLUGIN(custom_env::RegisterPendulum)
