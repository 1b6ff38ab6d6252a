// One training session: a fresh run or the continuation of one, from the moment its plan
// is made to its summary.json. It owns, in this order, the workers, the shared run state,
// the workers' links, the evaluator, the logs, the checkpointer, the signal guard and,
// last, the worker pool: destroyed in the reverse order, the pool stops and joins its
// threads before anything they touch is freed, on every path out, exceptions included.
//
//   Session s(plan, options, resume, what, notes);  // builds the workers, restores, opens the logs
//   TrainResult r = s.Run();                         // trains to a stop condition
//
// Run() throws IoError when a file of the run cannot be written (disk full, file too large,
// I/O error): the workers are stopped and joined first, the newest complete checkpoint
// stays the one `latest` names, and summary.json is attempted with stop_reason "error".
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/runtime/checkpointer.h"
#include "asyncrl/runtime/distributed.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/periodic_eval.h"
#include "asyncrl/runtime/run_logger.h"
#include "asyncrl/runtime/run_state.h"
#include "asyncrl/runtime/signal_guard.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/runtime/worker_link.h"
#include "asyncrl/runtime/worker_pool.h"
#include "asyncrl/util/cpu_time.h"

namespace asyncrl::runtime {

class Session {
 public:
  // resume == nullptr: a fresh run (creates options.run_dir); else the checkpoint to
  // continue from (resume_what names it in messages). Throws InputError for a checkpoint
  // that does not fit the plan, before anything on disk is touched.
  Session(const RunPlan& plan, const TrainOptions& options, const io::Checkpoint* resume, std::string resume_what,
          std::vector<std::string> notes);
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  TrainResult Run();

 private:
  void RestoreWorkers();
  void RestoreState();
  void OpenEvaluator();
  void StartWorkers();
  void MainLoop();
  TrainResult Finish();
  // after an I/O failure: workers and evaluator stopped, summary.json attempted
  void Abort(const std::string& error);
  TrainResult Collect();
  // the CPU-time window of the workers' run, read once after they stop, into a result
  void ReadCpuWindow();
  void CollectCpu(TrainResult& r) const;
  // a multi-rank session (runtime/distributed.h): this rank's communication thread
  void OpenComm();
  bool follower() const { return world_.size > 1 && world_.rank != 0; }

  const RunPlan& plan_;
  const io::Config& config_;
  const TrainOptions options_;
  const io::Checkpoint* const resume_;
  const std::string resume_what_;
  std::vector<std::string> notes_;
  const std::filesystem::path dir_;
  const World world_;  // one rank: the single-process session, unchanged

  std::vector<std::unique_ptr<algo::Worker>> workers_;  // built by the pool's threads
  RunState state_;
  std::vector<std::unique_ptr<WorkerLink>> links_;
  int64_t metrics_rows_ = 0, episode_rows_ = 0;  // what the logs kept of an earlier session
  std::unique_ptr<PeriodicEval> evaluator_;
  std::unique_ptr<RunLogger> logger_;
  std::unique_ptr<Checkpointer> checkpointer_;
  std::unique_ptr<SignalGuard> signals_;
  CpuMeter cpu_meter_;    // restarted as the workers start (issue 25)
  CpuWindow cpu_window_;  // read once they have stopped
  bool cpu_read_ = false;
  std::unique_ptr<Comm> comm_;  // ranks > 1 only; joined before the pool is destroyed
  WorkerPool pool_;  // last: destroyed first
};

}  // namespace asyncrl::runtime
