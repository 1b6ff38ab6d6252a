#include "asyncrl/runtime/run_state.h"

#include <algorithm>

#include <algorithm>

#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {

const char* StopName(StopReason r) {
  switch (r) {
    case StopReason::kNone: return "none";
    case StopReason::kMaxSteps: return "max_steps";
    case StopReason::kMaxSeconds: return "max_seconds";
    case StopReason::kTarget: return "target_return";
    case StopReason::kSignal: return "signal";
    case StopReason::kNonFinite: return "nonfinite";
    case StopReason::kError: return "error";
    case StopReason::kCallback: return "callback";
  }
  return "none";
}

void RunControl::RequestStop(StopReason r) {
  int expected = 0;
  if (stop_.compare_exchange_strong(expected, static_cast<int>(r), std::memory_order_relaxed)) {
    std::lock_guard<std::mutex> lock(pause_mu_);
    pause_main_cv_.notify_all();
  }
}

void RunControl::RecordError(const std::string& message) {
  std::lock_guard<std::mutex> lock(error_mu_);
  if (error_.empty()) error_ = message;
}

std::string RunControl::error() {
  std::lock_guard<std::mutex> lock(error_mu_);
  return error_;
}

void RunControl::PauseHere() {
  std::unique_lock<std::mutex> lock(pause_mu_);
  ++paused_;
  pause_main_cv_.notify_all();
  pause_worker_cv_.wait(lock, [this] { return !pause_requested_.load(std::memory_order_relaxed); });
  --paused_;
}

void RunControl::WorkerExited() {
  std::lock_guard<std::mutex> lock(pause_mu_);
  --active_;
  pause_main_cv_.notify_all();
}

void RunControl::PauseAll() {
  std::unique_lock<std::mutex> lock(pause_mu_);
  pause_generation_.fetch_add(1, std::memory_order_release);
  pause_requested_.store(true, std::memory_order_release);
  pause_main_cv_.wait(lock, [this] { return paused_ >= active_; });
}

void RunControl::ReleaseAll() {
  {
    std::lock_guard<std::mutex> lock(pause_mu_);
    pause_requested_.store(false, std::memory_order_release);
  }
  pause_worker_cv_.notify_all();
}

void EpisodeBook::Finished(int worker, double ret, int64_t length, int64_t steps, double wall_s, int rank) {
  std::lock_guard<std::mutex> lock(mu_);
  pending_.push_back({wall_s, steps, worker, ret, length, rank});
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
      solved_at_s_ = wall_s;
      solved_at_steps_ = steps;
    }
  }
  if (solved_ && stop_on_target_) control_.RequestStop(StopReason::kTarget);
}

EpisodeBook::Snapshot EpisodeBook::Take(std::vector<EpisodeRow>* drain) {
  std::lock_guard<std::mutex> lock(mu_);
  Snapshot s;
  s.episodes = episodes_;
  if (!last100_.empty()) s.mean100 = sum100_ / static_cast<double>(last100_.size());
  s.best100 = best100_;
  s.solved = solved_;
  s.solved_at_s = solved_at_s_;
  s.solved_at_steps = solved_at_steps_;
  if (drain != nullptr) {
    drain->clear();
    drain->swap(pending_);
  }
  return s;
}

bool EpisodeBook::solved() {
  std::lock_guard<std::mutex> lock(mu_);
  return solved_;
}

std::vector<uint8_t> EpisodeBook::Save(int64_t nonfinite_updates) {
  std::lock_guard<std::mutex> lock(mu_);
  ByteWriter w;
  w.WriteI64(episodes_);
  w.WriteU64(last100_.size());
  for (double r : last100_) w.WriteF64(r);
  w.WriteF64(sum100_);
  w.WriteF64(best100_);
  w.WriteBool(solved_);
  w.WriteF64(solved_at_s_);
  w.WriteI64(solved_at_steps_);
  w.WriteI64(nonfinite_updates);
  return w.Take();
}

int64_t EpisodeBook::Restore(std::span<const uint8_t> bytes, const std::string& what) {
  ByteReader r(bytes, what + " (episodes)");
  std::lock_guard<std::mutex> lock(mu_);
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
  const int64_t nonfinite = r.ReadI64();
  r.ExpectEnd();
  return nonfinite;
}

RunState::RunState(const io::Config& config, size_t num_params, double wall_offset)
    : num_beats(std::max(config.runtime.threads, 1)),
      beats(std::make_unique<Beat[]>(static_cast<size_t>(num_beats))),
      server(num_params, {static_cast<float>(config.optim.rms_decay), static_cast<float>(config.optim.rms_eps)}),
      schedule(optim::LrSchedule::Parse(config.optim.lr_schedule), config.optim.lr, config.optim.lr_anneal_steps,
               config.optim.lr_warmup_steps),
      control(config.runtime.threads),
      episodes(config.runtime.target_return, config.runtime.stop_on_target, control),
      start_(Clock::now()),
      wall_offset_(wall_offset),
      max_steps_(config.runtime.max_steps) {}

}  // namespace asyncrl::runtime
