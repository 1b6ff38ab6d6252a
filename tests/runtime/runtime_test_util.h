// What the runtime tests share: fresh run directories, quiet train and resume options,
// episodes.csv without its wall-clock column, and the stop-and-resume exactness check that
// every algorithm's checkpoint must pass.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/trainer.h"

namespace asyncrl::runtime::test_util {

// An empty path under the temp folder, unique to this process and name.
inline std::string TempRunDir(const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / ("asyncrl-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p.string();
}

inline TrainOptions Quiet(const std::string& dir) {
  TrainOptions o;
  o.run_dir = dir;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  return o;
}

inline ResumeOptions QuietResume(const std::string& dir, std::optional<int64_t> max_steps = std::nullopt) {
  ResumeOptions o;
  o.run_dir = dir;
  o.max_steps = max_steps;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  return o;
}

// episodes.csv rows (header included) without the wall-clock column
inline std::vector<std::string> EpisodeRows(const std::string& dir) {
  std::ifstream in(std::filesystem::path(dir) / "episodes.csv");
  std::vector<std::string> rows;
  std::string line;
  while (std::getline(in, line)) rows.push_back(line.substr(line.find(',') + 1));
  return rows;
}

// The design's promise, for a one-thread config: training to n in one go, and training to
// n/2, stopping and resuming to n, give the same parameters, counters and episodes.
inline void ExpectStopAndResumeIsTheSameRun(const io::Config& config, int64_t n, const std::string& name) {
  const std::string once = TempRunDir(name + "-once"), split = TempRunDir(name + "-split");
  io::Config full = config, half = config;
  full.runtime.max_steps = n;
  half.runtime.max_steps = n / 2;
  full.runtime.episode_log = half.runtime.episode_log = "all";  // compared row for row
  const TrainResult a = Train(full, Quiet(once));
  const TrainResult h = Train(half, Quiet(split));
  ASSERT_EQ(h.stop_reason, "max_steps");
  ASSERT_NE(h.params_sha256, a.params_sha256);
  const TrainResult b = Resume(QuietResume(split, n));
  EXPECT_EQ(b.stop_reason, "max_steps");
  EXPECT_EQ(b.global_steps, a.global_steps);
  EXPECT_EQ(b.updates, a.updates);
  EXPECT_EQ(b.episodes, a.episodes);
  EXPECT_EQ(b.params_sha256, a.params_sha256);
  const std::vector<std::string> rows_a = EpisodeRows(once), rows_b = EpisodeRows(split);
  EXPECT_EQ(rows_a.size(), static_cast<size_t>(a.episodes) + 1);
  EXPECT_EQ(rows_a, rows_b);
  std::filesystem::remove_all(once);
  std::filesystem::remove_all(split);
}

}  // namespace asyncrl::runtime::test_util
