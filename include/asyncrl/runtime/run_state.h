// The state one training session shares between its worker threads and its main thread:
// the parameter server, the stop and pause protocol, and the book of finished episodes.
// Every field says which of the three kinds it is (STYLE habit 7): atomic, guarded by a
// named mutex, or racy by design (the parameter server's apply, inside optim).
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/optim/param_server.h"

namespace asyncrl::runtime {

enum class StopReason : int { kNone = 0, kMaxSteps, kMaxSeconds, kTarget, kSignal, kNonFinite, kError, kCallback };
// the name summary.json and TrainResult use: max_steps, max_seconds, target_return, ...
const char* StopName(StopReason r);

// Why and whether the run stops, and the pause that gives a checkpoint a consistent
// snapshot: the main thread asks every worker to wait at an update boundary (PauseAll),
// copies the state, and lets them go (ReleaseAll).
class RunControl {
 public:
  explicit RunControl(int workers) : active_(workers) {}

  // first reason wins
  void RequestStop(StopReason r);
  bool stopping() const { return stop_.load(std::memory_order_relaxed) != 0; }
  StopReason reason() const { return static_cast<StopReason>(stop_.load(std::memory_order_relaxed)); }

  // the first error message of the run (a worker's exception, the evaluator's failure)
  void RecordError(const std::string& message);
  std::string error();

  bool pause_requested() const { return pause_requested_.load(std::memory_order_acquire); }
  // which pause is being requested (a worker snapshots itself once per generation)
  int64_t pause_generation() const { return pause_generation_.load(std::memory_order_acquire); }
  // worker side: wait here until the main thread releases the pause
  void PauseHere();
  // worker side: this worker's loop has ended (PauseAll no longer waits for it)
  void WorkerExited();
  // main side: returns once every running worker waits in PauseHere (or has exited)
  void PauseAll();
  void ReleaseAll();

 private:
  // alignas: the flags every worker reads at every iteration keep a cache line apart
  // from what workers write at every episode's end
  alignas(64) std::atomic<int> stop_{0};      // atomic: a StopReason
  std::atomic<bool> pause_requested_{false};  // atomic; written under pause_mu_
  std::atomic<int64_t> pause_generation_{0};  // atomic
  std::mutex pause_mu_;                       // guards paused_, active_
  std::condition_variable pause_worker_cv_;   // workers wait for the release
  std::condition_variable pause_main_cv_;     // the main thread waits for the workers
  int paused_ = 0;
  int active_;

  std::mutex error_mu_;  // guards error_
  std::string error_;
};

struct EpisodeRow {
  double wall_s;
  int64_t global_steps;
  int worker;
  double ret;
  int64_t length;
  int rank = 0;  // the MPI rank whose worker it was (runtime/distributed.h)
};

// Finished episodes: the exact running mean of the last 100 returns, when the target was
// first reached, and the rows not yet drained into the logs.
class EpisodeBook {
 public:
  // target: runtime.target_return (NaN: none); on reaching it, on_solved is called once
  // more per episode while solved (the trainer stops there when stop_on_target)
  EpisodeBook(double target, bool stop_on_target, RunControl& control)
      : target_(target), stop_on_target_(stop_on_target), control_(control) {}

  // rank: the MPI rank of the worker (0 in a single-process run)
  void Finished(int worker, double ret, int64_t length, int64_t steps, double wall_s, int rank = 0);

  struct Snapshot {
    int64_t episodes = 0;
    double mean100 = NAN, best100 = NAN;
    bool solved = false;
    double solved_at_s = 0.0;
    int64_t solved_at_steps = 0;
  };
  // The figures now; with drain, also hands over the pending rows (swapped, not copied:
  // workers wait on this lock for O(1), and both vectors keep their capacity).
  Snapshot Take(std::vector<EpisodeRow>* drain);
  bool solved();

  // the book for a checkpoint ("episodes" section, which also carries the run's count
  // of non-finite updates); pending rows must have been drained
  std::vector<uint8_t> Save(int64_t nonfinite_updates);
  // returns the non-finite count saved with it
  int64_t Restore(std::span<const uint8_t> bytes, const std::string& what);

 private:
  const double target_;
  const bool stop_on_target_;
  RunControl& control_;

  alignas(64) std::mutex mu_;  // guards the fields below
  std::vector<EpisodeRow> pending_;
  std::deque<double> last100_;
  double sum100_ = 0.0;
  double best100_ = -INFINITY;
  int64_t episodes_ = 0;
  bool solved_ = false;
  double solved_at_s_ = 0.0;
  int64_t solved_at_steps_ = 0;
};

// Everything of a session that more than one thread touches.
class RunState {
 public:
  using Clock = std::chrono::steady_clock;
  // wall_offset: wall seconds of the earlier sessions of the run
  RunState(const io::Config& config, size_t num_params, double wall_offset);

  // Each worker's iteration count, one cache line each (issue 25): a worker whose timed
  // iteration kept its core and saw another worker's count move meanwhile ran beside that
  // worker, on another core (worker_link.h, "co-running")
  struct alignas(64) Beat {
    std::atomic<uint64_t> iterations{0};
  };
  const int num_beats;
  const std::unique_ptr<Beat[]> beats;

  optim::ParamServer server;         // racy by design inside, atomic counters
  const optim::LrSchedule schedule;  // immutable
  RunControl control;
  EpisodeBook episodes;
  std::atomic<int64_t> nonfinite_updates{0};  // atomic

  // wall seconds of the whole run, earlier sessions included
  double Elapsed() const { return wall_offset_ + std::chrono::duration<double>(Clock::now() - start_).count(); }
  double wall_offset() const { return wall_offset_; }
  // the session's clock starts here (once the workers are built, before they start)
  void StartClock() { start_ = Clock::now(); }
  void CheckStepLimit(int64_t global_steps) {
    if (max_steps_ > 0 && global_steps >= max_steps_) control.RequestStop(StopReason::kMaxSteps);
  }
  void EpisodeFinished(int worker, double ret, int64_t length) {
    episodes.Finished(worker, ret, length, server.global_steps(), Elapsed());
  }

 private:
  Clock::time_point start_;  // written by the main thread before the workers start
  const double wall_offset_;
  const int64_t max_steps_;
};

}  // namespace asyncrl::runtime
