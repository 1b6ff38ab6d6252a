// CPU-time accounting (issue 25): how much CPU this process and its threads got, and how
// busy the rest of the machine was, over a window of wall time. A thread-scaling figure is
// the runtime's only when the run got the CPU it could use and nothing else competed for
// it; these figures say whether that held. Linux: getrusage, thread CPU clocks,
// sched_getaffinity and /proc/stat. Usable by any part (runtime, MPI, Python).
#pragma once

#include <pthread.h>

#include <chrono>
#include <vector>

namespace asyncrl {

// This process's CPU seconds so far, user + system, all threads (getrusage RUSAGE_SELF).
double ProcessCpuSeconds();
// The calling thread's CPU seconds so far (CLOCK_THREAD_CPUTIME_ID). A system call: about
// 1.4 us on this VM, so not for every phase change of a hot loop.
double ThreadCpuSeconds();
// Another live thread's CPU seconds (pthread_getcpuclockid); NaN if it cannot be read.
double ThreadCpuSeconds(pthread_t thread);
// The cores the calling thread may run on (sched_getaffinity), at least 1.
int UsableCores();

// Cumulative CPU time of a set of cores from /proc/stat, in seconds.
struct CoreTimes {
  double busy_s = 0.0;   // user, nice, system, irq, softirq, steal (another VM's time is lost to us too)
  double total_s = 0.0;  // busy + idle + iowait
  int cores = 0;         // how many of the requested cores /proc/stat had a line for
};
// The cores in `cores` (empty: the whole machine, the aggregate line); cores == 0 if
// /proc/stat cannot be read.
CoreTimes ReadCoreTimes(const std::vector<int>& cores);

// The thresholds of a disturbed measurement: other processes used more than kMaxOtherLoad
// of the usable cores' time, or the process got less than kMinCpuOfUsable of the CPU its
// threads could use, min(threads, usable cores) x wall.
inline constexpr double kMaxOtherLoad = 0.10;
inline constexpr double kMinCpuOfUsable = 0.90;

// The figures of one window.
struct CpuWindow {
  double wall_s = 0.0;
  double process_cpu_s = 0.0;
  int usable_cores = 1;
  // of the usable cores' time, the share other processes used: (busy - this process's CPU)
  // / total, clamped to [0, 1]; NaN without /proc/stat
  double other_load = 0.0;

  // process CPU / (wall x min(threads, usable cores)); NaN for an empty window
  double CpuOfUsable(int threads) const;
  // other_load > kMaxOtherLoad or CpuOfUsable(threads) < kMinCpuOfUsable
  bool Contended(int threads) const;
};

// A window that starts at construction (or Restart) and is read at any time after; Read
// does not restart it. Measures the cores the constructing thread may use.
class CpuMeter {
 public:
  CpuMeter();
  void Restart();
  // the figures since the start; with `extra_cpu_s`, CPU seconds of other processes that
  // belong to the measurement (children it started) are not counted as other load
  CpuWindow Read(double extra_cpu_s = 0.0) const;

 private:
  std::vector<int> cores_;
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_ = 0.0;
  CoreTimes times0_;
};

}  // namespace asyncrl
