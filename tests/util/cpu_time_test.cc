#include "asyncrl/util/cpu_time.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "asyncrl/util/affinity.h"

namespace asyncrl {
namespace {

double RusageSeconds() {
  rusage u{};
  EXPECT_EQ(getrusage(RUSAGE_SELF, &u), 0);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Spins until the calling thread itself has used `cpu_s` CPU seconds (however long that
// takes on a busy machine); returns a value so the loop is not optimised away.
double BusyLoop(double cpu_s) {
  const double start = ThreadCpuSeconds();
  volatile double x = 1.0;
  while (ThreadCpuSeconds() - start < cpu_s) {
    for (int i = 0; i < 10000; ++i) x = x * 1.0000001 + 1e-9;
  }
  return x;
}

// A known busy loop: the thread clock and the process figure both agree with getrusage.
TEST(CpuTime, ThreadAndProcessClocksAgreeWithGetrusageOnABusyLoop) {
  const double r0 = RusageSeconds(), p0 = ProcessCpuSeconds(), t0 = ThreadCpuSeconds();
  BusyLoop(0.3);
  const double r = RusageSeconds() - r0, p = ProcessCpuSeconds() - p0, t = ThreadCpuSeconds() - t0;
  EXPECT_GE(t, 0.3);
  EXPECT_LT(t, 0.5);
  // getrusage's own resolution (the kernel's tick accounting) is a few ms
  EXPECT_NEAR(p, r, 0.01);
  EXPECT_NEAR(t, r, 0.03 + 0.05 * r);
}

// Two busy threads: the process's CPU is their sum, each thread's clock (read by another
// thread through its clock id) is its own; the meter's window counts both.
TEST(CpuTime, ProcessCpuIsTheSumOfItsThreadsAndOthersAreReadByClockId) {
  const CpuMeter meter;
  const double p0 = ProcessCpuSeconds();
  std::atomic<bool> go{false};
  std::thread a([&] {
    while (!go) {
    }
    BusyLoop(0.2);
  });
  std::thread b([&] {
    while (!go) {
    }
    BusyLoop(0.2);
  });
  const double a0 = ThreadCpuSeconds(a.native_handle());
  ASSERT_TRUE(std::isfinite(a0));
  go = true;
  a.join();
  b.join();
  const double p = ProcessCpuSeconds() - p0;
  EXPECT_GE(p, 0.4);
  EXPECT_LT(p, 0.6 + 0.5);  // the spinning before `go` counts too, at most this thread's wait
  const CpuWindow w = meter.Read();
  EXPECT_GE(w.process_cpu_s, p - 1e-3);
  EXPECT_GT(w.wall_s, 0.0);
  EXPECT_EQ(w.usable_cores, UsableCores());
  if (std::isfinite(w.other_load)) {
    EXPECT_GE(w.other_load, 0.0);
    EXPECT_LE(w.other_load, 1.0);
  }
}

TEST(CpuTime, CoreTimesCoverTheWindowOnEveryUsableCore) {
  const std::vector<int> cores = ThreadCores();
  const CoreTimes a = ReadCoreTimes(cores);
  if (a.cores == 0) GTEST_SKIP() << "no /proc/stat here";
  EXPECT_EQ(a.cores, static_cast<int>(cores.size()));
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const CoreTimes b = ReadCoreTimes(cores);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // jiffies: 10 ms granularity per core at each end
  EXPECT_NEAR(b.total_s - a.total_s, wall * static_cast<double>(cores.size()), 0.05 * cores.size() + 0.05);
  EXPECT_GE(b.busy_s, a.busy_s);
  EXPECT_LE(b.busy_s - a.busy_s, b.total_s - a.total_s + 1e-9);
}

// The thresholds: could-use is min(threads, usable cores), so 16 threads on 2 cores that
// got 1.9 core-seconds a second are not short of CPU, and 1 thread that got 0.5 is.
TEST(CpuTime, ContendedWhenOthersLoadTheCoresOrTheRunGotTooLittle) {
  CpuWindow w;
  w.wall_s = 1.0;
  w.usable_cores = 2;
  w.process_cpu_s = 1.9;
  w.other_load = 0.02;
  EXPECT_DOUBLE_EQ(w.CpuOfUsable(16), 0.95);
  EXPECT_FALSE(w.Contended(16));
  EXPECT_TRUE(w.Contended(4) == w.Contended(2));
  w.other_load = 0.2;
  EXPECT_TRUE(w.Contended(16));
  w.other_load = 0.0;
  w.process_cpu_s = 0.5;
  EXPECT_TRUE(w.Contended(1));
  w.process_cpu_s = 0.95;
  EXPECT_FALSE(w.Contended(1));
  EXPECT_TRUE(w.Contended(2));
  w.other_load = NAN;  // no /proc/stat: judged by the CPU it got alone
  EXPECT_FALSE(w.Contended(1));
}

}  // namespace
}  // namespace asyncrl
