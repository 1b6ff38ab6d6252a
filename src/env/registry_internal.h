// What the plugin loader needs of the registry beyond the public API (not installed).
#pragma once

#include <string>

namespace asyncrl::env::detail {

// While alive, Register on this thread records `origin` (a plugin path) as the origin.
class OriginScope {
 public:
  explicit OriginScope(std::string origin);
  ~OriginScope();
  OriginScope(const OriginScope&) = delete;
  OriginScope& operator=(const OriginScope&) = delete;

 private:
  std::string previous_;
};

// Removes every registration of `origin` (a plugin whose entry point threw: nothing of it
// stays registered).
void UnregisterOrigin(const std::string& origin);

}  // namespace asyncrl::env::detail

namespace asyncrl::env::detail {

// The built-in envs, each one Register call (src/env/registry.cc); run once, before the
// first lookup or registration, with the origin kBuiltinOrigin.
void RegisterBuiltinEnvs();

}  // namespace asyncrl::env::detail
