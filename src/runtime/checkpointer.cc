#include "asyncrl/runtime/checkpointer.h"

#include <bit>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/disk_space.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/util/byte_io.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Ms = std::chrono::duration<double, std::milli>;

// room kept beyond the estimate: file system metadata, the `latest` file, the logs' growth
// while the checkpoint is written
constexpr uint64_t kSlackBytes = 1 << 20;
// warn once when fewer than this many more checkpoints fit
constexpr double kWarnCheckpoints = 3.0;
// seconds between two "skipping" lines
constexpr double kSkipWarningEvery = 60.0;

uint64_t RawBytes(const io::Checkpoint& c) {
  uint64_t n = 4096 + c.header.config_yaml.size();
  for (const auto& [name, bytes] : c.sections) n += name.size() + 16 + bytes.size();
  return n;
}

}  // namespace

Checkpointer::Checkpointer(const RunPlan& plan, const std::string& run_dir, RunState& state, Workers& workers,
                           Links& links, RunLogger& logger, PeriodicEval* evaluator)
    : plan_(plan),
      run_dir_(run_dir),
      dir_((fs::path(run_dir) / "checkpoints").string()),
      state_(state),
      workers_(workers),
      links_(links),
      logger_(logger),
      evaluator_(evaluator),
      params_bytes_(state.server.size() * sizeof(float), 0),
      rmsprop_bytes_(state.server.size() * sizeof(float), 0),
      aux_bytes_(plan.aux.enabled() ? state.server.size() * sizeof(float) : 0, 0),
      last_(Clock::now()) {
  ScheduleNext();
}

bool Checkpointer::Due() const {
  const io::CheckpointConfig& c = plan_.config.checkpoint;
  const bool time_due =
      c.every_seconds > 0 && std::chrono::duration<double>(Clock::now() - last_).count() >= c.every_seconds;
  const bool steps_due = next_steps_ > 0 && state_.server.global_steps() >= next_steps_;
  return time_due || steps_due;
}

void Checkpointer::ScheduleNext() {
  last_ = Clock::now();
  const int64_t every = plan_.config.checkpoint.every_steps;
  next_steps_ = every > 0 ? (state_.server.global_steps() / every + 1) * every : 0;
}

void Checkpointer::Snapshot(bool paused, io::Checkpoint& c) {
  const io::Config& config = plan_.config;
  const int threads = config.runtime.threads;
  logger_.DrainEpisodes(state_);
  c.sections.reserve(static_cast<size_t>(threads) + 5);
  c.header.config_yaml = io::ToYaml(config);
  c.header.algo = config.algo;
  c.header.env_id = config.env.id;
  c.header.model_signature = plan_.model_signature;
  c.header.num_params = state_.server.size();
  c.header.global_steps = state_.server.global_steps();
  c.header.updates = state_.server.updates();
  c.header.wall_s = state_.Elapsed();
  c.header.threads = comm_ != nullptr ? total_workers_ : threads;
  c.header.metrics_rows = logger_.metrics_rows();
  c.header.episode_rows = logger_.episode_rows();
  std::memcpy(params_bytes_.data(), state_.server.params(), params_bytes_.size());
  std::memcpy(rmsprop_bytes_.data(), state_.server.square_avg(), rmsprop_bytes_.size());
  c.sections.emplace_back("params", std::move(params_bytes_));
  c.sections.emplace_back("rmsprop", std::move(rmsprop_bytes_));
  if (plan_.aux.enabled()) {
    std::memcpy(aux_bytes_.data(), state_.server.aux(), aux_bytes_.size());
    c.sections.emplace_back(plan_.aux.name, std::move(aux_bytes_));
  }
  c.sections.emplace_back("episodes", state_.episodes.Save(state_.nonfinite_updates.load()));
  if (evaluator_ != nullptr) c.sections.emplace_back("eval", evaluator_->SaveState());
  const int64_t generation = state_.control.pause_generation();
  if (comm_ != nullptr) {
    ByteWriter w;
    w.WriteI32(TheWorld().size);
    w.WriteI32(threads);
    c.sections.emplace_back("mpi", w.Take());
  }
  first_local_worker_ = c.sections.size();
  for (int i = 0; i < threads; ++i) {
    std::vector<uint8_t> bytes;
    // a worker that had already stopped (or no pause: all stopped) is serialised here
    if (!paused || !links_[i]->TakeSnapshot(generation, &bytes)) {
      ByteWriter w;
      workers_[i]->SaveState(w);
      bytes = w.Take();
    }
    c.sections.emplace_back("worker/" + std::to_string(i), std::move(bytes));
  }
  c.header.episodes = state_.episodes.Take(nullptr).episodes;
}

uint64_t Checkpointer::Estimate(const io::Checkpoint& c) const {
  return static_cast<uint64_t>(static_cast<double>(RawBytes(c)) * last_file_ratio_) + kSlackBytes;
}

bool Checkpointer::Fits(uint64_t need, int64_t steps) {
  if (!plan_.config.checkpoint.check_free_space) return true;
  const int64_t free = io::FreeBytes(run_dir_);
  if (free < 0) return true;  // cannot tell: try
  if (static_cast<double>(free) >= static_cast<double>(need) * kWarnCheckpoints) {
    warned_short_ = false;
    return true;
  }
  if (static_cast<uint64_t>(free) >= need) {
    if (!warned_short_) {
      std::fprintf(stderr, "asyncrl: warning: %s has %s free; the next checkpoint needs %s\n", dir_.c_str(),
                   io::HumanBytes(static_cast<double>(free)).c_str(), io::HumanBytes(static_cast<double>(need)).c_str());
      warned_short_ = true;
    }
    return true;
  }
  ++totals_.skipped;
  const auto now = Clock::now();
  if (totals_.skipped == 1 || std::chrono::duration<double>(now - last_skip_warning_).count() >= kSkipWarningEvery) {
    std::fprintf(stderr,
                 "asyncrl: warning: skipping the checkpoint at %lld steps: it needs %s, %s has %s free (%d skipped "
                 "so far); %s\n",
                 static_cast<long long>(steps), io::HumanBytes(static_cast<double>(need)).c_str(), dir_.c_str(),
                 io::HumanBytes(static_cast<double>(free)).c_str(), totals_.skipped,
                 totals_.last.empty() ? "no checkpoint of this session yet"
                                      : ("the newest stays " + totals_.last).c_str());
    last_skip_warning_ = now;
  }
  return false;
}

void Checkpointer::Write(io::Checkpoint& c) {
  // the logs reach the disk before the checkpoint that counts their rows
  logger_.Sync();
  static_assert(std::endian::native == std::endian::little, "checkpoints store little-endian floats");
  io::CheckpointWriteOptions options;
  options.compression = plan_.config.checkpoint.compression;
  // on this thread: the workers keep the cores, and no compression threads come and go at
  // every checkpoint (each new thread's malloc arena grew a 30-minute soak's RSS by ~10%)
  options.threads = 1;
  totals_.last = io::WriteCheckpointFile(dir_, c, plan_.config.checkpoint.keep, options);
  ++totals_.written;
  std::error_code ec;
  const auto file = fs::file_size(totals_.last, ec);
  if (!ec && file > 0) last_file_ratio_ = static_cast<double>(file) / static_cast<double>(RawBytes(c));
}

void Checkpointer::Periodic() {
  const auto t0 = Clock::now();
  state_.control.PauseAll();
  Sections remote;
  if (comm_ != nullptr) {
    std::string why;
    if (!comm_->Gather(false, state_.control.pause_generation(), &remote, &why)) {
      comm_->Release();
      state_.control.ReleaseAll();
      std::fprintf(stderr, "asyncrl: warning: checkpoint skipped: %s\n", why.c_str());
      ++totals_.skipped;
      ScheduleNext();
      return;
    }
  }
  const auto t_paused = Clock::now();
  io::Checkpoint c;
  try {
    Snapshot(true, c);
  } catch (...) {
    if (comm_ != nullptr) comm_->Release();
    state_.control.ReleaseAll();
    throw;
  }
  if (comm_ != nullptr) comm_->Release();
  for (auto& section : remote) c.sections.push_back(std::move(section));
  // the snapshot is complete: from here the workers may go on (the time the OS then takes
  // to run the woken threads, and to come back to this one, is not part of the pause)
  const auto t_released = Clock::now();
  state_.control.ReleaseAll();
  totals_.max_pause_ms = std::max(totals_.max_pause_ms, Ms(t_released - t0).count());
  totals_.max_pause_wait_ms = std::max(totals_.max_pause_wait_ms, Ms(t_paused - t0).count());
  totals_.max_pause_copy_ms = std::max(totals_.max_pause_copy_ms, Ms(t_released - t_paused).count());
  if (Fits(Estimate(c), c.header.global_steps)) Write(c);
  // take the buffers back for the next snapshot
  params_bytes_ = std::move(c.sections[0].second);
  rmsprop_bytes_ = std::move(c.sections[1].second);
  if (plan_.aux.enabled()) aux_bytes_ = std::move(c.sections[2].second);
  const size_t first_worker = first_local_worker_;
  for (size_t i = first_worker; i < first_worker + static_cast<size_t>(plan_.config.runtime.threads); ++i) {
    links_[i - first_worker]->ReturnSnapshotBuffer(std::move(c.sections[i].second));
  }
  ScheduleNext();
}

void Checkpointer::Final() {
  Sections remote;
  if (comm_ != nullptr) {
    std::string why;
    if (!comm_->Gather(true, 0, &remote, &why)) {
      std::fprintf(stderr, "asyncrl: the final checkpoint is not written (%s); the newest complete one stays%s%s\n",
                   why.c_str(), totals_.last.empty() ? "" : ": ", totals_.last.c_str());
      return;
    }
  }
  io::Checkpoint c;
  Snapshot(false, c);
  for (auto& section : remote) c.sections.push_back(std::move(section));
  Write(c);
}

void Checkpointer::CheckSpaceAtStart() {
  if (!plan_.config.checkpoint.check_free_space) return;
  // what is known before the replays fill: the parameters, statistics and aux network
  const uint64_t known = (2 + (plan_.aux.enabled() ? 1 : 0)) * state_.server.size() * sizeof(float) + kSlackBytes;
  const int64_t free = io::FreeBytes(run_dir_);
  if (free >= 0 && static_cast<double>(free) < static_cast<double>(known) * kWarnCheckpoints) {
    std::fprintf(stderr, "asyncrl: warning: %s has %s free; a checkpoint needs at least %s (more with replays)\n",
                 dir_.c_str(), io::HumanBytes(static_cast<double>(free)).c_str(),
                 io::HumanBytes(static_cast<double>(known)).c_str());
    warned_short_ = true;
  }
}

}  // namespace asyncrl::runtime
