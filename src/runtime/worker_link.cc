#include "asyncrl/runtime/worker_link.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/optim/param_server.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/cpu_time.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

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
// A timed iteration whose thread CPU time is at least this share of its wall time ran
// without losing its core (the two clock reads cost ~3 us per timed iteration, ~0.3%).
constexpr double kRanThroughout = 0.9;
// Only a long iteration (the last timed one took at least kLongIterationTicks, ~125 us) is
// checked against the thread's CPU clock. A short one is judged by its length: a
// preemption lasts a scheduler slice (0.1-3 ms), so a short iteration that took less than
// kShortKeptTicks (~250 us) kept its core. The clock is a system call, and on this VM a
// system call makes the iteration after it slower (CartPole's timed iterations took 2.4x
// the mean with the clock read around each): timing would measure itself.
constexpr uint64_t kLongIterationTicks = uint64_t{1} << 18;
constexpr uint64_t kShortKeptTicks = uint64_t{1} << 19;
// The thread's CPU clock is published (for metrics.csv and the run's totals) once in this
// many timed iterations of short ones (~16 ms apart), after the timed window.
constexpr int64_t kPublishEvery = 16;
// A timed iteration looks at this many other workers' counts at most (the nearest ids), so
// its cost stays bounded with a thousand threads.
constexpr int kMaxBeatsRead = 64;

// Time-stamp ticks per second: the ticks and the steady clock since the first call (the
// first timed iteration of the process), so exact to parts per million after a second.
double TicksPerSecond() {
  static const uint64_t ticks0 = algo::Ticks();
  static const auto wall0 = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return wall > 1e-3 ? static_cast<double>(algo::Ticks() - ticks0) / wall : NAN;
}

double StepsPerTickSecond(int64_t steps, uint64_t ticks) {
  const double rate = TicksPerSecond();
  return ticks > 0 && std::isfinite(rate) ? static_cast<double>(steps) * rate / static_cast<double>(ticks) : NAN;
}

}  // namespace

void IntervalStats::Add(const IntervalStats& o) {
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
  for (int p = 0; p < algo::kNumPhases; ++p) running_phase_ticks[p] += o.running_phase_ticks[p];
  running_iterations += o.running_iterations;
  corun.Add(o.corun);
  solo.Add(o.solo);
  for (size_t i = 0; i < staleness.size(); ++i) staleness[i] += o.staleness[i];
}

std::array<double, algo::kNumPhases> IntervalStats::Shares() const {
  std::array<double, algo::kNumPhases> shares;
  shares.fill(NAN);
  uint64_t timed = 0;
  for (int p = 0; p < algo::kNumPhases; ++p) timed += phase_ticks[p];
  if (timed_iterations == 0 || timed == 0) return shares;
  const double all =
      static_cast<double>(timed) * static_cast<double>(iterations) / static_cast<double>(timed_iterations);
  const double total = all + static_cast<double>(wait_ticks);
  for (int p = 0; p < algo::kNumPhases; ++p) shares[p] = all * static_cast<double>(phase_ticks[p]) / timed / total;
  shares[static_cast<int>(algo::Phase::kWait)] += static_cast<double>(wait_ticks) / total;
  return shares;
}

std::array<double, algo::kNumPhases> IntervalStats::CpuShares() const {
  std::array<double, algo::kNumPhases> shares;
  shares.fill(NAN);
  uint64_t timed = 0;
  for (int p = 0; p < algo::kNumPhases; ++p) timed += running_phase_ticks[p];
  if (running_iterations == 0 || timed == 0) return shares;
  for (int p = 0; p < algo::kNumPhases; ++p) {
    shares[p] = static_cast<double>(running_phase_ticks[p]) / static_cast<double>(timed);
  }
  return shares;
}

double IntervalStats::TimedKind::StepsPerCpuSecond() const { return StepsPerTickSecond(steps, ticks); }
double IntervalStats::CorunShare() const {
  const int64_t all = corun.iterations + solo.iterations;
  return all > 0 ? static_cast<double>(corun.iterations) / static_cast<double>(all) : NAN;
}

double IntervalStats::StalenessMean() const {
  double n = 0, sum = 0;
  for (size_t i = 0; i < staleness.size(); ++i) {
    n += static_cast<double>(staleness[i]);
    sum += static_cast<double>(staleness[i]) * static_cast<double>(i);
  }
  return n > 0 ? sum / n : NAN;
}

double IntervalStats::StalenessQuantile(double q) const {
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

WorkerLink::WorkerLink(RunState& state, int id, const io::Config& config, bool pause_within_iteration,
                       std::span<const ParamRange> frozen)
    : state_(state),
      frozen_(frozen),
      id_(id),
      clip_norm_(static_cast<float>(config.optim.clip_norm)),
      max_nonfinite_(config.runtime.max_nonfinite),
      pause_within_iteration_(pause_within_iteration),
      phase_timers_(config.runtime.phase_timers) {}

// The iterations are counted by the worker and handed over with each timed one, so an
// untimed iteration costs one increment and one branch.
void WorkerLink::RunIteration(algo::Worker& worker) {
  if (pause_within_iteration_) {
    // the worker's state at the start of the iteration, into a buffer that keeps its capacity
    ByteWriter w(std::move(iteration_start_));
    worker.SaveState(w);
    iteration_start_ = w.Take();
  }
  // this worker's iteration count, for the others' co-running test (a store to its own line)
  std::atomic<uint64_t>& beat = state_.beats[static_cast<size_t>(id_ % state_.num_beats)].iterations;
  beat.store(beat.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  if (!phase_timers_ || ++untimed_ < sample_every_) {
    worker.RunIteration(*this);
    return;
  }
  // the other workers' counts before and after: one that moved ran while this one did
  const int others = std::min(state_.num_beats - 1, kMaxBeatsRead);
  beats_before_.resize(static_cast<size_t>(others));
  const auto other_beat = [this](int k) -> std::atomic<uint64_t>& {
    return state_.beats[static_cast<size_t>((id_ + 1 + k) % state_.num_beats)].iterations;
  };
  for (int k = 0; k < others; ++k) beats_before_[static_cast<size_t>(k)] = other_beat(k).load(std::memory_order_relaxed);
  iteration_steps_ = 0;
  const bool long_iteration = last_timed_ticks_ >= kLongIterationTicks;
  std::chrono::steady_clock::time_point wall0;
  double cpu0 = 0.0;
  if (long_iteration) {
    wall0 = std::chrono::steady_clock::now();
    cpu0 = ThreadCpuSeconds();
  }
  timer().Start(algo::Phase::kOther);
  worker.RunIteration(*this);
  timer().Stop();
  const algo::PhaseTimer::Counts ticks = timer().Take();
  uint64_t total = 0;
  for (int p = 0; p < algo::kNumPhases; ++p) total += ticks[p];
  bool ran_throughout = total < kShortKeptTicks;
  if (long_iteration) {
    const double cpu1 = ThreadCpuSeconds();
    const auto wall1 = std::chrono::steady_clock::now();
    ran_throughout = cpu1 - cpu0 >= kRanThroughout * std::chrono::duration<double>(wall1 - wall0).count();
  }
  bool corun = false;
  for (int k = 0; k < others && !corun; ++k) {
    corun = other_beat(k).load(std::memory_order_relaxed) != beats_before_[static_cast<size_t>(k)];
  }
  // the thread's clock, now and then (a system call, after the window)
  if (long_iteration || ++timed_since_publish_ >= kPublishEvery) {
    PublishThreadClock();
    timed_since_publish_ = 0;
  }
  TicksPerSecond();  // its clocks start at the first timed iteration
  last_timed_ticks_ = total;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.iterations += untimed_;  // this one and the untimed ones before it
    ++stats_.timed_iterations;
    for (int p = 0; p < algo::kNumPhases; ++p) stats_.phase_ticks[p] += ticks[p];
    if (ran_throughout) {
      ++stats_.running_iterations;
      for (int p = 0; p < algo::kNumPhases; ++p) stats_.running_phase_ticks[p] += ticks[p];
      (corun ? stats_.corun : stats_.solo).Count(total, iteration_steps_);
    }
  }
  untimed_ = 0;
  sample_every_ = std::clamp<int64_t>(static_cast<int64_t>(kSampleGapTicks / std::max<uint64_t>(total, 1)), 1,
                                      kMaxSampleEvery);
}

void WorkerLink::StartThreadClock() {
  thread_wall0_ = std::chrono::steady_clock::now();
  thread_cpu0_ = ThreadCpuSeconds();
  thread_cpu_ns_.store(0, std::memory_order_relaxed);
  thread_wall_ns_.store(0, std::memory_order_relaxed);
}

void WorkerLink::PublishThreadClock() {
  const double cpu = ThreadCpuSeconds();
  const auto wall = std::chrono::steady_clock::now();
  thread_cpu_ns_.store(static_cast<int64_t>(1e9 * (cpu - thread_cpu0_)), std::memory_order_relaxed);
  thread_wall_ns_.store(std::chrono::duration_cast<std::chrono::nanoseconds>(wall - thread_wall0_).count(),
                        std::memory_order_relaxed);
}

void WorkerLink::WaitAtPause(const std::vector<uint8_t>* state, const algo::Worker* worker) {
  const int64_t generation = state_.control.pause_generation();
  if (snapshot_generation_ != generation) {
    std::lock_guard<std::mutex> lock(spare_mu_);
    if (state != nullptr) {
      spare_.assign(state->begin(), state->end());
    } else {
      ByteWriter w(std::move(spare_));
      worker->SaveState(w);
      spare_ = w.Take();
    }
    snapshot_ = std::move(spare_);
    spare_ = {};
    snapshot_generation_ = generation;
  }
  const uint64_t t0 = algo::Ticks();
  state_.control.PauseHere();
  AddWait(algo::Ticks() - t0);
}

void WorkerLink::PauseBetweenIterations(const algo::Worker& worker) { WaitAtPause(nullptr, &worker); }

void WorkerLink::MayPause() {
  if (!pause_within_iteration_ || !state_.control.pause_requested()) return;
  const bool timing = timer().on();
  if (timing) timer().Stop();  // the wait is counted apart, for every pause
  WaitAtPause(&iteration_start_, nullptr);
  if (timing) timer().Start(algo::Phase::kOther);
}

bool WorkerLink::TakeSnapshot(int64_t generation, std::vector<uint8_t>* out) {
  if (snapshot_generation_ != generation) return false;
  *out = std::move(snapshot_);
  snapshot_ = {};
  return true;
}

void WorkerLink::ReturnSnapshotBuffer(std::vector<uint8_t>&& buffer) {
  std::lock_guard<std::mutex> lock(spare_mu_);
  spare_ = std::move(buffer);
}

void WorkerLink::SyncParams(float* dst) {
  timer().Enter(algo::Phase::kSync);
  updates_at_sync_ = state_.server.updates();
  state_.server.Sync(dst);
  timer().Enter(algo::Phase::kOther);
}

void WorkerLink::SyncAux(float* dst) {
  timer().Enter(algo::Phase::kSync);
  state_.server.SyncAux(dst);
  timer().Enter(algo::Phase::kOther);
}

bool WorkerLink::SubmitGradient(float* grad, int64_t env_steps, const algo::LossStats& stats) {
  timer().Enter(algo::Phase::kApply);
  const bool applied = Submit(grad, env_steps, stats);
  timer().Enter(algo::Phase::kOther);
  return applied;
}

bool WorkerLink::Submit(float* grad, int64_t env_steps, const algo::LossStats& stats) {
  iteration_steps_ += env_steps;
  const size_t n = state_.server.size();
  // frozen layers get no gradient: they stay bit-identical, and the clip norm is of the
  // layers that learn
  if (!frozen_.empty()) ZeroFrozen(grad, frozen_);
  const float norm = optim::ClipByGlobalNorm(grad, n, clip_norm_);
  const bool finite = std::isfinite(norm) && std::isfinite(stats.policy_loss) && std::isfinite(stats.value_loss);
  if (!finite) {
    // the update never reaches the server; the steps were still taken
    state_.nonfinite_updates.fetch_add(1, std::memory_order_relaxed);
    state_.CheckStepLimit(state_.server.AddSteps(env_steps));
    if (++consecutive_nonfinite_ >= max_nonfinite_) {
      state_.control.RecordError(Format("worker ", id_, ": ", consecutive_nonfinite_,
                                        " consecutive non-finite losses or gradients (runtime.max_nonfinite = ",
                                        max_nonfinite_, "); lower optim.lr or check the env's rewards"));
      state_.control.RequestStop(StopReason::kNonFinite);
    }
    return false;
  }
  consecutive_nonfinite_ = 0;
  // the counters first: their cache line is then fetched once, for both counters and for
  // T, the learning rate's step (the steps before this update), rather than read again
  int64_t updates_before = 0;
  const int64_t t = state_.server.AddUpdate(env_steps, &updates_before);
  state_.server.Apply(grad, state_.schedule.At(t - env_steps));
  state_.server.UpdateAux(t - env_steps, t);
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
  state_.CheckStepLimit(t);
  return true;
}

void WorkerLink::EpisodeFinished(double episode_return, int64_t length) {
  state_.EpisodeFinished(id_, episode_return, length);
}

void WorkerLink::AddWait(uint64_t ticks) {
  std::lock_guard<std::mutex> lock(mu_);
  stats_.wait_ticks += ticks;
}

IntervalStats WorkerLink::TakeStats() {
  std::lock_guard<std::mutex> lock(mu_);
  IntervalStats s = stats_;
  stats_ = {};
  return s;
}

}  // namespace asyncrl::runtime
