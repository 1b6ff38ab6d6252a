// `asyncrl scale`: a thread-count scaling study of one config (issue 9). Each thread count
// (and seed) trains in a fresh trainer for a fixed time, or to a target return; the
// study records throughput, time to target, staleness and where the time goes, and
// writes scale.csv, scale.md and (through scripts/plot_scale.py) scale.png.
#pragma once

#include <cmath>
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
  // Repeats and the host's ceiling (issue 25): `repeats` rounds, each running every thread
  // count (and seed) once, interleaved, so a passing load hits every count alike; the
  // figures are medians over rounds and seeds. With `ceiling`, each round first runs as many
  // independent 1-thread `asyncrl train` processes as there are usable cores, at once, and
  // every thread count of the round is also reported against their summed steps/s.
  int repeats = 1;
  bool ceiling = false;
  std::string asyncrl_exe;  // the binary the ceiling starts; empty: this process's
  // --quiet-machine: before each run, wait (up to quiet_wait_s) until other processes use
  // at most 10% of the usable cores; a run that was contended anyway (util/cpu_time.h) is
  // run again, at most `retries` times (its directory kept as <run_dir>-disturbed<k>)
  bool quiet_machine = false;
  double quiet_wait_s = 60.0;
  int retries = 2;
  // --ranks (issue 21): a study over MPI ranks instead of threads. Each count R runs
  // `mpirun -np R <mpirun_args> --bind-to none asyncrl train` as a child process (R = 1:
  // `asyncrl train` alone, no MPI) with threads.front() worker threads per rank, or
  // threads.front() / R of them with split_threads (the same workers in all, dealt over
  // R processes). The run's CPU figures are then measured by the study over the whole child
  // process tree (every rank, mpirun, start-up), not by rank 0.
  std::vector<int> ranks;
  bool split_threads = false;
  std::string mpirun = "mpirun";
  std::vector<std::string> mpirun_args;  // e.g. {"--mca", "btl", "tcp,self"}
  std::string out_dir;      // empty: out/scale/<config name>-<UTC time>
  std::string plot_script;  // empty: found beside the executable (../scripts)
};

// "1,2,4" -> {1, 2, 4}; InputError naming the bad entry (not a positive integer, > 1024)
// and the flag it came from (--threads, --ranks).
std::vector<int> ParseThreadList(const std::string& text, const std::string& flag = "--threads");

// The worker threads per rank of a --ranks study's run with R ranks: threads.front(), or
// threads.front() / R with split_threads.
int ThreadsPerRank(const ScaleOptions& options, int ranks);

struct ScaleRun {
  int threads = 0;
  uint64_t seed = 0;
  int core = -1;                     // the core a per-core baseline run was pinned to; -1: not pinned by the study
  int round = 0;                     // of --repeats
  int attempts = 1;                  // with --quiet-machine: 1 + the disturbed runs done again
  double quiet_wait_s = 0.0;         // with --quiet-machine: seconds waited for a quiet machine
  double ceiling_steps_per_s = NAN;  // with --ceiling: the summed rate of its round's ceiling
  double ceiling_steps_per_cpu_s = NAN;  // with --ceiling: its round's ceiling's steps per CPU-second
  int ranks = 1;                     // MPI ranks (--ranks); threads is then per rank
  std::string run_dir;
  TrainResult result;
};

// One round's ceiling: `processes` independent 1-thread runs at once.
struct ScaleCeiling {
  int round = 0;
  int processes = 0;
  double steps_per_s = NAN;      // summed over the processes
  double steps_per_cpu_s = NAN;  // their summed steps / their workers' summed CPU
  double cpu_of_usable = NAN;    // their CPU / (wall x processes)
  double other_load = NAN;       // others' share of the usable cores, theirs and this one's not counted
  bool contended = false;
  std::string dir;
  std::string error;  // a process that failed: what it said
};

struct ScaleResult {
  std::vector<ScaleRun> runs;
  std::vector<ScaleCeiling> ceilings;  // one per round with --ceiling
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
