// A plugin that registers an id that exists (CartPole-v1) after a new one.
#include <asyncrl/env/plugin.h>
#include <asyncrl/env/registry.h>

#include "chain_env.h"

namespace {
void RegisterTwin() {
  asyncrl::env::Register(test_plugins::ChainEnv::MakeSpec("mylab/Twin-v0"),
                         [] { return std::make_unique<test_plugins::ChainEnv>("mylab/Twin-v0"); });
  asyncrl::env::Register(test_plugins::ChainEnv::MakeSpec("CartPole-v1"),
                         [] { return std::make_unique<test_plugins::ChainEnv>("CartPole-v1"); });
}
}  // namespace

ASYNCRL_PLUGIN(RegisterTwin)
