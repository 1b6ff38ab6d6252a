// C++ plugins: shared libraries that register envs at run time (`asyncrl train --plugin
// P.so`, the config key env.plugins; docs/ENVS.md, "Bring your own environment").
//
// A plugin is one source file that includes this header and ends with
//
//   ASYNCRL_PLUGIN(RegisterMyEnvs)   // void RegisterMyEnvs() calls env::Register
//
// which defines the two extern "C" symbols the loader looks for:
//   asyncrl_plugin_abi_v1()       the PluginAbi the plugin was compiled with
//   asyncrl_plugin_register_v1()  the entry point: calls RegisterMyEnvs
// The loader compares the ABI first and calls the entry point only when it matches, so a
// plugin built against another asyncrl version or C++ ABI is refused before any of its
// C++ runs. A plugin links no asyncrl library: the asyncrl executable exports its symbols
// (CMake target asyncrl::plugin, a MODULE library).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"
#include "asyncrl/version.h"

namespace asyncrl::env {

// Bumped when the layout below changes. The first two fields never move, so a loader can
// always read which version a plugin was built for.
inline constexpr uint32_t kPluginAbiLayout = 1;

struct PluginAbi {
  uint32_t layout = kPluginAbiLayout;
  char asyncrl_version[32] = {};  // ASYNCRL_VERSION_STRING, e.g. "0.1.0"
  char compiler[16] = {};         // "gcc" or "clang"
  int compiler_major = 0;
  int compiler_minor = 0;
  int cxx11_abi = -1;  // _GLIBCXX_USE_CXX11_ABI (libstdc++'s std::string ABI), -1: not libstdc++
  // the sizes of the types that cross the boundary
  uint32_t sizeof_string = 0;
  uint32_t sizeof_vector = 0;
  uint32_t sizeof_function = 0;
  uint32_t sizeof_env_spec = 0;
  uint32_t sizeof_space = 0;
};

namespace detail {
constexpr void CopyText(char* out, std::size_t size, const char* text) {
  std::size_t i = 0;
  for (; i + 1 < size && text[i] != '\0'; ++i) out[i] = text[i];
  out[i] = '\0';
}
}  // namespace detail

// The ABI of the code that includes this header, as compiled (inline: the plugin and the
// executable each evaluate it with their own compiler and flags).
inline PluginAbi CompiledAbi() {
  PluginAbi abi;
  detail::CopyText(abi.asyncrl_version, sizeof abi.asyncrl_version, ASYNCRL_VERSION_STRING);
#if defined(__clang__)
  detail::CopyText(abi.compiler, sizeof abi.compiler, "clang");
  abi.compiler_major = __clang_major__;
  abi.compiler_minor = __clang_minor__;
#elif defined(__GNUC__)
  detail::CopyText(abi.compiler, sizeof abi.compiler, "gcc");
  abi.compiler_major = __GNUC__;
  abi.compiler_minor = __GNUC_MINOR__;
#else
  detail::CopyText(abi.compiler, sizeof abi.compiler, "unknown");
#endif
#if defined(_GLIBCXX_USE_CXX11_ABI)
  abi.cxx11_abi = _GLIBCXX_USE_CXX11_ABI;
#endif
  abi.sizeof_string = sizeof(std::string);
  abi.sizeof_vector = sizeof(std::vector<float>);
  abi.sizeof_function = sizeof(std::function<std::unique_ptr<Env>()>);
  abi.sizeof_env_spec = sizeof(EnvSpec);
  abi.sizeof_space = sizeof(Space);
  return abi;
}

// "asyncrl 0.1.0 (gcc 12.2, libstdc++ cxx11 ABI 1)"
std::string DescribeAbi(const PluginAbi& abi);
// Empty when a plugin built with `plugin` may be loaded by a host built with `host`, else
// what differs. 0.x versions must agree in major and minor, later ones in major; the
// compiler family and major version, the std::string ABI and the type sizes must agree.
std::string AbiMismatch(const PluginAbi& plugin, const PluginAbi& host);

// Loads a plugin and runs its entry point, which registers its envs with the origin
// `path`. Idempotent: a path loaded before (the same file, however named) is skipped.
// Throws InputError, naming the path, when the file does not exist, is not a loadable
// shared library, lacks asyncrl_plugin_abi_v1 or asyncrl_plugin_register_v1, was built for
// another ABI (the message names both versions), or its entry point throws (an id that is
// registered already, for one); in that case none of its envs stays registered.
void LoadPlugin(const std::string& path);
// LoadPlugin for each path, in order.
void LoadPlugins(const std::vector<std::string>& paths);
// The plugins loaded so far (absolute paths), in load order.
std::vector<std::string> LoadedPlugins();

}  // namespace asyncrl::env

#define ASYNCRL_PLUGIN(register_function)                                                                      \
  extern "C" __attribute__((visibility("default"))) const ::asyncrl::env::PluginAbi* asyncrl_plugin_abi_v1() { \
    static const ::asyncrl::env::PluginAbi abi = ::asyncrl::env::CompiledAbi();                                \
    return &abi;                                                                                               \
  }                                                                                                            \
  extern "C" __attribute__((visibility("default"))) void asyncrl_plugin_register_v1() { register_function(); }
