// The worker threads of a session. Each thread first runs build(i), then waits at a gate
// until Start hands it the loop to run, or until the pool is destroyed before that (a bad
// checkpoint, an unwritable run directory). A build that throws is rethrown by the
// constructor once every thread is built.
//
// Destroying a started pool stops it: it calls the stop function given to Start (which
// must make every loop return: the session requests a stop and releases any pause) and
// joins the threads. Declared after everything the loops touch, the pool is therefore
// destroyed first, on every path out of a session, exceptions included.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "asyncrl/algo/worker.h"
#include "asyncrl/runtime/run_state.h"
#include "asyncrl/runtime/worker_link.h"

namespace asyncrl::runtime {

class WorkerPool {
 public:
  // pin: worker i runs on the i-th (mod count) core the process may use (runtime.pin)
  WorkerPool(int n, bool pin, const std::function<void(int)>& build);
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool();

  void Start(std::function<void(int)> loop, std::function<void()> stop);
  // Waits for every loop to return (they return by themselves on a stop condition).
  void Join();
  // Makes the loops return (the stop function) and waits for them.
  void StopAndJoin();

 private:
  void Spawn(int n, bool pin, const std::function<void(int)>& build, std::vector<std::exception_ptr>& errors,
             int& built);
  void Release();

  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool opened_ = false;  // guarded by mu_
  bool run_ = false;     // guarded by mu_
  std::function<void(int)> loop_;
  std::function<void()> stop_;  // set by Start, called by the main thread only
};

// The loop of worker thread i: iterations until the run stops, pausing at the main
// thread's request; an exception is recorded as the run's error and stops the run.
void RunWorkerLoop(RunState& state, WorkerLink& link, algo::Worker& worker, int i);

}  // namespace asyncrl::runtime
