// The registry table: Register, the lookups and Make (registry.h, env.h).
#include <algorithm>
#include <cmath>
#include <mutex>
#include <shared_mutex>
#include <span>

#include "asyncrl/env/registry.h"
#include "asyncrl/env/time_limit.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/strings.h"
#include "registry_internal.h"

namespace asyncrl::env {

namespace {

constexpr std::size_t kMaxIdLength = 128;

struct Table {
  std::shared_mutex mutex;            // guards entries
  std::vector<Registration> entries;  // in registration order
};

Table& TheTable() {
  static Table table;
  return table;
}

// the origin Register records on this thread (OriginScope sets it)
thread_local std::string tls_origin = "program";
// true on the thread running RegisterBuiltinEnvs, whose Register calls must not wait for
// the built-ins themselves
thread_local bool tls_in_builtins = false;

void EnsureBuiltins() {
  if (tls_in_builtins) return;
  static std::once_flag once;
  std::call_once(once, [] {
    tls_in_builtins = true;
    detail::OriginScope scope(kBuiltinOrigin);
    try {
      detail::RegisterBuiltinEnvs();
    } catch (...) {
      tls_in_builtins = false;
      throw;
    }
    tls_in_builtins = false;
  });
}

std::vector<std::string> IdsLocked(const Table& t) {
  std::vector<std::string> ids;
  ids.reserve(t.entries.size());
  for (const Registration& r : t.entries) ids.push_back(r.spec.id);
  return ids;
}

[[noreturn]] void Unknown(const std::string& id, const std::vector<std::string>& ids) {
  std::string message = "unknown env id '" + id + "'";
  const std::string nearest = NearestMatch(id, ids);
  if (!nearest.empty()) message += " (did you mean " + nearest + "?)";
  message += "; registered:";
  for (std::size_t i = 0; i < ids.size(); ++i) message += (i == 0 ? " " : ", ") + ids[i];
  throw InputError(message);
}

void CheckSpec(const EnvSpec& spec, const EnvFactory& make) {
  const std::string& id = spec.id;
  if (id.empty()) throw InputError("cannot register an env with an empty id");
  if (id.size() > kMaxIdLength) {
    throw InputError(Format("cannot register env id '", id, "': longer than ", kMaxIdLength, " characters"));
  }
  for (const char c : id) {
    if (static_cast<unsigned char>(c) <= ' ' || c == 0x7f) {
      throw InputError("cannot register env id '" + id + "': it holds a space or control character");
    }
  }
  const auto bad = [&](const std::string& what) { throw InputError("cannot register env id '" + id + "': " + what); };
  if (spec.max_episode_steps < 0) bad(Format("max_episode_steps must be >= 0, got ", spec.max_episode_steps));
  if (!(std::isfinite(spec.render_fps) && spec.render_fps > 0.0)) {
    bad(Format("render_fps must be finite and > 0, got ", spec.render_fps));
  }
  if (spec.render_height < 1 || spec.render_width < 1) {
    bad(Format("the render size must be positive, got ", spec.render_height, "x", spec.render_width));
  }
  if (spec.has_reward_threshold && !std::isfinite(spec.reward_threshold)) {
    bad(Format("reward_threshold must be finite, got ", spec.reward_threshold));
  }
  if (!make) bad("the factory is empty");
}

}  // namespace

namespace detail {

OriginScope::OriginScope(std::string origin) : previous_(std::move(tls_origin)) { tls_origin = std::move(origin); }
OriginScope::~OriginScope() { tls_origin = std::move(previous_); }

void UnregisterOrigin(const std::string& origin) {
  Table& t = TheTable();
  std::unique_lock lock(t.mutex);
  std::erase_if(t.entries, [&](const Registration& r) { return r.origin == origin; });
}

}  // namespace detail

void Register(EnvSpec spec, EnvFactory make) {
  EnsureBuiltins();
  CheckSpec(spec, make);
  Table& t = TheTable();
  std::unique_lock lock(t.mutex);
  for (const Registration& r : t.entries) {
    if (r.spec.id == spec.id) {
      throw InputError("env id '" + spec.id + "' is already registered (" + r.origin + ")");
    }
  }
  t.entries.push_back(Registration{.spec = std::move(spec), .make = std::move(make), .origin = tls_origin});
}

std::vector<Registration> Registrations() {
  EnsureBuiltins();
  Table& t = TheTable();
  std::shared_lock lock(t.mutex);
  return t.entries;
}

Registration RegistrationOf(const std::string& id) {
  EnsureBuiltins();
  Table& t = TheTable();
  std::shared_lock lock(t.mutex);
  for (const Registration& r : t.entries) {
    if (r.spec.id == id) return r;
  }
  Unknown(id, IdsLocked(t));
}

std::vector<std::string> RegisteredIds() {
  EnsureBuiltins();
  Table& t = TheTable();
  std::shared_lock lock(t.mutex);
  return IdsLocked(t);
}

EnvSpec SpecOf(const std::string& id) { return RegistrationOf(id).spec; }

std::unique_ptr<Env> MakeUnwrapped(const std::string& id) {
  const Registration r = RegistrationOf(id);
  std::unique_ptr<Env> env = r.make();
  if (env == nullptr) throw InputError("the factory of env id '" + id + "' returned no env");
  return env;
}

std::unique_ptr<Env> Make(const std::string& id, int max_episode_steps_override) {
  const EnvSpec spec = SpecOf(id);
  if (max_episode_steps_override < 0) {
    throw InputError(Format("max_episode_steps for ", id, " must be >= 0 (0: the default of ", spec.max_episode_steps,
                            "), got ", max_episode_steps_override));
  }
  const int steps = max_episode_steps_override > 0 ? max_episode_steps_override : spec.max_episode_steps;
  std::unique_ptr<Env> env = MakeUnwrapped(id);
  if (steps == 0) return env;
  return std::make_unique<TimeLimit>(std::move(env), steps);
}

}  // namespace asyncrl::env
