// The ALE adapter's functions in a build without the ALE (include/asyncrl/env/ale.h): they
// register nothing, and asking for an ALE id or a ROM says how to get an ALE build.
#include <string>

#include "asyncrl/env/ale.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env {

namespace {

[[noreturn]] void NoAle(const std::string& what) {
  throw InputError(what +
                   ": this asyncrl was built without the Arcade Learning Environment (configure with "
                   "CMAKE_PREFIX_PATH naming an ALE install, e.g. the one scripts/build_ale.sh makes)");
}

}  // namespace

bool AleAvailable() { return false; }

std::string AleRomGame(const std::string& path) { NoAle("ROM " + path); }

void RegisterAleRomsDir() {}

void ConfigureAle(const AleOptions& options, const std::string& env_id) {
  if (!options.rom_path.empty()) NoAle("env.rom_path " + options.rom_path);
  if (env_id.starts_with("ALE/")) NoAle("env.id " + env_id);
}

std::optional<int> AleLivesOf(const Env&) { return std::nullopt; }
const AleEnv* FindAleEnv(const Env&) { return nullptr; }

}  // namespace asyncrl::env
