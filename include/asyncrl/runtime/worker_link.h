// One worker thread's end of the runtime (algo::WorkerContext): its syncs and gradients
// reach the parameter server through it, its episodes the episode book, and it holds the
// loss, staleness and phase-time statistics of the current log interval.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/runtime/run_state.h"
#include "asyncrl/runtime/transfer.h"

namespace asyncrl::runtime {

// Staleness of an update: the global updates other workers applied between this worker's
// parameter sync and its own apply. Counted exactly up to kMaxStaleness - 1.
inline constexpr int kMaxStaleness = 1024;

// Loss and gradient statistics of one worker (or all), summed over a log interval.
struct IntervalStats {
  double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, grad_norm = 0.0;
  int64_t samples = 0, updates = 0;
  // phase timers: ticks of the timed iterations per phase, how many iterations there were
  // and how many were timed, and the ticks spent waiting at checkpoint pauses (all)
  algo::PhaseTimer::Counts phase_ticks{};
  int64_t iterations = 0, timed_iterations = 0;
  uint64_t wait_ticks = 0;
  // the phase ticks of the timed iterations during which the thread kept its core (thread
  // CPU time >= kRanThroughout of the iteration's wall time), and how many there were:
  // their shares are the shares of the thread's CPU time (issue 25), as a preempted
  // iteration's wait is no phase's work
  algo::PhaseTimer::Counts running_phase_ticks{};
  int64_t running_iterations = 0;
  std::array<int64_t, kMaxStaleness + 1> staleness{};  // histogram; the last bucket: >= kMaxStaleness
  // Co-running (issue 25): of the timed iterations that kept their core, those during which
  // another worker of this process also ran, on another core (its iteration count moved
  // while this one held its core), and the rest ("solo"): how many, their time-stamp ticks
  // (= CPU time, as they kept their core) and their env steps. Steps per CPU-second of the
  // co-running iterations is what a thread gets while another one works on the same
  // parameters at the same time: what an idle machine shows, measured also on a busy one,
  // where the run's threads seldom run at once and so lose less to each other.
  struct TimedKind {
    int64_t iterations = 0;
    uint64_t ticks = 0;
    int64_t steps = 0;
    void Count(uint64_t iteration_ticks, int64_t iteration_steps) {
      ++iterations;
      ticks += iteration_ticks;
      steps += iteration_steps;
    }
    void Add(const TimedKind& o) {
      iterations += o.iterations;
      ticks += o.ticks;
      steps += o.steps;
    }
    // env steps per CPU-second (NaN without an iteration)
    double StepsPerCpuSecond() const;
  };
  TimedKind corun, solo;

  void Add(const IntervalStats& o);
  // Share of the workers' time per phase (NaN without timed iterations): the timed
  // iterations' shares, scaled to all iterations, plus the pause waits.
  std::array<double, algo::kNumPhases> Shares() const;
  // Share of the workers' CPU time per phase, from the timed iterations that ran
  // throughout (NaN without one); pause waits use no CPU, so the wait share is ~0.
  std::array<double, algo::kNumPhases> CpuShares() const;
  // the co-running iterations' share of the timed ones that kept their core
  double CorunShare() const;
  double StalenessMean() const;
  // the smallest s with at least q of the updates at staleness <= s
  double StalenessQuantile(double q) const;
};

// alignas: each worker writes its link at every update; no two links share a cache line
class alignas(64) WorkerLink : public algo::WorkerContext {
 public:
  // frozen: parameter ranges whose gradient is zeroed before clipping (model.freeze)
  WorkerLink(RunState& state, int id, const io::Config& config, bool pause_within_iteration,
             std::span<const ParamRange> frozen = {});

  // One iteration of the worker loop; one in sample_every_ is timed by phase.
  void RunIteration(algo::Worker& worker);

  // Between iterations, at a requested pause: leaves the worker's state for the snapshot
  // (once per pause) and waits until the pause is released.
  void PauseBetweenIterations(const algo::Worker& worker);

  // The snapshot of this worker for the current pause, if it left one (taken: the link
  // forgets it); else empty and the caller serialises the stopped worker itself.
  bool TakeSnapshot(int64_t generation, std::vector<uint8_t>* out);
  // Hands a snapshot's buffer back once the checkpoint is written: the next snapshot is
  // serialised into memory already mapped, so checkpoints do not grow the process.
  void ReturnSnapshotBuffer(std::vector<uint8_t>&& buffer);

  IntervalStats TakeStats();

  // The worker thread's CPU clock: started by the thread as its loop begins, published at
  // each timed iteration and as the loop ends; read by any thread (atomics).
  void StartThreadClock();
  void PublishThreadClock();
  double thread_cpu_s() const { return 1e-9 * static_cast<double>(thread_cpu_ns_.load(std::memory_order_relaxed)); }
  double thread_wall_s() const { return 1e-9 * static_cast<double>(thread_wall_ns_.load(std::memory_order_relaxed)); }

  // algo::WorkerContext
  void SyncParams(float* dst) override;
  void SyncAux(float* dst) override;
  bool SubmitGradient(float* grad, int64_t env_steps, const algo::LossStats& stats) override;
  void EpisodeFinished(double episode_return, int64_t length) override;
  int64_t GlobalSteps() override { return state_.server.global_steps(); }
  void AddSteps(int64_t env_steps) override {
    iteration_steps_ += env_steps;
    state_.CheckStepLimit(state_.server.AddSteps(env_steps));
  }
  // A pause inside an iteration: the snapshot is the state at the iteration's start.
  void MayPause() override;

 private:
  bool Submit(float* grad, int64_t env_steps, const algo::LossStats& stats);
  // The one pause routine: keeps `state` as this pause's snapshot, then waits.
  void WaitAtPause(const std::vector<uint8_t>* state, const algo::Worker* worker);
  void AddWait(uint64_t ticks);

  RunState& state_;
  const std::span<const ParamRange> frozen_;
  const int id_;
  const float clip_norm_;
  const int max_nonfinite_;
  const bool pause_within_iteration_;
  const bool phase_timers_;
  int consecutive_nonfinite_ = 0;         // owned by the worker thread
  std::vector<uint8_t> iteration_start_;  // owned by the worker thread
  int64_t updates_at_sync_ = 0;           // owned by the worker thread
  int64_t untimed_ = 0;                   // owned by the worker thread
  int64_t sample_every_ = 1;              // owned by the worker thread: time one iteration in this many
  uint64_t last_timed_ticks_ = 0;         // owned by the worker thread: the last timed iteration's ticks
  int64_t timed_since_publish_ = 0;       // owned by the worker thread
  int64_t iteration_steps_ = 0;           // owned by the worker thread: env steps handed over since reset
  std::vector<uint64_t> beats_before_;    // owned by the worker thread: the others' counts at a timed start
  // the worker thread's CPU clock (issue 25)
  double thread_cpu0_ = 0.0;  // owned by the worker thread: its CPU clock at loop start
  std::chrono::steady_clock::time_point thread_wall0_{};  // owned by the worker thread
  std::atomic<int64_t> thread_cpu_ns_{0};   // atomic: the thread's CPU ns since loop start
  std::atomic<int64_t> thread_wall_ns_{0};  // atomic: the wall ns since loop start, same moment
  // Written by the worker before PauseHere locks the pause mutex, read by the main thread
  // after PauseAll: ordered by that mutex.
  std::vector<uint8_t> snapshot_;
  int64_t snapshot_generation_ = -1;
  // the buffer of the last checkpoint's snapshot, handed back by the main thread after the
  // write and reused by the worker at the next pause
  std::mutex spare_mu_;  // guards spare_
  std::vector<uint8_t> spare_;
  std::mutex mu_;  // guards stats_ (worker adds, main thread takes)
  IntervalStats stats_;
};

}  // namespace asyncrl::runtime
