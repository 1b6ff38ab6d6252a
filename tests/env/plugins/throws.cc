// A plugin whose entry point throws after registering one env: the loader reports it and
// nothing of the plugin stays registered.
#include <asyncrl/env/plugin.h>
#include <asyncrl/env/registry.h>

#include <stdexcept>

#include "chain_env.h"

namespace {
void RegisterThenThrow() {
  asyncrl::env::Register(test_plugins::ChainEnv::MakeSpec("mylab/Half-v0"),
                         [] { return std::make_unique<test_plugins::ChainEnv>("mylab/Half-v0"); });
  throw std::runtime_error("the license server is unreachable");
}
}  // namespace

ASYNCRL_PLUGIN(RegisterThenThrow)
