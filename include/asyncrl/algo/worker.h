// What an algorithm is to the runtime: a per-thread Worker that turns experience into
// gradients, and the WorkerContext through which it talks to the shared state. The
// runtime owns the threads, the parameter server and the bookkeeping; an algorithm never
// touches threads or atomics (DESIGN.md: "algo never touches threads").
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/algo/phase.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::algo {

// Losses of one gradient, summed over its samples; the runtime averages them per log
// interval for metrics.csv.
struct LossStats {
  double policy_loss = 0.0;
  double value_loss = 0.0;
  double entropy = 0.0;  // mean policy entropy over the samples
  int samples = 0;
};

// Implemented by the runtime, one per worker thread.
class WorkerContext {
 public:
  virtual ~WorkerContext() = default;
  // Copies the global parameters into dst (the worker's local model).
  virtual void SyncParams(float* dst) = 0;
  // Hands one gradient to the server: clipped by global norm, checked for non-finite
  // values (then skipped and counted), applied with the learning rate of the current
  // global step; env_steps is added to the global step counter T. Returns false if skipped.
  virtual bool SubmitGradient(float* grad, int64_t env_steps, const LossStats& stats) = 0;
  // A finished episode's undiscounted return and length.
  virtual void EpisodeFinished(double episode_return, int64_t length) = 0;
  // Copies the shared auxiliary network (ACER's average policy network, the DQN target
  // network; runtime::AuxFor decides which) into dst. Only for algorithms that have one.
  virtual void SyncAux(float* dst) = 0;
  // The global env-step counter T (exploration schedules read it).
  virtual int64_t GlobalSteps() = 0;
  // A place inside an iteration where the runtime may pause this worker for a checkpoint
  // (between env steps, before submitting). The runtime then saves the state the worker had
  // when the iteration began (it serialised it then), so a resumed run redoes the whole
  // iteration. A worker may call it only where nothing of the iteration has reached
  // the shared state yet: no gradient submitted, no EpisodeFinished reported (report
  // episodes at the end of the iteration). With one thread a resumed run stays exact.
  virtual void MayPause() {}

  // Adds env steps taken without a gradient to T (a replay that is still filling up, as
  // DQN's replay start). The runtime implements it; the default, for contexts of tests
  // that never see such steps, throws InternalError.
  virtual void AddSteps(int64_t env_steps) {
    throw InternalError(Format("this WorkerContext does not count ", env_steps, " steps without a gradient"));
  }

  // Marks phase changes (PhaseTimer::Enter); the runtime turns timing on for a sample of
  // iterations. SyncParams, SyncAux and SubmitGradient mark their own phases.
  PhaseTimer& timer() { return timer_; }

 private:
  PhaseTimer timer_;
};

class Worker {
 public:
  virtual ~Worker() = default;
  // One unit of work: collect experience, compute and submit one or more gradients.
  virtual void RunIteration(WorkerContext& ctx) = 0;
  virtual size_t num_params() const = 0;
  // The worker's local network (parameters are synced into it, gradients read from it).
  virtual nn::Model& model() = 0;

  // Everything the worker carries from one iteration to the next (RNG, env state, the
  // running episode, recurrent state), for checkpoints. Called between iterations only
  // (by the worker's own thread, or by the main thread while the worker is stopped).
  // RestoreState throws InputError when the bytes do not fit this worker.
  virtual void SaveState(ByteWriter& w) const = 0;
  virtual void RestoreState(ByteReader& r) = 0;
};

}  // namespace asyncrl::algo
