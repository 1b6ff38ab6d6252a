// The table of registered envs behind Make, RegisteredIds and SpecOf (env.h).
//
// To add an env: give it a static Spec() and add one line to the table in
// src/env/registry.cc; the conformance suite (tests/env/conformance_test.cc) then runs
// against it automatically.
#pragma once

#include <memory>
#include <string>

#include "asyncrl/env/env.h"

namespace asyncrl::env {

// A registered env without the TimeLimit wrapper. Throws InputError for unknown ids.
std::unique_ptr<Env> MakeUnwrapped(const std::string& id);

}  // namespace asyncrl::env
