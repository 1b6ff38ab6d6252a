// Running the project's Python helpers (scripts/plot_run.py, scripts/plot_scale.py): where
// a script is, which interpreter runs it, and what it said.
#pragma once

#include <string>
#include <vector>

namespace asyncrl::runtime {

// The path of scripts/<name>: in $ASYNCRL_SCRIPTS_DIR when it holds it (the installed Python
// package sets it to its own copy), else beside the executable (<exe>/../scripts, an installed
// <exe>/../share/asyncrl), else relative to the working directory ("scripts/<name>").
std::string FindScript(const std::string& name);

// The interpreter: $ASYNCRL_PYTHON when set, else Debian's /usr/bin/python3 (which has
// python3-matplotlib) when it exists, else whatever python3 PATH names. scripts/plot_run.py
// started by hand with a python3 that lacks matplotlib runs itself again with /usr/bin/python3.
std::string PythonInterpreter();

struct ScriptResult {
  bool ok = false;     // ran and exited 0
  int exit_code = -1;  // -1: did not run or was killed
  std::string output;  // stdout and stderr together (the last 64-128 KiB), trailing newlines removed
};

// Runs `python script args...` through /bin/sh, every argument quoted; never throws.
ScriptResult RunPythonScript(const std::string& script, const std::vector<std::string>& args);

}  // namespace asyncrl::runtime
