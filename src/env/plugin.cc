#include "asyncrl/env/plugin.h"

#include <dlfcn.h>

#include <cstring>
#include <filesystem>
#include <mutex>

#include "asyncrl/util/error.h"
#include "registry_internal.h"

namespace asyncrl::env {

namespace {

constexpr char kAbiSymbol[] = "asyncrl_plugin_abi_v1";
constexpr char kEntrySymbol[] = "asyncrl_plugin_register_v1";

// plugins are loaded one at a time and never unloaded (their factories stay registered)
std::mutex& LoadMutex() {
  static std::mutex mutex;
  return mutex;
}
std::vector<std::string>& Loaded() {  // guarded by LoadMutex
  static std::vector<std::string> loaded;
  return loaded;
}

// the text of a fixed-size field, up to its first NUL
std::string Text(const char* field, std::size_t size) { return std::string(field, strnlen(field, size)); }

// "0.1.0" -> {0, 1}; {-1, -1} when it does not start with two numbers
std::pair<int, int> MajorMinor(const std::string& version) {
  int major = -1, minor = -1;
  if (std::sscanf(version.c_str(), "%d.%d", &major, &minor) != 2) return {-1, -1};
  return {major, minor};
}

}  // namespace

std::string DescribeAbi(const PluginAbi& abi) {
  std::string out = "asyncrl " + Text(abi.asyncrl_version, sizeof abi.asyncrl_version);
  if (abi.layout != kPluginAbiLayout) return out + Format(" (plugin ABI layout ", abi.layout, ")");
  out += Format(" (", Text(abi.compiler, sizeof abi.compiler), " ", abi.compiler_major, ".", abi.compiler_minor);
  out += abi.cxx11_abi < 0 ? std::string(", not libstdc++") : Format(", libstdc++ cxx11 ABI ", abi.cxx11_abi);
  return out + ")";
}

std::string AbiMismatch(const PluginAbi& plugin, const PluginAbi& host) {
  if (plugin.layout != host.layout) return Format("plugin ABI layout ", plugin.layout, " vs ", host.layout);
  const std::string pv = Text(plugin.asyncrl_version, sizeof plugin.asyncrl_version);
  const std::string hv = Text(host.asyncrl_version, sizeof host.asyncrl_version);
  const auto [pmajor, pminor] = MajorMinor(pv);
  const auto [hmajor, hminor] = MajorMinor(hv);
  if (pmajor < 0 || pmajor != hmajor || (hmajor == 0 && pminor != hminor)) {
    return hmajor == 0 ? "0.x versions must agree in major and minor" : "the major versions differ";
  }
  const std::string pc = Text(plugin.compiler, sizeof plugin.compiler);
  const std::string hc = Text(host.compiler, sizeof host.compiler);
  if (pc != hc || plugin.compiler_major != host.compiler_major) {
    return Format("compiler ", pc, " ", plugin.compiler_major, " vs ", hc, " ", host.compiler_major);
  }
  if (plugin.cxx11_abi != host.cxx11_abi) {
    return Format("_GLIBCXX_USE_CXX11_ABI ", plugin.cxx11_abi, " vs ", host.cxx11_abi);
  }
  const auto size = [](const char* what, uint32_t p, uint32_t h) {
    return p == h ? std::string() : Format("sizeof(", what, ") ", p, " vs ", h);
  };
  for (const std::string& s : {size("std::string", plugin.sizeof_string, host.sizeof_string),
                               size("std::vector", plugin.sizeof_vector, host.sizeof_vector),
                               size("std::function", plugin.sizeof_function, host.sizeof_function),
                               size("EnvSpec", plugin.sizeof_env_spec, host.sizeof_env_spec),
                               size("Space", plugin.sizeof_space, host.sizeof_space)}) {
    if (!s.empty()) return s;
  }
  return "";
}

void LoadPlugin(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string name = "plugin '" + path + "'";
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(name + ": no such file");
  if (!fs::is_regular_file(path, ec)) throw InputError(name + ": not a regular file");
  const std::string canonical = fs::canonical(path, ec).string();
  if (ec) throw InputError(name + ": " + ec.message());

  std::lock_guard lock(LoadMutex());
  for (const std::string& p : Loaded()) {
    if (p == canonical) return;
  }
  // RTLD_LOCAL: two plugins may each have their own helpers of the same name
  void* handle = dlopen(canonical.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    throw InputError(name + " is not a loadable shared library: " + (why ? why : "dlopen failed"));
  }
  using AbiFn = const PluginAbi* (*)();
  using EntryFn = void (*)();
  const auto abi_fn = reinterpret_cast<AbiFn>(dlsym(handle, kAbiSymbol));
  const auto entry = reinterpret_cast<EntryFn>(dlsym(handle, kEntrySymbol));
  if (abi_fn == nullptr || entry == nullptr) {
    dlclose(handle);
    throw InputError(name + " lacks the entry point " + (abi_fn == nullptr ? kAbiSymbol : kEntrySymbol) +
                     " (end the plugin's source with ASYNCRL_PLUGIN(YourRegisterFunction); see docs/ENVS.md)");
  }
  const PluginAbi* abi = abi_fn();
  const PluginAbi host = CompiledAbi();
  if (abi == nullptr) {
    dlclose(handle);
    throw InputError(name + ": " + kAbiSymbol + " returned no ABI");
  }
  if (const std::string why = AbiMismatch(*abi, host); !why.empty()) {
    const std::string built = DescribeAbi(*abi);
    dlclose(handle);
    throw InputError(name + " was built for " + built + ", this is " + DescribeAbi(host) + ": " + why +
                     "; rebuild it against this asyncrl");
  }
  try {
    const detail::OriginScope scope(canonical);
    entry();
  } catch (const std::exception& e) {
    // nothing of a failed plugin stays: its factories would outlive its code
    detail::UnregisterOrigin(canonical);
    throw InputError(name + " failed while registering: " + e.what());
  } catch (...) {
    detail::UnregisterOrigin(canonical);
    throw InputError(name + " failed while registering: an exception that is not a std::exception");
  }
  // the handle stays open for the life of the process: registered factories point into it
  Loaded().push_back(canonical);
}

void LoadPlugins(const std::vector<std::string>& paths) {
  for (const std::string& p : paths) LoadPlugin(p);
}

std::vector<std::string> LoadedPlugins() {
  std::lock_guard lock(LoadMutex());
  return Loaded();
}

}  // namespace asyncrl::env
