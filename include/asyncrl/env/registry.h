// The runtime registry of environments behind Make, RegisteredIds and SpecOf (env.h).
//
// Every env is one Register call: the built-ins (src/env/registry.cc), C++ plugins loaded
// with --plugin or env.plugins (plugin.h), and programs that link the library and register
// their own env before training. The conformance checks (check.h, `asyncrl check-env`)
// then run against it like against any built-in.
//
//   asyncrl::env::Register({.id = "mylab/Gridworld-v0", .max_episode_steps = 100},
//                          [] { return std::make_unique<Gridworld>(); });
//
// Thread safety: Register, the lookups and Make may be called from any thread at any time
// (a shared mutex guards the table); register before training starts, as an id registered
// during a run is not seen by workers that already built their envs.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

// Builds a fresh env of the registered id, without the TimeLimit wrapper (Make adds it).
// Called once per worker, evaluator and check, possibly from several threads at once.
// Its env's spec() must have the registered id and max_episode_steps.
using EnvFactory = std::function<std::unique_ptr<Env>()>;

// Where a registration came from (`asyncrl envs` shows it).
inline constexpr char kBuiltinOrigin[] = "built-in";

struct Registration {
  EnvSpec spec;
  EnvFactory make;
  std::string origin;  // kBuiltinOrigin, the plugin's path, or "program"
};

// Registers spec.id with its factory. Throws InputError, naming the id, when the id is
// already registered (saying by whom), is empty, longer than 128 characters or holds a
// space or control character; when max_episode_steps < 0, render_fps is not finite and
// > 0, the render size is not positive, or make is empty. The origin is the plugin being
// loaded when called from a plugin's entry point, else "program".
void Register(EnvSpec spec, EnvFactory make);

// Every registration, in registration order (the built-ins first).
std::vector<Registration> Registrations();
// One id's registration; InputError for an unknown id (naming the nearest registered ids).
Registration RegistrationOf(const std::string& id);

// A registered env without the TimeLimit wrapper. Throws InputError for unknown ids.
std::unique_ptr<Env> MakeUnwrapped(const std::string& id);

}  // namespace asyncrl::env
