// Evaluation during training (config section `eval`): a thread of its own that watches
// the global step count and, each time it passes another multiple of eval.every_steps,
// copies the global parameters into a model of its own and plays eval.episodes episodes
// on env instances of its own (runtime::Evaluator, the policy `asyncrl eval` uses by
// default: greedy, epsilon dqn.eval_epsilon for the DQN family), then appends a row to
// eval.csv.
//
//   reads    only the global step count, the run's wall clock and (lock-free, like a
//            worker's sync) the global parameters: it holds no lock a worker takes, draws
//            from no worker's RNG and writes nothing the workers read, so training is the
//            same with it on or off (1 thread, fixed seed: the same params_sha256).
//   due      row k evaluates the largest multiple of every_steps not above the step
//            count it saw (due_steps); multiples passed while an evaluation was running
//            are evaluated once, by the next row. global_steps is the count when the
//            parameters were copied, so due_steps <= global_steps < due_steps + every_steps.
//   timing   which parameters a row sees depends on thread timing: eval.csv is not
//            bit-reproducible even with 1 thread (training is).
//   resume   SaveState / the constructor's `resume` carry the rows written and the last
//            multiple evaluated through a checkpoint; the trainer cuts eval.csv back to
//            those rows, as it does metrics.csv.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/eval.h"

namespace asyncrl::runtime {

// What the evaluator reads from a run; each function is called from its thread.
struct EvalSource {
  std::function<int64_t()> global_steps;
  std::function<void(float*)> read_params;  // copies the global parameters (num_params floats)
  std::function<double()> wall_s;           // wall seconds of the run, earlier sessions included
};

// The evaluator's progress through a run, carried by checkpoints ("eval" section).
struct PeriodicEvalState {
  int64_t rows = 0;      // rows of eval.csv (header excluded)
  int64_t last_due = 0;  // the last multiple of every_steps evaluated; 0: none yet
};

class PeriodicEval {
 public:
  // eval.csv's columns, in order.
  static const std::vector<std::string>& CsvHeader();

  // Builds the env and model (config.eval.every_steps must be > 0) and opens csv_path:
  // created with its header, or appended to when resuming (the caller has cut it back to
  // resume.rows). on_error sees the message of an evaluation that threw; the thread
  // then ends.
  PeriodicEval(const io::Config& config, const std::string& csv_path, EvalSource source, bool append,
               PeriodicEvalState resume, std::function<void(const std::string&)> on_error);
  ~PeriodicEval();  // Stop(false) if still running
  PeriodicEval(const PeriodicEval&) = delete;
  PeriodicEval& operator=(const PeriodicEval&) = delete;

  void Start();
  // Ends the thread. finish: first evaluates a multiple the step count has passed that
  // no row has evaluated yet (the workers have stopped: the final parameters); else an
  // evaluation in progress is abandoned after its current episode and writes no row.
  void Stop(bool finish);

  PeriodicEvalState state() const;
  std::vector<uint8_t> SaveState() const;
  static PeriodicEvalState RestoreState(std::span<const uint8_t> bytes, const std::string& what);

  // The options of every evaluation: eval.episodes, eval.seed, greedy, EvalEpsilonFor.
  static EvalOptions OptionsFor(const io::Config& config);

 private:
  struct Cancelled {};
  void Loop();
  // one row: the parameters as they are now, seen at step count `steps`
  void Evaluate(int64_t steps);

  const int64_t every_;
  const EvalOptions options_;
  EvalSource source_;
  std::function<void(const std::string&)> on_error_;
  Evaluator evaluator_;        // owned by the evaluator thread once started
  std::vector<float> params_;  // owned by the evaluator thread once started
  io::CsvWriter csv_;          // owned by the evaluator thread once started
  std::thread thread_;

  mutable std::mutex mu_;         // guards state_, stop_, finish_
  std::condition_variable wake_;  // Stop() wakes the thread
  PeriodicEvalState state_;
  bool stop_ = false;
  bool finish_ = false;
  std::atomic<bool> abandon_{false};  // atomic: checked between episodes
};

}  // namespace asyncrl::runtime
