// The parameter server: one global flat parameter vector and one RMSProp square-average
// buffer shared by every worker (Mnih et al. 2016, Supp. §7: "RMSProp with shared
// statistics"), updated without locks (Hogwild).
//
//   g     <- a * g + (1 - a) * d^2
//   theta <- theta - lr * d / sqrt(g + eps)
//
// Shared fields, by kind (STYLE habit 7):
//   params_, square_avg_, aux_  racy by design: read and written by all workers at once, element
//                         by element, no lock. The races are confined to the two kernels in
//                         param_server.cc (ApplyRacy[NoPrefetch], CopyRacy, AverageRacy), which are the only code that
//                         touches these buffers while workers run; they are excluded from
//                         ThreadSanitizer there and nowhere else.
//   counters_             atomic (relaxed: counters, not synchronisation).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace asyncrl::optim {

// Which element-wise kernel Apply uses. kVectorised is the hot path (see
// docs/BENCHMARKS.md, `asyncrl bench apply`); kAtomicRef makes every access a relaxed
// std::atomic_ref<float> operation, which is defined behaviour but not vectorisable.
enum class ApplyKernel { kVectorised, kAtomicRef };
const char* KernelName(ApplyKernel kernel);

// A second parameter vector the server keeps beside the global one, updated by each worker
// right after its own update:
//   kAverage        aux <- alpha * aux + (1 - alpha) * theta, after every update (ACER's
//                   average policy network; a DQN soft target with alpha = 1 - tau)
//   kPeriodicCopy   aux <- theta whenever T passes a multiple of period (the DQN target
//                   network, "updated every N steps"), whichever call advanced T past it:
//                   an applied update (UpdateAux) or steps without one (AddSteps: a
//                   replay warm-up, a skipped non-finite update)
// Racy by design like the parameters: the copy or average runs while others apply.
struct AuxOptions {
  enum class Kind { kNone, kAverage, kPeriodicCopy };
  Kind kind = Kind::kNone;
  double alpha = 0.99;  // kAverage
  int64_t period = 0;   // kPeriodicCopy, env steps (> 0)
  std::string name;     // the checkpoint section ("average", "target")
  bool enabled() const { return kind != Kind::kNone; }
};

struct RmsPropOptions {
  float decay = 0.99f;  // a
  float eps = 0.1f;
};

class ParamServer {
 public:
  ParamServer(size_t num_params, RmsPropOptions options, ApplyKernel kernel = ApplyKernel::kVectorised);
  ~ParamServer();
  ParamServer(const ParamServer&) = delete;
  ParamServer& operator=(const ParamServer&) = delete;

  size_t size() const { return size_; }
  const RmsPropOptions& options() const { return options_; }
  ApplyKernel kernel() const { return kernel_; }

  // Sets the parameters (before workers start), zeroes the square averages and sets the
  // auxiliary vector, if any, to the parameters.
  void Initialise(const float* params);

  // Adds the auxiliary vector (before workers start; Initialise or aux() sets its values).
  void EnableAux(const AuxOptions& options);
  const AuxOptions& aux_options() const { return aux_options_; }
  bool has_aux() const { return aux_ != nullptr; }
  // Copies the auxiliary vector into dst (size() floats); lock-free like Sync.
  void SyncAux(float* dst) const;
  // Called by a worker right after its Apply, with T before and after its steps.
  void UpdateAux(int64_t steps_before, int64_t steps_after);
  // Quiescent access to the auxiliary vector (nullptr without one).
  float* aux() { return aux_; }
  const float* aux() const { return aux_; }

  // Copies the current global parameters into dst (size() floats). Lock-free; while other
  // workers apply, dst may mix elements from before and after their updates (Hogwild).
  void Sync(float* dst) const;

  // One shared-RMSProp step with gradient grad (size() floats). Lock-free.
  void Apply(const float* grad, float lr);

  // Quiescent access (no worker running): the raw buffers, e.g. for checkpoints and the
  // final parameter hash.
  float* params() { return params_; }
  const float* params() const { return params_; }
  float* square_avg() { return square_avg_; }
  const float* square_avg() const { return square_avg_; }

  // Global env-step counter T and update counter, each advanced once per update.
  // Returns T after the addition; *updates_before gets the update count before this one.
  int64_t AddUpdate(int64_t env_steps, int64_t* updates_before = nullptr) {
    const int64_t u = counters_.updates.fetch_add(1, std::memory_order_relaxed);
    if (updates_before != nullptr) *updates_before = u;
    return counters_.global_steps.fetch_add(env_steps, std::memory_order_relaxed) + env_steps;
  }
  // Steps without an applied update (a replay warm-up, a skipped non-finite update): T
  // advances, the update count does not. A periodic copy due on the way is made here, since
  // no UpdateAux follows: the multiple is passed by exactly one fetch_add, and a copy left to
  // the next update would leave the target a period stale when this call passed it.
  int64_t AddSteps(int64_t env_steps) {
    const int64_t t = counters_.global_steps.fetch_add(env_steps, std::memory_order_relaxed) + env_steps;
    if (aux_options_.kind == AuxOptions::Kind::kPeriodicCopy) CopyIfPeriodPassed(t - env_steps, t);
    return t;
  }
  int64_t global_steps() const { return counters_.global_steps.load(std::memory_order_relaxed); }
  int64_t updates() const { return counters_.updates.load(std::memory_order_relaxed); }
  // Multi-rank runs (runtime/distributed.h): steps and updates other ranks made, added to
  // this rank's counters without any aux copy (rank 0 uses AddSteps for followers' steps,
  // which makes the target copy every rank then receives).
  void AddForeign(int64_t env_steps, int64_t updates) {
    counters_.updates.fetch_add(updates, std::memory_order_relaxed);
    counters_.global_steps.fetch_add(env_steps, std::memory_order_relaxed);
  }
  // The number of periodic aux copies made so far (atomic): a follower rank asks rank 0 for
  // the target network when its own count is behind.
  int64_t aux_copies() const { return aux_copies_.load(std::memory_order_relaxed); }
  // A follower rank: the periodic copy is never made here; the aux vector is rank 0's copy,
  // written by the communication thread (SetAuxExternal before workers start).
  void SetAuxExternal(bool external) { aux_external_ = external; }
  void SetCounters(int64_t global_steps, int64_t updates) {
    counters_.global_steps.store(global_steps, std::memory_order_relaxed);
    counters_.updates.store(updates, std::memory_order_relaxed);
  }

 private:
  // kPeriodicCopy: aux <- params when [before, after) of T crossed a multiple of the period
  void CopyIfPeriodPassed(int64_t steps_before, int64_t steps_after);

  size_t size_;
  RmsPropOptions options_;
  ApplyKernel kernel_;
  float* params_ = nullptr;      // racy by design (see above), 64-byte aligned
  float* square_avg_ = nullptr;  // racy by design (see above), 64-byte aligned
  AuxOptions aux_options_;
  float* aux_ = nullptr;         // racy by design (see above), 64-byte aligned; optional
  // Both counters on one cache line of their own: an update advances both, so with two
  // lines every update moved two lines between the cores, and the read-only fields above
  // stay off it (docs/BENCHMARKS.md, "What two workers share").
  struct alignas(64) Counters {
    std::atomic<int64_t> global_steps{0};
    std::atomic<int64_t> updates{0};
  };
  Counters counters_;
  std::atomic<int64_t> aux_copies_{0};  // atomic: periodic copies made
  bool aux_external_ = false;           // immutable once workers run
};

// The element-wise kernels, exposed for the benchmark and tests.
void ApplyRacy(float* params, float* square_avg, const float* grad, size_t n, float lr, float decay, float eps);
// ApplyRacy without its write prefetches: the same arithmetic, for the benchmark and tests.
void ApplyRacyNoPrefetch(float* params, float* square_avg, const float* grad, size_t n, float lr, float decay,
                         float eps);
void ApplyAtomicRef(float* params, float* square_avg, const float* grad, size_t n, float lr, float decay, float eps);
void CopyRacy(float* dst, const float* src, size_t n);
// avg <- alpha * avg + (1 - alpha) * src
void AverageRacy(float* avg, const float* src, size_t n, float alpha);
// Multi-rank exchange kernels (runtime/distributed.h), racy by design like Apply: the
// workers of the rank go on applying while they run.
// dst += delta
void AddRacy(float* dst, const float* delta, size_t n);
// delta = now - base
void DeltaRacy(float* delta, const float* now, const float* base, size_t n);
// local = pulled + (local - snapshot): the global parameters replace the snapshot of the
// local ones the delta was taken from, and the local updates made since the snapshot are
// kept (with none, local becomes exactly the pulled parameters)
void RebaseRacy(float* local, const float* pulled, const float* snapshot, size_t n);

// Learning rate at global step t: constant, or linear from lr at t = 0 to 0 at t = horizon;
// times t / warmup while t < warmup (warmup 0: no warm-up).
class LrSchedule {
 public:
  enum class Kind { kConstant, kLinear };
  LrSchedule(Kind kind, double lr, int64_t horizon, int64_t warmup = 0);
  // Throws InputError for an unknown name.
  static Kind Parse(const std::string& name);
  float At(int64_t t) const;
  int64_t horizon() const { return horizon_; }

 private:
  Kind kind_;
  double lr_;
  int64_t horizon_;
  int64_t warmup_;
};

// Scales grad in place so that its L2 norm is at most max_norm (0 disables). Returns the
// norm before clipping (non-finite if any element is).
float ClipByGlobalNorm(float* grad, size_t n, float max_norm);

}  // namespace asyncrl::optim
