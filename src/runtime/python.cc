#include "asyncrl/runtime/python.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxOutput = 64 * 1024;  // the last bytes of a script's output kept

// single-quoted for /bin/sh
std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string FindScript(const std::string& name) {
  std::error_code ec;
  // an embedding that ships the scripts elsewhere (the Python package: asyncrl/scripts/)
  if (const char* dir = std::getenv("ASYNCRL_SCRIPTS_DIR"); dir != nullptr && *dir != '\0') {
    const fs::path p = fs::path(dir) / name;
    if (fs::exists(p, ec)) return p.string();
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& p :
         {exe.parent_path() / ".." / "scripts" / name, exe.parent_path() / ".." / "share" / "asyncrl" / name}) {
      if (fs::exists(p, ec)) return fs::weakly_canonical(p, ec).string();
    }
  }
  return "scripts/" + name;
}

std::string PythonInterpreter() {
  if (const char* env = std::getenv("ASYNCRL_PYTHON"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  return fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
}

ScriptResult RunPythonScript(const std::string& script, const std::vector<std::string>& args) {
  std::string cmd = ShellQuote(PythonInterpreter());
  cmd += ' ';
  cmd += ShellQuote(script);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += ShellQuote(a);
  }
  cmd += " 2>&1";
  ScriptResult r;
  std::fflush(stdout);
  std::fflush(stderr);
  if (FILE* pipe = popen(cmd.c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, pipe) != nullptr) {
      r.output += buf;
      // the end is what callers show (the error line): a chatty script cannot grow this
      if (r.output.size() > 2 * kMaxOutput) r.output.erase(0, r.output.size() - kMaxOutput);
    }
    const int status = pclose(pipe);
    if (status != -1 && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    r.ok = r.exit_code == 0;
  } else {
    r.output = "cannot start /bin/sh";
  }
  while (!r.output.empty() && r.output.back() == '\n') r.output.pop_back();
  return r;
}

}  // namespace asyncrl::runtime
