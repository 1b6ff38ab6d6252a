#include "asyncrl/runtime/run_logger.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/runtime/trainer.h"
#include "runtime/runtime_test_util.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

std::string Joined(const std::vector<std::string>& h) {
  std::string s;
  for (size_t i = 0; i < h.size(); ++i) s += (i ? "," : "") + h[i];
  return s;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// The CPU-time columns (issue 25) come after every older column, so a reader of the older
// file finds its columns where they were; a file with an older header is recognised as
// such (a resumed run keeps writing it).
TEST(MetricsHeader, CpuColumnsComeLastAndOlderHeadersAreRecognised) {
  const auto& legacy = LegacyMetricsHeader();
  const auto& interval = IntervalMetricsHeader();
  const auto& now = MetricsHeader();
  ASSERT_EQ(now.size(), interval.size() + 13);
  EXPECT_TRUE(std::equal(legacy.begin(), legacy.end(), interval.begin()));
  EXPECT_TRUE(std::equal(interval.begin(), interval.end(), now.begin()));
  EXPECT_EQ(now[interval.size()], "process_cpu_s");
  EXPECT_EQ(now[interval.size() + 4], "steps_per_cpu_s");
  EXPECT_EQ(now.back(), "cpu_share_other");
  const std::string dir = test_util::TempRunDir("metrics-header");
  fs::create_directories(dir);
  for (const auto* h : {&legacy, &interval, &now}) {
    const std::string path = (fs::path(dir) / "metrics.csv").string();
    std::ofstream(path) << Joined(*h) << "\n";
    EXPECT_EQ(&MetricsHeaderOf(path), h) << h->size();
  }
  fs::remove_all(dir);
}

// A short training writes the CPU-time columns per interval: the process's CPU seconds, the
// share of what it could use, steps per worker CPU second; finite and positive.
TEST(MetricsHeader, ATrainingRunWritesTheCpuColumnsPerInterval) {
  io::Config c;
  c.env.id = "CartPole-v1";
  c.model.hidden = {16};
  c.runtime.threads = 2;
  c.runtime.max_seconds = 0.8;
  c.runtime.log_every_s = 0.2;
  const std::string dir = test_util::TempRunDir("metrics-cpu");
  const TrainResult r = Train(c, test_util::Quiet(dir));
  EXPECT_GT(r.process_cpu_s, 0.0);
  EXPECT_TRUE(std::isfinite(r.steps_per_cpu_s));
  std::ifstream in(fs::path(dir) / "metrics.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = Split(line);
  ASSERT_EQ(header, MetricsHeader());
  const auto col = [&](const char* name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  int rows = 0, measured = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> row = Split(line);
    ASSERT_EQ(row.size(), header.size()) << line;
    ++rows;
    const double cpu = std::stod(row[col("process_cpu_s")]);
    const double of_usable = std::stod(row[col("cpu_of_usable")]);
    const double per_cpu = std::stod(row[col("steps_per_cpu_s")]);
    EXPECT_GE(cpu, 0.0);
    if (std::isfinite(per_cpu) && per_cpu > 0 && of_usable > 0) ++measured;
  }
  EXPECT_GE(rows, 2);
  EXPECT_GE(measured, 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::runtime
