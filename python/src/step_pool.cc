#include "step_pool.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace asyncrl::python {
namespace {

// how long a thread spins before it blocks: ~10-50 us of pause instructions, longer than
// the Python side of one step of a vector env, far shorter than a scheduler tick
constexpr int kSpins = 2048;

inline void Relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

}  // namespace

StepPool::StepPool(int threads, std::function<void(int)> job) : job_(std::move(job)) {
  threads_.reserve(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Loop(); });
}

StepPool::~StepPool() {
  stop_.store(true, std::memory_order_seq_cst);
  generation_.fetch_add(1, std::memory_order_seq_cst);
  generation_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void StepPool::Start(int chunks) {
  chunks_.store(chunks, std::memory_order_relaxed);
  remaining_.store(chunks, std::memory_order_relaxed);
  next_.store(0, std::memory_order_release);  // a claim that reads 0 sees the two above
  generation_.fetch_add(1, std::memory_order_seq_cst);
  // Dekker with Loop: either a sleeper's increment is seen here, or it sees the new generation
  if (sleepers_.load(std::memory_order_seq_cst) > 0) generation_.notify_all();
}

bool StepPool::RunOne() {
  const int c = next_.fetch_add(1, std::memory_order_acq_rel);
  if (c >= chunks_.load(std::memory_order_relaxed)) return false;
  job_(c);
  if (remaining_.fetch_sub(1, std::memory_order_seq_cst) == 1 && waiter_.load(std::memory_order_seq_cst)) {
    remaining_.notify_all();
  }
  return true;
}

void StepPool::Finish(bool help) {
  if (help) {
    while (RunOne()) {
    }
  }
  for (int i = 0; i < kSpins; ++i) {
    if (remaining_.load(std::memory_order_acquire) == 0) return;
    Relax();
  }
  waiter_.store(true, std::memory_order_seq_cst);
  for (int r = remaining_.load(std::memory_order_seq_cst); r != 0; r = remaining_.load(std::memory_order_seq_cst)) {
    remaining_.wait(r, std::memory_order_seq_cst);
  }
  waiter_.store(false, std::memory_order_relaxed);
}

void StepPool::Loop() {
  uint64_t seen = 0;
  for (;;) {
    uint64_t g = generation_.load(std::memory_order_acquire);
    for (int i = 0; g == seen && i < kSpins; ++i) {
      Relax();
      g = generation_.load(std::memory_order_acquire);
    }
    if (g == seen) {
      sleepers_.fetch_add(1, std::memory_order_seq_cst);
      generation_.wait(seen, std::memory_order_seq_cst);
      sleepers_.fetch_sub(1, std::memory_order_relaxed);
      continue;
    }
    seen = g;
    if (stop_.load(std::memory_order_acquire)) return;
    while (RunOne()) {
    }
  }
}

}  // namespace asyncrl::python
