// `asyncrl scale`: a thread-count scaling study of one config (issue 9). Each thread count
// (and seed) trains in a fresh trainer for a fixed time, or to a target return; the
// study records throughput, time to target, staleness and where the time goes, and
// writes scale.csv, scale.md and (through scripts/plot_scale.py) scale.png.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "asyncrl/runtime/trainer.h"

namespace asyncrl::runtime {

struct ScaleOptions {
  std::string config_path;
  std::vector<std::string> overrides;  // --set key=value, applied to every run
  std::vector<int> threads = {1, 2, 4, 8, 16};
  double seconds = 20.0;               // per run (the cap with a target return)
  int seeds = 1;                       // seeds 0..seeds-1 per thread count
  std::optional<double> target_return; // also measure time to this mean100
  bool pin = false;                    // runtime.pin
  // The 1-thread figure is the mean of one run pinned to each core the process may use
  // (per seed), not one unpinned run: on a machine whose cores differ in speed (a shared
  // VM), an unpinned 1-thread run measures whichever core it landed on. Needs the thread
  // list to start with 1.
  bool per_core_baseline = false;
  std::string out_dir;                 // empty: out/scale/<config name>-<UTC time>
  std::string plot_script;             // empty: found beside the executable (../scripts)
};

// "1,2,4" -> {1, 2, 4}; InputError naming the bad entry (not a positive integer, > 1024).
std::vector<int> ParseThreadList(const std::string& text);

struct ScaleRun {
  int threads = 0;
  uint64_t seed = 0;
  int core = -1;  // the core a per-core baseline run was pinned to; -1: not pinned by the study
  std::string run_dir;
  TrainResult result;
};

struct ScaleResult {
  std::vector<ScaleRun> runs;
  std::string out_dir;
  bool plotted = false;      // scale.png written
  std::string plot_error;    // why not
};

// Validates everything first (config, thread list, output folder: missing or empty), so
// bad input creates nothing; then runs the study, printing a line per run to progress.
// Throws InputError for bad input. A run stopped by SIGINT/SIGTERM ends the study after
// writing the files for the runs done so far (stop_reason "signal" in the last run).
ScaleResult RunScale(const ScaleOptions& options, std::ostream& progress);

}  // namespace asyncrl::runtime
