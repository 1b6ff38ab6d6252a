#include "asyncrl/runtime/worker_pool.h"

#include <pthread.h>
#include <sched.h>

#include "asyncrl/util/affinity.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

void PinToCore(int i) {
  const std::vector<int> cores = ThreadCores();
  if (cores.empty()) return;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cores[static_cast<size_t>(i) % cores.size()], &one);
  pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
}

}  // namespace

WorkerPool::WorkerPool(int n, bool pin, const std::function<void(int)>& build) {
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  int built = 0;
  threads_.reserve(static_cast<size_t>(n));
  try {
    Spawn(n, pin, build, errors, built);
  } catch (...) {
    Release();  // the system refused a thread: let the ones started go
    throw;
  }
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return built == n; });
  }
  for (auto& e : errors) {
    if (e) {
      Release();
      std::rethrow_exception(e);
    }
  }
}

WorkerPool::~WorkerPool() {
  if (stop_) stop_();
  Release();  // opens the gate for threads never started, joins all
}

void WorkerPool::Start(std::function<void(int)> loop, std::function<void()> stop) {
  std::lock_guard<std::mutex> lock(mu_);
  loop_ = std::move(loop);
  stop_ = std::move(stop);
  run_ = true;
  opened_ = true;
  cv_.notify_all();
}

void WorkerPool::Join() {
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
}

void WorkerPool::StopAndJoin() {
  if (stop_) stop_();
  Join();
}

void WorkerPool::Spawn(int n, bool pin, const std::function<void(int)>& build,
                       std::vector<std::exception_ptr>& errors, int& built) {
  for (int i = 0; i < n; ++i) {
    threads_.emplace_back([this, i, pin, &build, &errors, &built] {
      if (pin) PinToCore(i);
      try {
        build(i);
      } catch (...) {
        errors[static_cast<size_t>(i)] = std::current_exception();
      }
      std::function<void(int)>* run = nullptr;
      {
        std::unique_lock<std::mutex> lock(mu_);
        ++built;
        cv_.notify_all();
        cv_.wait(lock, [this] { return opened_; });
        run = run_ ? &loop_ : nullptr;
      }
      if (run != nullptr) (*run)(i);
    });
  }
}

void WorkerPool::Release() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    opened_ = true;
    cv_.notify_all();
  }
  Join();
}

void RunWorkerLoop(RunState& state, WorkerLink& link, algo::Worker& worker, int i) {
  link.StartThreadClock();
  try {
    while (!state.control.stopping()) {
      if (state.control.pause_requested()) {
        link.PauseBetweenIterations(worker);
        continue;
      }
      link.RunIteration(worker);
    }
  } catch (const std::exception& e) {
    state.control.RecordError(Format("worker ", i, ": ", e.what()));
    state.control.RequestStop(StopReason::kError);
  }
  link.PublishThreadClock();
  state.control.WorkerExited();
}

}  // namespace asyncrl::runtime
