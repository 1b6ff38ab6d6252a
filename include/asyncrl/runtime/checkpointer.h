// When and what a session checkpoints: a consistent snapshot at an update boundary (the
// workers wait while the state is copied, then go on while the file is written), the
// keep-K rotation, and the free-space checks that skip a periodic checkpoint that cannot
// fit rather than fail the run.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/runtime/distributed.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/periodic_eval.h"
#include "asyncrl/runtime/run_logger.h"
#include "asyncrl/runtime/run_state.h"
#include "asyncrl/runtime/worker_link.h"

namespace asyncrl::runtime {

// What a session's checkpoints cost and did, for TrainResult / summary.json.
struct CheckpointTotals {
  std::string last;       // path of the newest written
  int written = 0;        // this session
  int skipped = 0;        // periodic ones skipped for lack of space
  double max_pause_ms = 0.0, max_pause_wait_ms = 0.0, max_pause_copy_ms = 0.0;
};

class Checkpointer {
 public:
  using Workers = std::vector<std::unique_ptr<algo::Worker>>;
  using Links = std::vector<std::unique_ptr<WorkerLink>>;

  Checkpointer(const RunPlan& plan, const std::string& run_dir, RunState& state, Workers& workers, Links& links,
               RunLogger& logger, PeriodicEval* evaluator);

  // a time or step trigger has come (checkpoint.every_seconds / every_steps)
  bool Due() const;
  // A periodic checkpoint: pauses the workers for the snapshot; skipped with a warning
  // when checkpoint.check_free_space finds too little room. Throws IoError when the write
  // fails (the previous checkpoint stays the newest).
  void Periodic();
  // The final state, workers already stopped; always attempted.
  void Final();
  // One line on stderr when the file system is already short at the start of a session.
  void CheckSpaceAtStart();

  const CheckpointTotals& totals() const { return totals_; }

  // Rank 0 of several (runtime/distributed.h): every checkpoint also holds the other ranks'
  // workers (sections worker/<rank * threads + i>, total_workers in all), gathered with their
  // last deltas applied while this rank's workers wait; a checkpoint that cannot gather
  // every rank is not written.
  void SetRemote(Comm* comm, int total_workers) {
    comm_ = comm;
    total_workers_ = total_workers;
  }

 private:
  // copies the state into c (workers paused or stopped)
  void Snapshot(bool paused, io::Checkpoint& c);
  void Write(io::Checkpoint& c);
  void ScheduleNext();
  // bytes the file of c will take: its raw size scaled by what the last write compressed to
  uint64_t Estimate(const io::Checkpoint& c) const;
  bool Fits(uint64_t need, int64_t steps);

  const RunPlan& plan_;
  const std::string run_dir_;
  const std::string dir_;  // run_dir_/checkpoints
  RunState& state_;
  Workers& workers_;
  Links& links_;
  RunLogger& logger_;
  PeriodicEval* evaluator_;
  // snapshot buffers for the parameters and RMSProp statistics, allocated and touched once,
  // so a snapshot copies into memory that is already mapped (no page faults while the
  // workers wait)
  std::vector<uint8_t> params_bytes_, rmsprop_bytes_, aux_bytes_;
  std::chrono::steady_clock::time_point last_;
  int64_t next_steps_ = 0;
  double last_file_ratio_ = 1.0;  // file bytes / raw bytes of the last write
  bool warned_short_ = false;
  std::chrono::steady_clock::time_point last_skip_warning_{};
  CheckpointTotals totals_;
  Comm* comm_ = nullptr;
  int total_workers_ = 0;
  size_t first_local_worker_ = 0;  // index of worker/0's section in the last snapshot
};

}  // namespace asyncrl::runtime
