// A plugin that declares another asyncrl version: the loader must refuse it, naming both
// versions, before calling its entry point (which would abort the test if it ran).
#include <asyncrl/env/plugin.h>

#include <cstdlib>

extern "C" __attribute__((visibility("default"))) const asyncrl::env::PluginAbi* asyncrl_plugin_abi_v1() {
  static const asyncrl::env::PluginAbi abi = [] {
    asyncrl::env::PluginAbi a = asyncrl::env::CompiledAbi();
    asyncrl::env::detail::CopyText(a.asyncrl_version, sizeof a.asyncrl_version, "0.0.1");
    return a;
  }();
  return &abi;
}

extern "C" __attribute__((visibility("default"))) void asyncrl_plugin_register_v1() { std::abort(); }
