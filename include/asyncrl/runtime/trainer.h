// The Trainer: N worker threads, one parameter server, stop conditions, logging.
//
//   main thread: validates, creates the run directory, starts the workers, then every
//                log interval writes metrics.csv / episodes.csv and the status line, and
//                watches the stop conditions (max_seconds, signals).
//   worker k:    loop { Worker::RunIteration } until the stop flag; it stops itself on
//                max_steps and target_return.
//
// The session's parts (src/runtime/): session.cc (the sequence), run_state.h (what threads
// share, each field by kind, STYLE habit 7), worker_link.h, worker_pool.h, run_logger.h,
// checkpointer.h, signal_guard.h, summary.h; factory.h builds the RunPlan they start from.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"

namespace asyncrl::runtime {

struct TrainOptions {
  std::string run_dir;      // created by Run(); must not exist or be empty
  std::string config_path;  // for messages only
  enum class Console { kAuto, kLive, kPlain, kQuiet } console = Console::kAuto;
  bool handle_signals = true;  // SIGINT/SIGTERM stop the run gracefully
  // Hooks for a caller that drives the run from outside (the Python module, issue 19).
  // Both are called on the session's main thread only, never on a worker thread, so a
  // worker never waits for them. on_metrics_row: each metrics.csv row just written, with
  // the file's column names; stop_requested: polled every main-loop pass (10 ms), true
  // stops the run at an update boundary like max_seconds (stop_reason "callback").
  std::function<void(const std::vector<std::string>& columns, const std::vector<std::string>& row)> on_metrics_row;
  std::function<bool()> stop_requested;
};

// What summary.json records about a session of several MPI ranks (runtime/distributed.h);
// ranks == 1: a single-process run, none of it is written.
struct DistributedFigures {
  int ranks = 1;
  int threads_per_rank = 0;
  std::vector<double> rank_steps_per_s;     // each rank's own env steps per second
  std::vector<double> rank_bytes_per_s;     // bytes of each follower's exchanges, both directions
  std::vector<double> rank_comm_cpu_share;  // CPU seconds of each rank's communication thread / wall seconds
  std::vector<double> rank_exchange_ms;     // mean round trip of a follower's exchange
  // global updates applied by others between a follower's pull of the parameters and the
  // application of its delta (one sample per exchange)
  double cross_rank_staleness_mean = 0.0, cross_rank_staleness_p95 = 0.0, cross_rank_staleness_max = 0.0;
  int64_t exchanges = 0;
  int64_t bytes_exchanged = 0;  // all followers, both directions
  double exchange_every_ms = 0.0;
};

struct TrainResult {
  bool solved = false;
  double solved_at_s = 0.0;
  int64_t solved_at_steps = 0;
  double final_mean_return_100 = 0.0;
  double best_mean_return_100 = 0.0;
  int64_t global_steps = 0;
  int64_t updates = 0;
  int64_t episodes = 0;
  int64_t nonfinite_updates = 0;
  double wall_s = 0.0;
  double steps_per_s = 0.0;
  int threads = 0;
  std::string stop_reason;  // max_steps | max_seconds | target_return | signal | nonfinite | error | callback
  std::string params_sha256;
  std::string error;        // for stop_reason nonfinite / error
  std::string last_checkpoint;   // path of the checkpoint written at the end
  int checkpoints_written = 0;   // this session
  int checkpoints_skipped = 0;   // periodic ones skipped for lack of space (checkpoint.check_free_space)
  int64_t episode_rows = 0;      // rows of episodes.csv (all sessions; a sample with episode_log auto)
  double max_pause_ms = 0.0;       // longest worker pause for a checkpoint snapshot:
  double max_pause_wait_ms = 0.0;  //   waiting for every worker to reach an update boundary
  double max_pause_copy_ms = 0.0;  //   copying the state while they wait
  std::vector<std::string> notes;  // what a resume changed (threads, fallbacks)
  // this session's runtime figures (issue 9): updates/s, staleness (updates by others
  // between a worker's sync and its apply), share of the workers' time per phase in
  // algo::Phase order (NaN with runtime.phase_timers off)
  double updates_per_s = 0.0;
  double staleness_mean = 0.0;
  double staleness_p95 = 0.0;
  std::vector<double> phase_shares;
  // the process's peak resident set size in MiB (getrusage), read as the run ends and
  // before the report is drawn; in a process that ran several trainers, the peak of all
  double peak_rss_mb = 0.0;
  // CPU-time accounting of this session (issue 25), over the window from the workers'
  // start to their end (util/cpu_time.h): the process's CPU seconds (user + system, all
  // threads) against wall x min(threads, usable cores), the other processes' share of the
  // usable cores, the worker threads' own CPU clocks, and env steps per worker CPU second
  double cpu_wall_s = 0.0;  // the window
  double process_cpu_s = 0.0;
  int usable_cores = 0;
  double cpu_of_usable = NAN;    // process_cpu_s / (cpu_wall_s x min(threads, usable_cores))
  double other_load = NAN;       // NaN without /proc/stat
  double worker_cpu_s = 0.0;     // summed over the worker threads
  double worker_wall_s = 0.0;    // summed over the worker threads
  double worker_cpu_min = NAN;   // the smallest thread CPU / thread wall of a worker
  double steps_per_cpu_s = NAN;  // this session's env steps / worker_cpu_s
  // the workers' timed iterations that kept their core, split by whether another worker ran
  // on another core at the same time (worker_link.h, "co-running"): env steps per CPU-second
  // of each kind (NaN without one), how many co-running ones there were and their share
  double corun_steps_per_cpu_s = NAN;
  double solo_steps_per_cpu_s = NAN;
  int64_t corun_iterations = 0;
  double corun_share = NAN;
  bool contended = false;        // other_load > 10% or cpu_of_usable < 90% (CpuWindow::Contended)
  // share of the workers' CPU time per phase (algo::Phase order), from the timed iterations
  // that kept their core; NaN with runtime.phase_timers off
  std::vector<double> phase_cpu_shares;
  DistributedFigures distributed;  // ranks > 1 only
};

// `asyncrl resume`: the run-length keys that may change, everything else comes from
// the checkpoint.
struct ResumeOptions {
  std::string run_dir;
  std::optional<int64_t> max_steps;
  std::optional<double> max_seconds;
  std::optional<double> target_return;
  std::optional<int> threads;
  TrainOptions::Console console = TrainOptions::Console::kAuto;
  bool handle_signals = true;
  // as TrainOptions'
  decltype(TrainOptions::on_metrics_row) on_metrics_row;
  decltype(TrainOptions::stop_requested) stop_requested;
};

// Everything that can be checked without starting: the env id, the model against the
// env's spaces, the learning-rate horizon. Throws InputError. Run() calls it first, so a
// bad input leaves no run directory behind.
void CheckRunnable(const io::Config& config);

// The config with every derived value filled in (target_return from the env's reward
// threshold, lr_anneal_steps from max_steps): what config.yaml records.
io::Config Resolve(const io::Config& config);

// Trains to a stop condition. Throws InputError for bad input (before creating anything).
TrainResult Train(const io::Config& config, const TrainOptions& options);

// Continues a run from its newest valid checkpoint: counters, schedule, RNG and env
// states continue; metrics.csv and episodes.csv are cut back to the checkpoint and
// appended to. Throws InputError for a missing/empty run directory, no valid checkpoint,
// or a config.yaml that differs from the checkpoint in other than run-length keys.
TrainResult Resume(const ResumeOptions& options);

// Keys that may differ between a run's saved config and the config it resumes with.
bool IsRunLengthKey(const std::string& key);

// Exit code of a finished run: 0, 130 for a signal, 1 for nonfinite/error.
int ExitCode(const TrainResult& result);

}  // namespace asyncrl::runtime
