// The threads of a vector env (vector.cc): a fixed set of persistent threads (possibly none)
// that run job(chunk) for every chunk of a Start, claimed one at a time from a shared
// counter, so a thread that finishes early takes the next chunk. The thread calling Finish
// claims the chunks no pool thread has started yet, then waits for the rest: with N pool
// threads, at most N + 1 threads step at once.
//
// Between jobs a pool thread spins for a few microseconds (a Python loop that steps
// continuously finds it awake) and then sleeps on a futex (std::atomic::wait), so an idle
// vector env costs no CPU. Nothing allocates in Start or Finish.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

namespace asyncrl::python {

class StepPool {
 public:
  // threads >= 0 pool threads running job(chunk); job must not throw.
  StepPool(int threads, std::function<void(int)> job);
  StepPool(const StepPool&) = delete;
  StepPool& operator=(const StepPool&) = delete;
  ~StepPool();  // joins the threads (no job may be running)

  // Hands chunks 0 .. chunks - 1 to the pool and returns at once. Not while one is running.
  void Start(int chunks);
  // Runs the unclaimed chunks on this thread, then waits until every chunk of the last Start
  // has run. With help = false it only waits.
  void Finish(bool help = true);

  int threads() const { return static_cast<int>(threads_.size()); }

 private:
  void Loop();
  bool RunOne();  // claims and runs one chunk; false when none is left

  std::function<void(int)> job_;
  alignas(64) std::atomic<uint64_t> generation_{0};  // +1 per Start (and at shutdown)
  alignas(64) std::atomic<int> next_{0};             // the next chunk to claim
  std::atomic<int> chunks_{0};
  alignas(64) std::atomic<int> remaining_{0};  // chunks of this Start not yet finished
  std::atomic<int> sleepers_{0};               // pool threads blocked in generation_.wait
  std::atomic<bool> waiter_{false};            // Finish blocked in remaining_.wait
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

}  // namespace asyncrl::python
