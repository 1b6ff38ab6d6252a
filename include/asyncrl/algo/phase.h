// Where a worker's time goes (issue 9): a cheap per-phase timer the worker marks as it
// moves from one phase of an iteration to the next.
//
// Enter(p) charges the ticks since the previous Enter to the phase that was current and
// makes p current: one time-stamp-counter read (~12 ns here). The runtime times one
// iteration in N, N set so that timed iterations come about a millisecond apart, at most 64
// (kSampleGapTicks, kMaxSampleEvery in trainer.cc), and leaves the timer off for the others, where Enter is a single predictable branch; the shares of the timed
// iterations estimate the shares of all of them (measured overhead in docs/BENCHMARKS.md). Time a thread spends preempted
// (16 threads on 2 cores) is charged to the phase it was preempted in: the shares are of
// wall time, which is what a user waits for.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace asyncrl::algo {

enum class Phase : int {
  kEnv = 0,   // env step and reset (pixel rendering and preprocessing included)
  kForward,   // acting: forward passes for action selection, and batched forwards
  kBackward,  // loss, its gradient and the backward pass
  kApply,     // clipping and the shared-RMSProp apply (also average/target updates)
  kSync,      // copying the global (and auxiliary) parameters into the local model
  kReplay,    // storing into and sampling from replay
  kWait,      // waiting at a checkpoint pause
  kOther,     // everything else (bookkeeping)
};
inline constexpr int kNumPhases = 8;

inline const char* PhaseName(Phase p) {
  static constexpr const char* kNames[kNumPhases] = {"env",  "forward", "backward", "apply",
                                                     "sync", "replay",  "wait",     "other"};
  return kNames[static_cast<int>(p)];
}

// Ticks of a monotonic counter: the TSC on x86 (constant rate), steady_clock elsewhere.
inline uint64_t Ticks() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

class PhaseTimer {
 public:
  using Counts = std::array<uint64_t, kNumPhases>;

  bool on() const { return on_; }
  // Starts timing in phase p.
  void Start(Phase p) {
    on_ = true;
    current_ = static_cast<int>(p);
    last_ = Ticks();
  }
  void Enter(Phase p) {
    if (!on_) return;
    const uint64_t now = Ticks();
    ticks_[current_] += now - last_;
    last_ = now;
    current_ = static_cast<int>(p);
  }
  // Charges the time since the last Enter and stops timing.
  void Stop() {
    if (!on_) return;
    ticks_[current_] += Ticks() - last_;
    on_ = false;
  }
  // The ticks per phase since the last Take, and zero.
  Counts Take() {
    const Counts t = ticks_;
    ticks_ = {};
    return t;
  }

 private:
  bool on_ = false;
  int current_ = static_cast<int>(Phase::kOther);
  uint64_t last_ = 0;
  Counts ticks_{};
};

}  // namespace asyncrl::algo
