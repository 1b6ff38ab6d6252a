// A well-behaved plugin with a namespaced id (mylab/Chain-v0) and one whose reset is not
// deterministic (mylab/BrokenReset-v0), which check-env must fail naming the step.
#include <asyncrl/env/plugin.h>
#include <asyncrl/env/registry.h>

#include "chain_env.h"

namespace {
void RegisterChains() {
  asyncrl::env::Register(test_plugins::ChainEnv::MakeSpec("mylab/Chain-v0"),
                         [] { return std::make_unique<test_plugins::ChainEnv>("mylab/Chain-v0"); });
  asyncrl::env::Register(test_plugins::ChainEnv::MakeSpec("mylab/BrokenReset-v0"),
                         [] { return std::make_unique<test_plugins::ChainEnv>("mylab/BrokenReset-v0", true); });
}
}  // namespace

ASYNCRL_PLUGIN(RegisterChains)
