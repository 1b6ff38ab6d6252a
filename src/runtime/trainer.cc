#include "asyncrl/runtime/trainer.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "asyncrl/env/env.h"
#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/optim/param_server.h"
#include "asyncrl/runtime/console.h"
#include "asyncrl/util/affinity.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/periodic_eval.h"
#include "asyncrl/runtime/transfer.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "asyncrl/util/sha256.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Set by the signal handler (atomic, lock-free: async-signal-safe).
std::atomic<int> g_signal{0};
extern "C" void OnStopSignal(int signum) { g_signal.store(signum, std::memory_order_relaxed); }

const std::vector<std::string> kMetricsHeader = {
    "wall_s",      "global_steps",   "updates",      "episodes",      "mean_return_100", "steps_per_s",
    "policy_loss", "value_loss",     "entropy",      "grad_norm",     "lr",              "nonfinite_updates",
    "updates_per_s", "staleness_mean", "staleness_p95", "share_env",   "share_forward",   "share_backward",
    "share_apply", "share_sync",     "share_replay", "share_wait",    "share_other"};
const std::vector<std::string> kEpisodesHeader = {"wall_s", "global_steps", "worker", "return", "length"};

enum class StopReason : int { kNone = 0, kMaxSteps, kMaxSeconds, kTarget, kSignal, kNonFinite, kError };
const char* StopName(StopReason r) {
  switch (r) {
    case StopReason::kNone: return "none";
    case StopReason::kMaxSteps: return "max_steps";
    case StopReason::kMaxSeconds: return "max_seconds";
    case StopReason::kTarget: return "target_return";
    case StopReason::kSignal: return "signal";
    case StopReason::kNonFinite: return "nonfinite";
    case StopReason::kError: return "error";
  }
  return "none";
}

// Staleness of an update: the global updates other workers applied between this worker's
// parameter sync and its own apply. Counted exactly up to kMaxStaleness - 1.
constexpr int kMaxStaleness = 1024;
// The runtime times one iteration in N (algo/phase.h), N chosen after each timed iteration
// so that about kSampleGapTicks of time-stamp-counter ticks (2^21: 1 ms at this VM's 2.1 GHz
// TSC) pass between timed ones, at most kMaxSampleEvery: a CartPole iteration (~15 us) is
// timed once in 64, a pixel one (milliseconds) every time, so the timers' cost stays a small
// fraction however long an iteration is. A count, not a clock: an iteration chosen by the
// clock (the first after the gap) is not a fair sample, it is more often the first after a
// preemption (a 16-thread CartPole run timed that way put 32% of the time in "other",
// against 1-3% with counts; docs/BENCHMARKS.md "Phase timers").
constexpr uint64_t kSampleGapTicks = uint64_t{1} << 21;
constexpr int64_t kMaxSampleEvery = 64;

// Loss and gradient statistics of one worker (or all), summed over a log interval.
struct IntervalStats {
  double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, grad_norm = 0.0;
  int64_t samples = 0, updates = 0;
  // phase timers: ticks of the timed iterations per phase, how many iterations there were
  // and how many were timed, and the ticks spent waiting at checkpoint pauses (all)
  algo::PhaseTimer::Counts phase_ticks{};
  int64_t iterations = 0, timed_iterations = 0;
  uint64_t wait_ticks = 0;
  std::array<int64_t, kMaxStaleness + 1> staleness{};  // histogram; the last bucket: >= kMaxStaleness

  void Add(const IntervalStats& o) {
    policy_loss += o.policy_loss;
    value_loss += o.value_loss;
    entropy += o.entropy;
    grad_norm += o.grad_norm;
    samples += o.samples;
    updates += o.updates;
    for (int p = 0; p < algo::kNumPhases; ++p) phase_ticks[p] += o.phase_ticks[p];
    iterations += o.iterations;
    timed_iterations += o.timed_iterations;
    wait_ticks += o.wait_ticks;
    for (size_t i = 0; i < staleness.size(); ++i) staleness[i] += o.staleness[i];
  }

  // Share of the workers' time per phase (NaN without timed iterations): the timed
  // iterations' shares, scaled to all iterations, plus the pause waits.
  std::array<double, algo::kNumPhases> Shares() const {
    std::array<double, algo::kNumPhases> shares;
    shares.fill(NAN);
    uint64_t timed = 0;
    for (int p = 0; p < algo::kNumPhases; ++p) timed += phase_ticks[p];
    if (timed_iterations == 0 || timed == 0) return shares;
    const double all = static_cast<double>(timed) * static_cast<double>(iterations) / static_cast<double>(timed_iterations);
    const double total = all + static_cast<double>(wait_ticks);
    for (int p = 0; p < algo::kNumPhases; ++p) shares[p] = all * static_cast<double>(phase_ticks[p]) / timed / total;
    shares[static_cast<int>(algo::Phase::kWait)] += static_cast<double>(wait_ticks) / total;
    return shares;
  }
  double StalenessMean() const {
    double n = 0, sum = 0;
    for (size_t i = 0; i < staleness.size(); ++i) {
      n += static_cast<double>(staleness[i]);
      sum += static_cast<double>(staleness[i]) * static_cast<double>(i);
    }
    return n > 0 ? sum / n : NAN;
  }
  // the smallest s with at least q of the updates at staleness <= s
  double StalenessQuantile(double q) const {
    int64_t n = 0;
    for (int64_t c : staleness) n += c;
    if (n == 0) return NAN;
    int64_t seen = 0;
    for (size_t i = 0; i < staleness.size(); ++i) {
      seen += staleness[i];
      if (static_cast<double>(seen) >= q * static_cast<double>(n)) return static_cast<double>(i);
    }
    return static_cast<double>(kMaxStaleness);
  }
};

struct EpisodeRow {
  double wall_s;
  int64_t global_steps;
  int worker;
  double ret;
  int64_t length;
};

// State shared by the workers and the main thread.
class Shared {
 public:
  Shared(const io::Config& config, size_t num_params, double wall_offset, int workers)
      : server(num_params, {static_cast<float>(config.optim.rms_decay), static_cast<float>(config.optim.rms_eps)}),
        schedule(optim::LrSchedule::Parse(config.optim.lr_schedule), config.optim.lr,
                 config.optim.lr_anneal_steps, config.optim.lr_warmup_steps),
        start_(Clock::now()),
        wall_offset_(wall_offset),
        target_(config.runtime.target_return),
        stop_on_target_(config.runtime.stop_on_target),
        max_steps_(config.runtime.max_steps),
        active_(workers) {}

  optim::ParamServer server;         // racy by design inside, atomic counters
  const optim::LrSchedule schedule;  // immutable
  std::atomic<int64_t> nonfinite_updates{0};  // atomic
  std::vector<ParamRange> frozen;             // model.freeze; set before the workers start, then read-only

  // wall seconds of the whole run, earlier sessions included
  double Elapsed() const { return wall_offset_ + std::chrono::duration<double>(Clock::now() - start_).count(); }

  // first reason wins (atomic)
  void RequestStop(StopReason r) {
    int expected = 0;
    if (stop_.compare_exchange_strong(expected, static_cast<int>(r), std::memory_order_relaxed)) {
      std::lock_guard<std::mutex> lock(pause_mu_);
      pause_main_cv_.notify_all();
    }
  }
  bool stopping() const { return stop_.load(std::memory_order_relaxed) != 0; }
  StopReason reason() const { return static_cast<StopReason>(stop_.load(std::memory_order_relaxed)); }

  void CheckStepLimit(int64_t global_steps) {
    if (max_steps_ > 0 && global_steps >= max_steps_) RequestStop(StopReason::kMaxSteps);
  }

  // ---- pausing the workers at an update boundary, for a consistent snapshot ----
  bool pause_requested() const { return pause_requested_.load(std::memory_order_acquire); }
  int64_t pause_generation() const { return pause_generation_.load(std::memory_order_acquire); }
  // worker side: wait here until the main thread releases the pause
  void PauseHere() {
    std::unique_lock<std::mutex> lock(pause_mu_);
    ++paused_;
    pause_main_cv_.notify_all();
    pause_worker_cv_.wait(lock, [this] { return !pause_requested_.load(std::memory_order_relaxed); });
    --paused_;
  }
  void WorkerExited() {
    std::lock_guard<std::mutex> lock(pause_mu_);
    --active_;
    pause_main_cv_.notify_all();
  }
  // main side: returns once every running worker waits in PauseHere (or has exited)
  void PauseAll() {
    std::unique_lock<std::mutex> lock(pause_mu_);
    pause_generation_.fetch_add(1, std::memory_order_release);
    pause_requested_.store(true, std::memory_order_release);
    pause_main_cv_.wait(lock, [this] { return paused_ >= active_; });
  }
  void ReleaseAll() {
    {
      std::lock_guard<std::mutex> lock(pause_mu_);
      pause_requested_.store(false, std::memory_order_release);
    }
    pause_worker_cv_.notify_all();
  }

  // ---- finished episodes ----
  void EpisodeFinished(int worker, double ret, int64_t length, int64_t steps) {
    const double wall = Elapsed();
    std::lock_guard<std::mutex> lock(episodes_mu_);
    pending_.push_back({wall, steps, worker, ret, length});
    last100_.push_back(ret);
    sum100_ += ret;
    if (last100_.size() > 100) {
      sum100_ -= last100_.front();
      last100_.pop_front();
    }
    ++episodes_;
    if (last100_.size() == 100) {
      const double mean = sum100_ / 100.0;
      best100_ = std::max(best100_, mean);
      if (!solved_ && std::isfinite(target_) && mean >= target_) {
        solved_ = true;
        solved_at_s_ = wall;
        solved_at_steps_ = steps;
      }
    }
    if (solved_ && stop_on_target_) RequestStop(StopReason::kTarget);
  }

  struct EpisodeSnapshot {
    int64_t episodes = 0;
    double mean100 = NAN, best100 = NAN;
    bool solved = false;
    double solved_at_s = 0.0;
    int64_t solved_at_steps = 0;
  };
  EpisodeSnapshot Episodes(std::vector<EpisodeRow>* drain) {
    std::lock_guard<std::mutex> lock(episodes_mu_);
    EpisodeSnapshot s;
    s.episodes = episodes_;
    if (!last100_.empty()) s.mean100 = sum100_ / static_cast<double>(last100_.size());
    s.best100 = best100_;
    s.solved = solved_;
    s.solved_at_s = solved_at_s_;
    s.solved_at_steps = solved_at_steps_;
    if (drain != nullptr) {
      // swapped, not copied: the workers wait on this lock for O(1), and both vectors
      // keep their capacity from one log interval to the next
      drain->clear();
      drain->swap(pending_);
    }
    return s;
  }
  bool solved() {
    std::lock_guard<std::mutex> lock(episodes_mu_);
    return solved_;
  }

  // the episode book for a checkpoint (pending rows must have been drained)
  std::vector<uint8_t> SaveEpisodes() {
    std::lock_guard<std::mutex> lock(episodes_mu_);
    ByteWriter w;
    w.WriteI64(episodes_);
    w.WriteU64(last100_.size());
    for (double r : last100_) w.WriteF64(r);
    w.WriteF64(sum100_);
    w.WriteF64(best100_);
    w.WriteBool(solved_);
    w.WriteF64(solved_at_s_);
    w.WriteI64(solved_at_steps_);
    w.WriteI64(nonfinite_updates.load());
    return w.Take();
  }
  void RestoreEpisodes(std::span<const uint8_t> bytes, const std::string& what) {
    ByteReader r(bytes, what + " (episodes)");
    std::lock_guard<std::mutex> lock(episodes_mu_);
    episodes_ = r.ReadI64();
    const uint64_t n = r.ReadU64();
    if (n > 100 || static_cast<int64_t>(n) > episodes_ || episodes_ < 0) r.Fail(Format("implausible episode counts ", n));
    last100_.clear();
    for (uint64_t i = 0; i < n; ++i) last100_.push_back(r.ReadF64());
    sum100_ = r.ReadF64();
    best100_ = r.ReadF64();
    solved_ = r.ReadBool();
    solved_at_s_ = r.ReadF64();
    solved_at_steps_ = r.ReadI64();
    nonfinite_updates.store(r.ReadI64());
    r.ExpectEnd();
  }

  void RecordError(const std::string& message) {
    std::lock_guard<std::mutex> lock(error_mu_);
    if (error_.empty()) error_ = message;
  }
  std::string error() {
    std::lock_guard<std::mutex> lock(error_mu_);
    return error_;
  }

 private:
  const Clock::time_point start_;
  const double wall_offset_;
  const double target_;
  const bool stop_on_target_;
  const int64_t max_steps_;
  // alignas here and at episodes_mu_: the flags every worker reads at every iteration
  // (stop_, pause_requested_) keep a cache line apart from the episode bookkeeping that
  // workers write at every episode's end
  alignas(64) std::atomic<int> stop_{0};  // atomic: a StopReason

  std::atomic<bool> pause_requested_{false};  // atomic; written under pause_mu_
  std::atomic<int64_t> pause_generation_{0};  // atomic; which pause is being requested
  std::mutex pause_mu_;                       // guards paused_, active_
  std::condition_variable pause_worker_cv_;   // workers wait for the release
  std::condition_variable pause_main_cv_;     // the main thread waits for the workers
  int paused_ = 0;
  int active_;

  alignas(64) std::mutex episodes_mu_;  // guards the fields below up to the next blank line
  std::vector<EpisodeRow> pending_;
  std::deque<double> last100_;
  double sum100_ = 0.0;
  double best100_ = -INFINITY;
  int64_t episodes_ = 0;
  bool solved_ = false;
  double solved_at_s_ = 0.0;
  int64_t solved_at_steps_ = 0;

  std::mutex error_mu_;  // guards error_
  std::string error_;
};

// One worker thread's end of the runtime.
// alignas: each worker writes its slot at every update; no slot shares a cache line
class alignas(64) Slot : public algo::WorkerContext {
 public:
  Slot(Shared& shared, int id, float clip_norm, int max_nonfinite, bool pause_within_iteration, bool phase_timers)
      : shared_(shared),
        id_(id),
        clip_norm_(clip_norm),
        max_nonfinite_(max_nonfinite),
        pause_within_iteration_(pause_within_iteration),
        phase_timers_(phase_timers) {}

  // checkpoint.pause_within_iteration: the worker's state at the start of each iteration,
  // serialised by the worker thread into a buffer that keeps its capacity
  bool pause_within_iteration() const { return pause_within_iteration_; }
  void SaveIterationStart(const algo::Worker& worker) {
    ByteWriter w(std::move(iteration_start_));
    worker.SaveState(w);
    iteration_start_ = w.Take();
  }
  // A pause inside an iteration: the snapshot is the state at the iteration's start.
  void MayPause() override {
    if (!pause_within_iteration_ || !shared_.pause_requested()) return;
    const int64_t generation = shared_.pause_generation();
    if (snapshot_generation != generation) {
      snapshot.assign(iteration_start_.begin(), iteration_start_.end());
      snapshot_generation = generation;
    }
    const bool timing = timer().on();
    if (timing) timer().Stop();  // the wait is counted apart, for every pause
    const uint64_t t0 = algo::Ticks();
    shared_.PauseHere();
    AddWait(algo::Ticks() - t0);
    if (timing) timer().Start(algo::Phase::kOther);
  }

  void SyncParams(float* dst) override {
    timer().Enter(algo::Phase::kSync);
    updates_at_sync_ = shared_.server.updates();
    shared_.server.Sync(dst);
    timer().Enter(algo::Phase::kOther);
  }
  void SyncAux(float* dst) override {
    timer().Enter(algo::Phase::kSync);
    shared_.server.SyncAux(dst);
    timer().Enter(algo::Phase::kOther);
  }

  bool SubmitGradient(float* grad, int64_t env_steps, const algo::LossStats& stats) override {
    timer().Enter(algo::Phase::kApply);
    const bool applied = Submit(grad, env_steps, stats);
    timer().Enter(algo::Phase::kOther);
    return applied;
  }

  bool Submit(float* grad, int64_t env_steps, const algo::LossStats& stats) {
    const size_t n = shared_.server.size();
    ZeroFrozen(grad, shared_.frozen);
    const float norm = optim::ClipByGlobalNorm(grad, n, clip_norm_);
    const bool finite = std::isfinite(norm) && std::isfinite(stats.policy_loss) && std::isfinite(stats.value_loss);
    if (!finite) {
      // the update never reaches the server; the steps were still taken
      shared_.nonfinite_updates.fetch_add(1, std::memory_order_relaxed);
      shared_.CheckStepLimit(shared_.server.AddSteps(env_steps));
      if (++consecutive_nonfinite_ >= max_nonfinite_) {
        shared_.RecordError(Format("worker ", id_, ": ", consecutive_nonfinite_,
                                   " consecutive non-finite losses or gradients (runtime.max_nonfinite = ",
                                   max_nonfinite_, "); lower optim.lr or check the env's rewards"));
        shared_.RequestStop(StopReason::kNonFinite);
      }
      return false;
    }
    consecutive_nonfinite_ = 0;
    // the counters first: their cache line is then fetched once, for both counters and for
    // T, the learning rate's step (the steps before this update), rather than read again
    int64_t updates_before = 0;
    const int64_t t = shared_.server.AddUpdate(env_steps, &updates_before);
    shared_.server.Apply(grad, shared_.schedule.At(t - env_steps));
    shared_.server.UpdateAux(t - env_steps, t);
    const int64_t staleness = std::clamp<int64_t>(updates_before - updates_at_sync_, 0, kMaxStaleness);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.staleness[static_cast<size_t>(staleness)];
      stats_.policy_loss += stats.policy_loss;
      stats_.value_loss += stats.value_loss;
      stats_.entropy += stats.entropy * stats.samples;
      stats_.grad_norm += norm;
      stats_.samples += stats.samples;
      stats_.updates += 1;
    }
    shared_.CheckStepLimit(t);
    return true;
  }

  void EpisodeFinished(double episode_return, int64_t length) override {
    shared_.EpisodeFinished(id_, episode_return, length, shared_.server.global_steps());
  }

  int64_t GlobalSteps() override { return shared_.server.global_steps(); }
  void AddSteps(int64_t env_steps) override { shared_.CheckStepLimit(shared_.server.AddSteps(env_steps)); }

  // A worker's own state, serialised by the worker thread itself when it reaches a pause,
  // so the copies of all workers overlap with waiting for the slowest one. Written before
  // PauseHere locks the pause mutex, read by the main thread after PauseAll: ordered by it.
  std::vector<uint8_t> snapshot;
  int64_t snapshot_generation = -1;

  // One iteration of the worker loop; one in sample_every_ is timed by phase.
  // The iterations are counted by the worker and handed over with each timed one, so an
  // untimed iteration costs one increment and one branch.
  void RunIteration(algo::Worker& worker) {
    if (!phase_timers_ || ++untimed_ < sample_every_) {
      worker.RunIteration(*this);
      return;
    }
    timer().Start(algo::Phase::kOther);
    worker.RunIteration(*this);
    timer().Stop();
    const algo::PhaseTimer::Counts ticks = timer().Take();
    uint64_t total = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      stats_.iterations += untimed_;  // this one and the untimed ones before it
      ++stats_.timed_iterations;
      for (int p = 0; p < algo::kNumPhases; ++p) {
        stats_.phase_ticks[p] += ticks[p];
        total += ticks[p];
      }
    }
    untimed_ = 0;
    sample_every_ = std::clamp<int64_t>(static_cast<int64_t>(kSampleGapTicks / std::max<uint64_t>(total, 1)), 1,
                                        kMaxSampleEvery);
  }
  // Time spent waiting at a checkpoint pause, always counted.
  void AddWait(uint64_t ticks) {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.wait_ticks += ticks;
  }

  IntervalStats TakeStats() {
    std::lock_guard<std::mutex> lock(mu_);
    IntervalStats s = stats_;
    stats_ = {};
    return s;
  }

 private:
  Shared& shared_;
  const int id_;
  const float clip_norm_;
  const int max_nonfinite_;
  int consecutive_nonfinite_ = 0;  // owned by the worker thread
  const bool pause_within_iteration_;
  const bool phase_timers_;
  std::vector<uint8_t> iteration_start_;  // owned by the worker thread
  int64_t updates_at_sync_ = 0;           // owned by the worker thread
  int64_t untimed_ = 0;                   // owned by the worker thread
  int64_t sample_every_ = 1;              // owned by the worker thread: time one iteration in this many
  std::mutex mu_;                  // guards stats_ (worker adds, main thread takes)
  IntervalStats stats_;
};


// runtime.pin: worker i runs on the i-th (mod count) core the process may use.
void PinToCore(int i) {
  const std::vector<int> cores = ThreadCores();
  if (cores.empty()) return;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cores[static_cast<size_t>(i) % cores.size()], &one);
  pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
}

// The worker threads of a session. Each thread first runs build(i), then waits at a gate
// until Start hands it the loop to run, or until the session ends before that (a bad
// checkpoint, an unwritable run directory: the destructor lets the threads go and joins
// them). A build that throws is rethrown by the constructor once every thread is built.
class WorkerThreads {
 public:
  WorkerThreads(int n, bool pin, const std::function<void(int)>& build) {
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
  WorkerThreads(const WorkerThreads&) = delete;
  WorkerThreads& operator=(const WorkerThreads&) = delete;
  ~WorkerThreads() { Release(); }

  void Start(std::function<void(int)> loop) {
    std::lock_guard<std::mutex> lock(mu_);
    loop_ = std::move(loop);
    run_ = true;
    opened_ = true;
    cv_.notify_all();
  }
  void Join() {
    for (auto& t : threads_) {
      if (t.joinable()) t.join();
    }
  }

 private:
  void Spawn(int n, bool pin, const std::function<void(int)>& build, std::vector<std::exception_ptr>& errors,
             int& built) {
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
  void Release() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      opened_ = true;
      cv_.notify_all();
    }
    Join();
  }

  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool opened_ = false;  // guarded by mu_
  bool run_ = false;     // guarded by mu_
  std::function<void(int)> loop_;
};

void ReadFloatsInto(std::span<const uint8_t> bytes, float* out, size_t n, const std::string& what) {
  ByteReader r(bytes, what);
  if (bytes.size() != n * 4) r.Fail(Format("has ", bytes.size() / 4, " floats, the model has ", n));
  for (size_t i = 0; i < n; ++i) out[i] = r.ReadF32();
}

StatusLine::Mode ConsoleMode(TrainOptions::Console c) {
  switch (c) {
    case TrainOptions::Console::kAuto: return StatusLine::Mode::kAuto;
    case TrainOptions::Console::kLive: return StatusLine::Mode::kLive;
    case TrainOptions::Console::kPlain: return StatusLine::Mode::kPlain;
    case TrainOptions::Console::kQuiet: return StatusLine::Mode::kQuiet;
  }
  return StatusLine::Mode::kAuto;
}

// One training session: a fresh run (resume == nullptr) or the continuation of one.
TrainResult RunSession(const io::Config& config, const TrainOptions& options, const io::Checkpoint* resume,
                       const std::string& resume_what, std::vector<std::string> notes) {
  // the workers are the parallelism: OpenCV (pixel preprocessing) runs on the calling thread
  cv::setNumThreads(0);
  const nn::ModelSpec model_spec = MakeModelSpec(config, MakeEnv(config)->action_space());
  const int threads = config.runtime.threads;
  const fs::path dir(options.run_dir);
  const std::string ckpt_dir = (dir / "checkpoints").string();

  // Each worker thread builds its own worker (env, model, buffers) and then waits at the
  // gate until the session is set up: everything a worker allocates, at build time and
  // after, comes from its own thread's malloc arena, so no two workers' hot data share a
  // cache line. Built on short-lived builder threads instead, the arenas of the exited
  // builders were handed to the worker threads crosswise, and with one arena for all
  // (MALLOC_ARENA_MAX=1) 2 workers ran 15-25% slower on CartPole (docs/BENCHMARKS.md).
  std::vector<std::unique_ptr<algo::Worker>> workers(threads);
  WorkerThreads pool(threads, config.runtime.pin,
                     [&](int i) { workers[static_cast<size_t>(i)] = MakeWorker(config, model_spec, i); });
  nn::Model& model0 = workers[0]->model();
  const std::string signature = model0.Signature();

  double wall_offset = 0.0;
  int64_t metrics_rows = 0, episode_rows = 0;
  if (resume != nullptr) {
    const io::CheckpointHeader& h = resume->header;
    if (h.model_signature != signature) {
      throw InputError(resume_what + ": its model (" + h.model_signature + ") is not this config's model (" +
                       signature + ")");
    }
    if (h.env_id != config.env.id) {
      throw InputError(resume_what + ": its env is " + h.env_id + ", the config's is " + config.env.id);
    }
    // decode every worker before touching anything on disk
    const int saved = h.threads;
    for (int i = 0; i < std::min(saved, threads); ++i) {
      const auto& bytes = resume->Section("worker/" + std::to_string(i), resume_what);
      ByteReader r(bytes, resume_what + " (worker " + std::to_string(i) + ")");
      workers[i]->RestoreState(r);
      r.ExpectEnd();
    }
    if (threads > saved) {
      notes.push_back(Format("threads: the checkpoint has ", saved, " workers; workers ", saved, "..", threads - 1,
                             " start fresh"));
    } else if (threads < saved) {
      notes.push_back(Format("threads: the checkpoint has ", saved, " workers; workers ", threads, "..", saved - 1,
                             " are dropped"));
    }
    wall_offset = h.wall_s;
  } else {
    model0.Init(DeriveSeed(config.runtime.seed, kStreamInit));
    InitFromSource(config, model0, &notes);
  }

  Shared shared(config, model0.num_params(), wall_offset, threads);
  shared.frozen = FrozenRanges(config, model0);
  const optim::AuxOptions aux = AuxFor(config);
  shared.server.EnableAux(aux);
  if (resume != nullptr) {
    const io::CheckpointHeader& h = resume->header;
    ReadFloatsInto(resume->Section("params", resume_what), shared.server.params(), shared.server.size(),
                   resume_what + " (params)");
    ReadFloatsInto(resume->Section("rmsprop", resume_what), shared.server.square_avg(), shared.server.size(),
                   resume_what + " (rmsprop)");
    if (aux.enabled()) {
      ReadFloatsInto(resume->Section(aux.name, resume_what), shared.server.aux(), shared.server.size(),
                     resume_what + " (" + aux.name + ")");
    }
    shared.server.SetCounters(h.global_steps, h.updates);
    shared.RestoreEpisodes(resume->Section("episodes", resume_what), resume_what);
    // the logs are cut back to the checkpoint, then appended to
    metrics_rows = io::TruncateCsv((dir / "metrics.csv").string(), kMetricsHeader, h.metrics_rows);
    episode_rows = io::TruncateCsv((dir / "episodes.csv").string(), kEpisodesHeader, h.episode_rows);
    if (episode_rows < h.episode_rows) {
      notes.push_back(Format("episodes.csv had ", episode_rows, " of the checkpoint's ", h.episode_rows, " rows"));
    }
  } else {
    io::CreateRunDir(options.run_dir);
    shared.server.Initialise(model0.params());
  }
  io::WriteFileAtomic((dir / "config.yaml").string(), io::ToYaml(config));

  // evaluation during training: a thread of its own that only reads the step count, the
  // clock and the global parameters (runtime/periodic_eval.h); eval.csv is cut back to the
  // checkpoint's rows like the other logs
  std::unique_ptr<PeriodicEval> evaluator;
  if (config.eval.every_steps > 0) {
    const std::string eval_csv = (dir / "eval.csv").string();
    PeriodicEvalState eval_state;
    bool append = false;
    if (resume != nullptr) {
      std::error_code ec;
      if (resume->Has("eval")) eval_state = PeriodicEval::RestoreState(resume->Section("eval", resume_what), resume_what);
      if (fs::exists(eval_csv, ec)) {
        const int64_t kept = io::TruncateCsv(eval_csv, PeriodicEval::CsvHeader(), eval_state.rows);
        if (kept < eval_state.rows) {
          notes.push_back(Format("eval.csv had ", kept, " of the checkpoint's ", eval_state.rows, " rows"));
        }
        eval_state.rows = kept;
        append = true;
      } else {
        eval_state.rows = 0;
      }
    }
    EvalSource source;
    source.global_steps = [&shared] { return shared.server.global_steps(); };
    source.read_params = [&shared](float* dst) { shared.server.Sync(dst); };
    source.wall_s = [&shared] { return shared.Elapsed(); };
    evaluator = std::make_unique<PeriodicEval>(config, eval_csv, std::move(source), append, eval_state,
                                               [&shared](const std::string& message) {
                                                 shared.RecordError(message);
                                                 shared.RequestStop(StopReason::kError);
                                               });
  }
  io::CsvWriter metrics((dir / "metrics.csv").string(), kMetricsHeader, resume != nullptr);
  io::CsvWriter episodes_csv((dir / "episodes.csv").string(), kEpisodesHeader, resume != nullptr);

  const std::string& within = config.checkpoint.pause_within_iteration;
  // auto: A3C with pixels or a CNN. The worker state is serialised at every iteration start
  // then, which costs nothing next to a CNN iteration but would copy a whole replay (ACER,
  // DQN) each time; those workers pause between iterations.
  const bool pause_within_iteration =
      within == "on" ||
      (within == "auto" && config.algo == "a3c" && (config.env.pixels || config.model.torso != "mlp"));
  std::vector<std::unique_ptr<Slot>> slots;
  for (int i = 0; i < threads; ++i) {
    slots.push_back(std::make_unique<Slot>(shared, i, static_cast<float>(config.optim.clip_norm),
                                           config.runtime.max_nonfinite, pause_within_iteration,
                                           config.runtime.phase_timers));
  }

  struct sigaction old_int {}, old_term {};
  if (options.handle_signals) {
    g_signal.store(0);
    struct sigaction sa {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
  }

  // a resumed run may already be past a limit
  shared.CheckStepLimit(shared.server.global_steps());
  if (config.runtime.stop_on_target && shared.solved()) shared.RequestStop(StopReason::kTarget);
  if (config.runtime.max_seconds > 0 && shared.Elapsed() >= config.runtime.max_seconds) {
    shared.RequestStop(StopReason::kMaxSeconds);
  }

  pool.Start([&shared, &workers, &slots](int i) {
    try {
      while (!shared.stopping()) {
        if (shared.pause_requested()) {
          Slot& slot = *slots[i];
          const int64_t generation = shared.pause_generation();
          if (slot.snapshot_generation != generation) {
            ByteWriter w;
            workers[i]->SaveState(w);
            slot.snapshot = w.Take();
            slot.snapshot_generation = generation;
          }
          const uint64_t t0 = algo::Ticks();
          shared.PauseHere();
          slot.AddWait(algo::Ticks() - t0);
          continue;
        }
        if (slots[i]->pause_within_iteration()) slots[i]->SaveIterationStart(*workers[i]);
        slots[i]->RunIteration(*workers[i]);
      }
    } catch (const std::exception& e) {
      shared.RecordError(Format("worker ", i, ": ", e.what()));
      shared.RequestStop(StopReason::kError);
    }
    shared.WorkerExited();
  });

  if (evaluator) evaluator->Start();

  StatusLine status(ConsoleMode(options.console));
  for (const auto& n : notes) std::fprintf(stderr, "asyncrl: %s\n", n.c_str());
  std::vector<EpisodeRow> rows;
  double last_wall = shared.Elapsed();
  int64_t last_steps = shared.server.global_steps();
  int64_t last_updates = shared.server.updates();
  IntervalStats session_stats;  // this session's sum of every interval, for summary.json

  auto drain_episodes = [&]() {
    const auto ep = shared.Episodes(&rows);
    for (const auto& r : rows) {
      episodes_csv.Row({io::FormatDouble(r.wall_s), std::to_string(r.global_steps), std::to_string(r.worker),
                        io::FormatDouble(r.ret), std::to_string(r.length)});
    }
    episodes_csv.Flush();
    return ep;
  };

  auto log_interval = [&](bool final_row) {
    const double wall = shared.Elapsed();
    const int64_t steps = shared.server.global_steps();
    const int64_t updates = shared.server.updates();
    const auto ep = drain_episodes();
    IntervalStats sum;
    for (auto& s : slots) sum.Add(s->TakeStats());
    const double dt = wall - last_wall;
    const double rate = dt > 0 ? static_cast<double>(steps - last_steps) / dt : 0.0;
    const double n = std::max<double>(1.0, static_cast<double>(sum.samples));
    const float lr = shared.schedule.At(steps);
    session_stats.Add(sum);
    if (dt > 1e-3 || final_row) {
      std::vector<std::string> row = {
          io::FormatDouble(wall), std::to_string(steps), std::to_string(updates), std::to_string(ep.episodes),
          io::FormatDouble(ep.mean100), io::FormatDouble(rate), io::FormatDouble(sum.policy_loss / n),
          io::FormatDouble(sum.value_loss / n), io::FormatDouble(sum.entropy / n),
          io::FormatDouble(sum.updates > 0 ? sum.grad_norm / static_cast<double>(sum.updates) : NAN),
          io::FormatDouble(lr), std::to_string(shared.nonfinite_updates.load()),
          io::FormatDouble(dt > 0 ? static_cast<double>(updates - last_updates) / dt : 0.0),
          io::FormatDouble(sum.StalenessMean()), io::FormatDouble(sum.StalenessQuantile(0.95))};
      for (double share : sum.Shares()) row.push_back(io::FormatDouble(share));
      metrics.Row(row);
      metrics.Flush();
      ++metrics_rows;
    }
    StatusLine::Figures f;
    f.wall_s = wall;
    f.global_steps = steps;
    f.steps_per_s = rate;
    f.episodes = ep.episodes;
    f.mean100 = ep.mean100;
    f.target = config.runtime.target_return;
    f.lr = lr;
    f.max_steps = config.runtime.max_steps;
    f.max_seconds = config.runtime.max_seconds;
    status.Show(f);
    last_wall = wall;
    last_steps = steps;
    last_updates = updates;
  };

  TrainResult result;
  // A consistent snapshot at an update boundary: workers wait while the state is copied,
  // then continue while the file is written.
  // snapshot buffers for the parameters and RMSProp statistics, allocated and touched
  // once, so a snapshot copies into memory that is already mapped (no page faults while
  // the workers wait)
  std::vector<uint8_t> params_bytes(shared.server.size() * sizeof(float), 0);
  std::vector<uint8_t> rmsprop_bytes(shared.server.size() * sizeof(float), 0);
  std::vector<uint8_t> aux_bytes(aux.enabled() ? shared.server.size() * sizeof(float) : 0, 0);
  auto checkpoint = [&](bool pause) {
    const auto t0 = Clock::now();
    if (pause) shared.PauseAll();
    const auto t_paused = Clock::now();
    drain_episodes();
    io::Checkpoint c;
    c.sections.reserve(static_cast<size_t>(threads) + 4);
    c.header.config_yaml = io::ToYaml(config);
    c.header.algo = config.algo;
    c.header.env_id = config.env.id;
    c.header.model_signature = signature;
    c.header.num_params = shared.server.size();
    c.header.global_steps = shared.server.global_steps();
    c.header.updates = shared.server.updates();
    c.header.wall_s = shared.Elapsed();
    c.header.threads = threads;
    c.header.metrics_rows = metrics_rows;
    c.header.episode_rows = episode_rows + episodes_csv.rows();
    std::memcpy(params_bytes.data(), shared.server.params(), params_bytes.size());
    std::memcpy(rmsprop_bytes.data(), shared.server.square_avg(), rmsprop_bytes.size());
    c.sections.emplace_back("params", std::move(params_bytes));
    c.sections.emplace_back("rmsprop", std::move(rmsprop_bytes));
    if (aux.enabled()) {
      std::memcpy(aux_bytes.data(), shared.server.aux(), aux_bytes.size());
      c.sections.emplace_back(aux.name, std::move(aux_bytes));
    }
    c.sections.emplace_back("episodes", shared.SaveEpisodes());
    if (evaluator) c.sections.emplace_back("eval", evaluator->SaveState());
    for (int i = 0; i < threads; ++i) {
      Slot& slot = *slots[i];
      if (pause && slot.snapshot_generation == shared.pause_generation()) {
        c.sections.emplace_back("worker/" + std::to_string(i), std::move(slot.snapshot));
        slot.snapshot = {};
      } else {  // a worker that had already stopped (or no pause: all stopped)
        ByteWriter w;
        workers[i]->SaveState(w);
        c.sections.emplace_back("worker/" + std::to_string(i), w.Take());
      }
    }
    c.header.episodes = shared.Episodes(nullptr).episodes;
    // the snapshot is complete: from here the workers may go on (the time the OS then takes
    // to run the woken threads, and to come back to this one, is not part of the pause)
    const auto t_released = Clock::now();
    if (pause) shared.ReleaseAll();
    if (pause) {
      using Ms = std::chrono::duration<double, std::milli>;
      result.max_pause_ms = std::max(result.max_pause_ms, Ms(t_released - t0).count());
      result.max_pause_wait_ms = std::max(result.max_pause_wait_ms, Ms(t_paused - t0).count());
      result.max_pause_copy_ms = std::max(result.max_pause_copy_ms, Ms(t_released - t_paused).count());
    }
    // the logs reach the disk before the checkpoint that counts their rows
    episodes_csv.Sync();
    metrics.Sync();
    static_assert(std::endian::native == std::endian::little, "checkpoints store little-endian floats");
    result.last_checkpoint = io::WriteCheckpointFile(ckpt_dir, c, config.checkpoint.keep);
    ++result.checkpoints_written;
    // take the buffers back for the next snapshot
    params_bytes = std::move(c.sections[0].second);
    rmsprop_bytes = std::move(c.sections[1].second);
    if (aux.enabled()) aux_bytes = std::move(c.sections[2].second);
  };

  const auto log_every = std::chrono::duration<double>(config.runtime.log_every_s);
  auto next_log = Clock::now() + std::chrono::duration_cast<Clock::duration>(log_every);
  auto last_ckpt = Clock::now();
  int64_t next_ckpt_steps = config.checkpoint.every_steps > 0
                                ? (shared.server.global_steps() / config.checkpoint.every_steps + 1) *
                                      config.checkpoint.every_steps
                                : 0;
  while (!shared.stopping()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (options.handle_signals && g_signal.load(std::memory_order_relaxed) != 0) shared.RequestStop(StopReason::kSignal);
    if (config.runtime.max_seconds > 0 && shared.Elapsed() >= config.runtime.max_seconds) {
      shared.RequestStop(StopReason::kMaxSeconds);
    }
    if (shared.stopping()) break;
    if (Clock::now() >= next_log) {
      log_interval(false);
      next_log += std::chrono::duration_cast<Clock::duration>(log_every);
    }
    const bool time_due = config.checkpoint.every_seconds > 0 &&
                          std::chrono::duration<double>(Clock::now() - last_ckpt).count() >= config.checkpoint.every_seconds;
    const bool steps_due = next_ckpt_steps > 0 && shared.server.global_steps() >= next_ckpt_steps;
    if (time_due || steps_due) {
      checkpoint(true);
      last_ckpt = Clock::now();
      if (config.checkpoint.every_steps > 0) {
        next_ckpt_steps = (shared.server.global_steps() / config.checkpoint.every_steps + 1) * config.checkpoint.every_steps;
      }
    }
  }
  pool.Join();
  // the evaluator evaluates a multiple passed but not yet evaluated, with the final
  // parameters, unless the run was interrupted or failed
  if (evaluator) {
    const StopReason why = shared.reason();
    evaluator->Stop(why != StopReason::kSignal && why != StopReason::kError && why != StopReason::kNonFinite);
  }
  log_interval(true);
  status.Finish();
  checkpoint(false);  // the final state, workers already stopped
  if (options.handle_signals) {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }

  const auto ep = shared.Episodes(nullptr);
  result.solved = ep.solved;
  result.solved_at_s = ep.solved_at_s;
  result.solved_at_steps = ep.solved_at_steps;
  result.final_mean_return_100 = ep.mean100;
  result.best_mean_return_100 = ep.best100;
  result.global_steps = shared.server.global_steps();
  result.updates = shared.server.updates();
  result.episodes = ep.episodes;
  result.nonfinite_updates = shared.nonfinite_updates.load();
  result.wall_s = shared.Elapsed();
  const double session_s = result.wall_s - wall_offset;
  const int64_t session_steps = result.global_steps - (resume != nullptr ? resume->header.global_steps : 0);
  result.steps_per_s = session_s > 0 ? static_cast<double>(session_steps) / session_s : 0.0;
  result.threads = threads;
  const int64_t session_updates = result.updates - (resume != nullptr ? resume->header.updates : 0);
  result.updates_per_s = session_s > 0 ? static_cast<double>(session_updates) / session_s : 0.0;
  result.staleness_mean = session_stats.StalenessMean();
  result.staleness_p95 = session_stats.StalenessQuantile(0.95);
  const auto shares = session_stats.Shares();
  result.phase_shares.assign(shares.begin(), shares.end());
  result.stop_reason = StopName(shared.reason());
  result.error = shared.error();
  result.params_sha256 = Sha256::Hex(shared.server.params(), shared.server.size() * sizeof(float));
  result.notes = notes;
  {
    rusage usage{};  // ru_maxrss: the process's peak resident set, in KiB on Linux
    if (getrusage(RUSAGE_SELF, &usage) == 0) result.peak_rss_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  }

  io::JsonObject summary;
  summary.Add("solved", result.solved)
      .Add("solved_at_s", result.solved ? result.solved_at_s : NAN)
      .Add("solved_at_steps", result.solved ? result.solved_at_steps : int64_t{-1})
      .Add("final_mean_return_100", result.final_mean_return_100)
      .Add("best_mean_return_100", result.best_mean_return_100)
      .Add("target_return", config.runtime.target_return)
      .Add("global_steps", result.global_steps)
      .Add("updates", result.updates)
      .Add("episodes", result.episodes)
      .Add("nonfinite_updates", result.nonfinite_updates)
      .Add("wall_s", result.wall_s)
      .Add("steps_per_s", result.steps_per_s)
      .Add("threads", result.threads)
      .Add("algo", config.algo)
      .Add("env_id", config.env.id)
      .Add("seed", static_cast<int64_t>(config.runtime.seed))
      .Add("model", signature)
      .Add("resumed", resume != nullptr)
      .Add("checkpoints_written", result.checkpoints_written)
      .Add("updates_per_s", result.updates_per_s)
      .Add("staleness_mean", result.staleness_mean)
      .Add("staleness_p95", result.staleness_p95)
      .Add("peak_rss_mib", result.peak_rss_mb);
  for (int p = 0; p < algo::kNumPhases; ++p) {
    summary.Add(std::string("share_") + algo::PhaseName(static_cast<algo::Phase>(p)), result.phase_shares[p]);
  }
  summary.Add("max_checkpoint_pause_ms", result.max_pause_ms)
      .Add("max_checkpoint_wait_ms", result.max_pause_wait_ms)
      .Add("max_checkpoint_copy_ms", result.max_pause_copy_ms)
      .Add("last_checkpoint", result.last_checkpoint)
      .Add("stop_reason", result.stop_reason)
      .Add("params_sha256", result.params_sha256);
  AddTransferSummary(summary, config);
  if (!result.error.empty()) summary.Add("error", result.error);
  io::WriteFileAtomic((dir / "summary.json").string(), summary.ToString());
  return result;
}

}  // namespace
io::Config Resolve(const io::Config& config) {
  io::Config c = config;
  const env::EnvSpec spec = env::SpecOf(c.env.id);
  if (std::isnan(c.runtime.target_return) && spec.has_reward_threshold) c.runtime.target_return = spec.reward_threshold;
  // the horizon of the lr schedule and of entropy annealing is fixed when the run starts
  const bool annealed = c.optim.lr_schedule == "linear" || std::isfinite(c.a3c.entropy_final);
  if (annealed && c.optim.lr_anneal_steps == 0) c.optim.lr_anneal_steps = c.runtime.max_steps;
  c.model.init_from = ResolveInitFrom(c.model.init_from);
  if (c.algo == "dqn" && c.dqn.prioritized && c.dqn.priority_beta_steps == 0) {
    c.dqn.priority_beta_steps = c.runtime.max_steps;
  }
  return c;
}

void CheckRunnable(const io::Config& config) {
  io::Validate(config);
  std::unique_ptr<env::Env> env;
  try {
    env::SpecOf(config.env.id);
  } catch (const InputError& e) {
    throw InputError(std::string("env.id: ") + e.what());
  }
  env = MakeEnv(config);
  const env::Space& actions = env->action_space();
  nn::Model model(MakeModelSpec(config, actions), nn::Shape{env->observation_space().shape},
                  actions.discrete() ? actions.n : actions.Size());
  AuxFor(config);
  const io::Config resolved = Resolve(config);
  optim::LrSchedule(optim::LrSchedule::Parse(resolved.optim.lr_schedule), resolved.optim.lr,
                    resolved.optim.lr_anneal_steps, resolved.optim.lr_warmup_steps);
}

int ExitCode(const TrainResult& result) {
  if (result.stop_reason == "signal") return 130;
  if (result.stop_reason == "nonfinite" || result.stop_reason == "error") return 1;
  return 0;
}

TrainResult Train(const io::Config& raw_config, const TrainOptions& options) {
  CheckRunnable(raw_config);
  return RunSession(Resolve(raw_config), options, nullptr, "", {});
}

bool IsRunLengthKey(const std::string& key) {
  return key == "runtime.max_steps" || key == "runtime.max_seconds" || key == "runtime.target_return" ||
         key == "runtime.stop_on_target" || key == "runtime.threads";
}

TrainResult Resume(const ResumeOptions& options) {
  std::error_code ec;
  const fs::path dir(options.run_dir);
  if (!fs::is_directory(dir, ec)) throw InputError("run directory '" + options.run_dir + "' does not exist");
  if (fs::is_empty(dir, ec)) throw InputError("run directory '" + options.run_dir + "' is empty");
  std::string path;
  std::vector<std::string> skipped;
  const io::Checkpoint ckpt = io::LoadNewestCheckpoint((dir / "checkpoints").string(), &path, &skipped);
  std::vector<std::string> notes;
  for (const auto& s : skipped) notes.push_back("skipping damaged " + s);
  const std::string what = "checkpoint " + path;
  if (std::find(Algorithms().begin(), Algorithms().end(), ckpt.header.algo) == Algorithms().end()) {
    throw InputError(what + ": algo '" + ckpt.header.algo + "' is not supported by this build");
  }
  io::Config config = io::ParseConfig(ckpt.header.config_yaml, what + " (config)");
  // config.yaml of the run directory: only run-length keys may have been edited
  const fs::path yaml = dir / "config.yaml";
  if (fs::exists(yaml, ec)) {
    const io::Config on_disk = io::LoadConfigFile(yaml.string());
    std::vector<std::string> changed;
    for (const auto& key : io::DifferingKeys(config, on_disk)) {
      if (!IsRunLengthKey(key)) changed.push_back(key);
    }
    if (!changed.empty()) {
      std::string list;
      for (const auto& k : changed) list += (list.empty() ? "" : ", ") + k;
      throw InputError(yaml.string() + " differs from the checkpoint in keys that cannot change on resume: " + list +
                       " (only runtime.max_steps, runtime.max_seconds, runtime.target_return, runtime.stop_on_target and "
                       "runtime.threads may)");
    }
    config.runtime.max_steps = on_disk.runtime.max_steps;
    config.runtime.max_seconds = on_disk.runtime.max_seconds;
    config.runtime.target_return = on_disk.runtime.target_return;
    config.runtime.stop_on_target = on_disk.runtime.stop_on_target;
    config.runtime.threads = on_disk.runtime.threads;
  }
  if (options.max_steps) config.runtime.max_steps = *options.max_steps;
  if (options.max_seconds) config.runtime.max_seconds = *options.max_seconds;
  if (options.target_return) {
    config.runtime.target_return = *options.target_return;
    config.runtime.stop_on_target = true;
  }
  if (options.threads) config.runtime.threads = *options.threads;
  io::Validate(config);
  CheckRunnable(config);
  TrainOptions train;
  train.run_dir = options.run_dir;
  train.console = options.console;
  train.handle_signals = options.handle_signals;
  return RunSession(Resolve(config), train, &ckpt, what, notes);
}

}  // namespace asyncrl::runtime
