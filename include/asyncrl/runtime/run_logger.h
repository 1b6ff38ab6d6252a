// The run's logs: a metrics.csv row per log interval, the episodes.csv rows, and the
// console status line. Episode rows are written every episode or, beyond
// runtime.episode_log_rate rows per second, as a uniform sample (runtime.episode_log);
// metrics.csv keeps exact statistics of every episode of its interval either way.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/console.h"
#include "asyncrl/runtime/run_state.h"
#include "asyncrl/runtime/worker_link.h"
#include "asyncrl/util/cpu_time.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::runtime {

// metrics.csv's columns (the interval_* ones since asyncrl 0.1 wave 2, the CPU-time ones
// after them since issue 25; a run whose file has an older header keeps writing that one
// when resumed)
const std::vector<std::string>& MetricsHeader();
const std::vector<std::string>& LegacyMetricsHeader();
// the header before the CPU-time columns: the legacy one and the interval_* columns
const std::vector<std::string>& IntervalMetricsHeader();
const std::vector<std::string>& EpisodesHeader();
// episodes.csv of a run of several MPI ranks: EpisodesHeader() and a `rank` column at the end
const std::vector<std::string>& EpisodesHeaderWithRank();
// The header episodes.csv at path has: with the rank column if its first line is that one,
// else EpisodesHeader() (for TruncateCsv to check)
const std::vector<std::string>& EpisodesHeaderOf(const std::string& path);
// The header metrics.csv at path has: the legacy one if its first line is that, else the
// current one (a missing or different file: the current one, for TruncateCsv to reject).
const std::vector<std::string>& MetricsHeaderOf(const std::string& path);

// Statistics of the returns and lengths of a set of episodes (exact; quantiles by
// nearest rank: the smallest value with at least q of the set at or below it).
struct EpisodeStats {
  int64_t count = 0;
  double return_mean = NAN, return_min = NAN, return_max = NAN;
  double return_p10 = NAN, return_p50 = NAN, return_p90 = NAN;
  double length_mean = NAN;
};
// reorders returns
EpisodeStats Summarise(std::vector<double>& returns, double length_sum);

// Chooses which of the episodes finished since the last call go to episodes.csv: all, none,
// or (auto) the first 10,000 of the session and then all while they come at most `rate`
// per second, else a uniform sample of exactly as many as the rate allows (a token bucket,
// so a burst after a quiet second is kept whole), drawn without replacement in their
// order (selection sampling).
class EpisodeSampler {
 public:
  EpisodeSampler(const std::string& mode, double rate, uint64_t seed);
  // which of n rows to keep, given the seconds since the previous call
  const std::vector<bool>& Choose(size_t n, double dt);

 private:
  enum class Mode { kAll, kNone, kAuto } mode_;
  double rate_;
  double budget_;
  Rng rng_;
  std::vector<bool> keep_;
};

class RunLogger {
 public:
  // resume: metrics_rows and episode_rows are the rows the files keep (cut back to the
  // checkpoint's); the files are appended to
  RunLogger(const io::Config& config, const std::string& run_dir, StatusLine::Mode console, bool resume,
            int64_t metrics_rows, int64_t episode_rows, double wall_now, int64_t steps_now, int64_t updates_now,
            bool rank_column = false);

  // Rank 0 of several: the other ranks' statistics join every interval's (metrics.csv
  // aggregates all ranks), and the status line shows the ranks.
  void SetRemote(int ranks, std::function<IntervalStats()> remote_stats) {
    ranks_ = ranks;
    remote_stats_ = std::move(remote_stats);
  }

  // Drains the finished episodes into episodes.csv (and the interval's statistics).
  EpisodeBook::Snapshot DrainEpisodes(RunState& state);
  // One metrics.csv row for the interval since the last one (and the status line);
  // final_row: written even if the interval is empty.
  void LogInterval(RunState& state, std::vector<std::unique_ptr<WorkerLink>>& links, bool final_row);
  void FinishConsole() { status_.Finish(); }
  // Starts the CPU-time columns' first interval (as the workers start).
  void StartCpuClock();
  // sees every metrics.csv row once written (TrainOptions::on_metrics_row)
  void SetRowSink(std::function<void(const std::vector<std::string>&, const std::vector<std::string>&)> sink) {
    row_sink_ = std::move(sink);
  }
  // flush and fsync both files: their rows survive a crash before the checkpoint that
  // counts them
  void Sync();

  int64_t metrics_rows() const { return metrics_rows_; }
  int64_t episode_rows() const { return episode_rows_base_ + episodes_.rows(); }
  // this session's sum of every interval, for summary.json
  const IntervalStats& session_stats() const { return session_stats_; }

 private:
  const io::Config& config_;
  const std::vector<std::string>& metrics_header_;  // the file's (older runs: fewer columns)
  io::CsvWriter metrics_;
  io::CsvWriter episodes_;
  StatusLine status_;
  EpisodeSampler sampler_;
  int64_t metrics_rows_;
  const int64_t episode_rows_base_;
  double last_wall_, last_drain_wall_;
  int64_t last_steps_, last_updates_;
  std::vector<EpisodeRow> rows_;           // drained, reused
  std::vector<double> interval_returns_;   // every episode of the interval
  double interval_length_sum_ = 0.0;
  IntervalStats session_stats_;
  CpuMeter interval_cpu_;           // the CPU-time columns' interval
  double last_worker_cpu_s_ = 0.0;  // the worker threads' CPU at the last row
  std::function<void(const std::vector<std::string>&, const std::vector<std::string>&)> row_sink_;
  const bool rank_column_;
  int ranks_ = 1;
  std::function<IntervalStats()> remote_stats_;
};

}  // namespace asyncrl::runtime
