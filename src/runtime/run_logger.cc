#include "asyncrl/runtime/run_logger.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "asyncrl/algo/phase.h"
#include "asyncrl/runtime/factory.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

// episodes.csv keeps the first kInitialRows episodes of a session whole (a short run's
// file is complete, as plot_run.py draws up to 10,000 episodes one by one), then at most
// two seconds' worth of rows from one burst
constexpr double kInitialRows = 10000.0;
constexpr double kBurstSeconds = 2.0;

std::string Joined(const std::vector<std::string>& header) {
  std::string s;
  for (size_t i = 0; i < header.size(); ++i) s += (i ? "," : "") + header[i];
  return s;
}

double NearestRank(const std::vector<double>& sorted, double q) {
  const size_t n = sorted.size();
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(n)));
  return sorted[std::clamp<size_t>(rank, 1, n) - 1];
}

}  // namespace

const std::vector<std::string>& LegacyMetricsHeader() {
  static const std::vector<std::string> kHeader = {
      "wall_s",        "global_steps",   "updates",       "episodes",    "mean_return_100", "steps_per_s",
      "policy_loss",   "value_loss",     "entropy",       "grad_norm",   "lr",              "nonfinite_updates",
      "updates_per_s", "staleness_mean", "staleness_p95", "share_env",   "share_forward",   "share_backward",
      "share_apply",   "share_sync",     "share_replay",  "share_wait",  "share_other"};
  return kHeader;
}

const std::vector<std::string>& IntervalMetricsHeader() {
  static const std::vector<std::string> kHeader = [] {
    std::vector<std::string> h = LegacyMetricsHeader();
    for (const char* c : {"interval_episodes", "interval_return_mean", "interval_return_min", "interval_return_max",
                          "interval_return_p10", "interval_return_p50", "interval_return_p90",
                          "interval_length_mean"}) {
      h.emplace_back(c);
    }
    return h;
  }();
  return kHeader;
}

// the CPU-time columns (issue 25), per interval: the process's CPU seconds, their share of
// what its threads could use, the other processes' share of the usable cores, the worker
// threads' CPU seconds, env steps per worker CPU second, the phase shares of CPU time
const std::vector<std::string>& MetricsHeader() {
  static const std::vector<std::string> kHeader = [] {
    std::vector<std::string> h = IntervalMetricsHeader();
    for (const char* c : {"process_cpu_s", "cpu_of_usable", "other_load", "worker_cpu_s", "steps_per_cpu_s"}) {
      h.emplace_back(c);
    }
    for (int p = 0; p < algo::kNumPhases; ++p) {
      h.push_back(std::string("cpu_share_") + algo::PhaseName(static_cast<algo::Phase>(p)));
    }
    return h;
  }();
  return kHeader;
}

const std::vector<std::string>& EpisodesHeader() {
  static const std::vector<std::string> kHeader = {"wall_s", "global_steps", "worker", "return", "length"};
  return kHeader;
}

const std::vector<std::string>& EpisodesHeaderWithRank() {
  static const std::vector<std::string> kHeader = [] {
    std::vector<std::string> h = EpisodesHeader();
    h.emplace_back("rank");
    return h;
  }();
  return kHeader;
}

const std::vector<std::string>& EpisodesHeaderOf(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  if (in && std::getline(in, first) && first == Joined(EpisodesHeaderWithRank())) return EpisodesHeaderWithRank();
  return EpisodesHeader();
}

const std::vector<std::string>& MetricsHeaderOf(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  if (in && std::getline(in, first)) {
    if (first == Joined(LegacyMetricsHeader())) return LegacyMetricsHeader();
    if (first == Joined(IntervalMetricsHeader())) return IntervalMetricsHeader();
  }
  return MetricsHeader();
}

EpisodeStats Summarise(std::vector<double>& returns, double length_sum) {
  EpisodeStats s;
  s.count = static_cast<int64_t>(returns.size());
  if (returns.empty()) return s;
  std::sort(returns.begin(), returns.end());
  double sum = 0.0;
  for (double r : returns) sum += r;
  const double n = static_cast<double>(returns.size());
  s.return_mean = sum / n;
  s.return_min = returns.front();
  s.return_max = returns.back();
  s.return_p10 = NearestRank(returns, 0.10);
  s.return_p50 = NearestRank(returns, 0.50);
  s.return_p90 = NearestRank(returns, 0.90);
  s.length_mean = length_sum / n;
  return s;
}

EpisodeSampler::EpisodeSampler(const std::string& mode, double rate, uint64_t seed)
    : mode_(mode == "all" ? Mode::kAll : mode == "none" ? Mode::kNone : Mode::kAuto),
      rate_(rate),
      budget_(kInitialRows),
      rng_(seed) {}

const std::vector<bool>& EpisodeSampler::Choose(size_t n, double dt) {
  keep_.assign(n, mode_ == Mode::kAll);
  if (mode_ != Mode::kAuto || n == 0) return keep_;
  const double cap = rate_ * kBurstSeconds;
  if (budget_ < cap) budget_ = std::min(budget_ + rate_ * std::max(dt, 0.0), cap);
  const size_t k = std::min(n, static_cast<size_t>(budget_));
  budget_ -= static_cast<double>(k);
  if (k == n) {
    keep_.assign(n, true);
    return keep_;
  }
  // selection sampling (Knuth, TAOCP 3.4.2, Algorithm S): each row is kept with
  // probability (still needed) / (still left), so every k-subset is equally likely
  size_t needed = k;
  for (size_t i = 0; i < n && needed > 0; ++i) {
    if (rng_.Uniform() * static_cast<double>(n - i) < static_cast<double>(needed)) {
      keep_[i] = true;
      --needed;
    }
  }
  return keep_;
}

RunLogger::RunLogger(const io::Config& config, const std::string& run_dir, StatusLine::Mode console, bool resume,
                     int64_t metrics_rows, int64_t episode_rows, double wall_now, int64_t steps_now,
                     int64_t updates_now, bool rank_column)
    : config_(config),
      metrics_header_(resume ? MetricsHeaderOf((fs::path(run_dir) / "metrics.csv").string()) : MetricsHeader()),
      metrics_((fs::path(run_dir) / "metrics.csv").string(), metrics_header_, resume),
      episodes_((fs::path(run_dir) / "episodes.csv").string(), rank_column ? EpisodesHeaderWithRank() : EpisodesHeader(),
                resume),
      status_(console),
      sampler_(config.runtime.episode_log, config.runtime.episode_log_rate,
               DeriveSeed(config.runtime.seed, kStreamEpisodeLog)),
      metrics_rows_(metrics_rows),
      episode_rows_base_(episode_rows),
      last_wall_(wall_now),
      last_drain_wall_(wall_now),
      last_steps_(steps_now),
      last_updates_(updates_now),
      rank_column_(rank_column) {}

void RunLogger::StartCpuClock() {
  interval_cpu_.Restart();
  last_worker_cpu_s_ = 0.0;
}

EpisodeBook::Snapshot RunLogger::DrainEpisodes(RunState& state) {
  const double wall = state.Elapsed();
  const EpisodeBook::Snapshot ep = state.episodes.Take(&rows_);
  const std::vector<bool>& keep = sampler_.Choose(rows_.size(), wall - last_drain_wall_);
  last_drain_wall_ = wall;
  for (size_t i = 0; i < rows_.size(); ++i) {
    const EpisodeRow& r = rows_[i];
    interval_returns_.push_back(r.ret);
    interval_length_sum_ += static_cast<double>(r.length);
    if (!keep[i]) continue;
    if (rank_column_) {
      episodes_.Row({io::FormatDouble(r.wall_s), std::to_string(r.global_steps), std::to_string(r.worker),
                     io::FormatDouble(r.ret), std::to_string(r.length), std::to_string(r.rank)});
      continue;
    }
    episodes_.Row({io::FormatDouble(r.wall_s), std::to_string(r.global_steps), std::to_string(r.worker),
                   io::FormatDouble(r.ret), std::to_string(r.length)});
  }
  episodes_.Flush();
  return ep;
}

void RunLogger::LogInterval(RunState& state, std::vector<std::unique_ptr<WorkerLink>>& links, bool final_row) {
  const double wall = state.Elapsed();
  const int64_t steps = state.server.global_steps();
  const int64_t updates = state.server.updates();
  const EpisodeBook::Snapshot ep = DrainEpisodes(state);
  IntervalStats sum;
  for (auto& link : links) sum.Add(link->TakeStats());
  if (remote_stats_) sum.Add(remote_stats_());
  const double dt = wall - last_wall_;
  const double rate = dt > 0 ? static_cast<double>(steps - last_steps_) / dt : 0.0;
  const double n = std::max<double>(1.0, static_cast<double>(sum.samples));
  const float lr = state.schedule.At(steps);
  session_stats_.Add(sum);
  // the CPU-time figures of the interval (issue 25)
  const CpuWindow cpu = interval_cpu_.Read();
  interval_cpu_.Restart();
  double worker_cpu = 0.0;
  for (auto& link : links) worker_cpu += link->thread_cpu_s();
  const double interval_worker_cpu = worker_cpu - last_worker_cpu_s_;
  last_worker_cpu_s_ = worker_cpu;
  const int threads = config_.runtime.threads;
  if (dt > 1e-3 || final_row) {
    const EpisodeStats es = Summarise(interval_returns_, interval_length_sum_);
    interval_returns_.clear();
    interval_length_sum_ = 0.0;
    std::vector<std::string> row = {
        io::FormatDouble(wall), std::to_string(steps), std::to_string(updates), std::to_string(ep.episodes),
        io::FormatDouble(ep.mean100), io::FormatDouble(rate), io::FormatDouble(sum.policy_loss / n),
        io::FormatDouble(sum.value_loss / n), io::FormatDouble(sum.entropy / n),
        io::FormatDouble(sum.updates > 0 ? sum.grad_norm / static_cast<double>(sum.updates) : NAN),
        io::FormatDouble(lr), std::to_string(state.nonfinite_updates.load()),
        io::FormatDouble(dt > 0 ? static_cast<double>(updates - last_updates_) / dt : 0.0),
        io::FormatDouble(sum.StalenessMean()), io::FormatDouble(sum.StalenessQuantile(0.95))};
    for (double share : sum.Shares()) row.push_back(io::FormatDouble(share));
    for (double v : {static_cast<double>(es.count), es.return_mean, es.return_min, es.return_max, es.return_p10,
                     es.return_p50, es.return_p90, es.length_mean}) {
      row.push_back(io::FormatDouble(v));
    }
    for (double v : {cpu.process_cpu_s, cpu.CpuOfUsable(threads), cpu.other_load, interval_worker_cpu,
                     interval_worker_cpu > 0 ? static_cast<double>(steps - last_steps_) / interval_worker_cpu : NAN}) {
      row.push_back(io::FormatDouble(v));
    }
    for (double share : sum.CpuShares()) row.push_back(io::FormatDouble(share));
    row.resize(metrics_header_.size());
    metrics_.Row(row);
    metrics_.Flush();
    ++metrics_rows_;
    if (row_sink_) row_sink_(metrics_header_, row);
  }
  StatusLine::Figures f;
  f.wall_s = wall;
  f.global_steps = steps;
  f.steps_per_s = rate;
  f.episodes = ep.episodes;
  f.mean100 = ep.mean100;
  f.target = config_.runtime.target_return;
  f.lr = lr;
  f.max_steps = config_.runtime.max_steps;
  f.max_seconds = config_.runtime.max_seconds;
  f.cpu_of_usable = cpu.CpuOfUsable(threads);
  f.could_use_cores = std::min(threads, cpu.usable_cores);
  f.other_load = cpu.other_load;
  f.ranks = ranks_;
  status_.Show(f);
  last_wall_ = wall;
  last_steps_ = steps;
  last_updates_ = updates;
}

void RunLogger::Sync() {
  episodes_.Sync();
  metrics_.Sync();
}

}  // namespace asyncrl::runtime
