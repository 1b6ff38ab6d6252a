#include "asyncrl/util/cpu_time.h"

#include <sched.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "asyncrl/util/affinity.h"

namespace asyncrl {
namespace {

double Seconds(const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); }
double Seconds(const timespec& t) { return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec); }

}  // namespace

double ProcessCpuSeconds() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return NAN;
  return Seconds(u.ru_utime) + Seconds(u.ru_stime);
}

double ThreadCpuSeconds() {
  timespec t{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) != 0) return NAN;
  return Seconds(t);
}

double ThreadCpuSeconds(pthread_t thread) {
  clockid_t id;
  timespec t{};
  if (pthread_getcpuclockid(thread, &id) != 0 || clock_gettime(id, &t) != 0) return NAN;
  return Seconds(t);
}

int UsableCores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return 1;
  return std::max(1, CPU_COUNT(&set));
}

CoreTimes ReadCoreTimes(const std::vector<int>& cores) {
  CoreTimes out;
  std::ifstream in("/proc/stat");
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  if (!in || tick <= 0) return out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("cpu", 0) != 0) break;  // the cpu lines come first
    std::istringstream ss(line);
    std::string name;
    ss >> name;
    const bool aggregate = name == "cpu";
    if (cores.empty() != aggregate) continue;
    if (!aggregate) {
      const int id = std::atoi(name.c_str() + 3);
      if (std::find(cores.begin(), cores.end(), id) == cores.end()) continue;
    }
    // user nice system idle iowait irq softirq steal (guest time is inside user)
    double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (double& x : v) ss >> x;
    const double idle = v[3] + v[4];
    const double busy = v[0] + v[1] + v[2] + v[5] + v[6] + v[7];
    out.busy_s += busy / tick;
    out.total_s += (busy + idle) / tick;
    ++out.cores;
  }
  return out;
}

double CpuWindow::CpuOfUsable(int threads) const {
  const double could = wall_s * static_cast<double>(std::min(std::max(threads, 1), usable_cores));
  return could > 0 ? process_cpu_s / could : NAN;
}

bool CpuWindow::Contended(int threads) const {
  const double got = CpuOfUsable(threads);
  return (std::isfinite(other_load) && other_load > kMaxOtherLoad) || (std::isfinite(got) && got < kMinCpuOfUsable);
}

CpuMeter::CpuMeter() {
  cores_ = ThreadCores();
  Restart();
}

void CpuMeter::Restart() {
  wall0_ = std::chrono::steady_clock::now();
  cpu0_ = ProcessCpuSeconds();
  times0_ = ReadCoreTimes(cores_);
}

CpuWindow CpuMeter::Read(double extra_cpu_s) const {
  CpuWindow w;
  w.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  w.process_cpu_s = ProcessCpuSeconds() - cpu0_;
  w.usable_cores = cores_.empty() ? UsableCores() : static_cast<int>(cores_.size());
  const CoreTimes now = ReadCoreTimes(cores_);
  const double total = now.total_s - times0_.total_s;
  if (now.cores == 0 || now.cores != times0_.cores || !(total > 0)) {
    w.other_load = NAN;
  } else {
    const double others = now.busy_s - times0_.busy_s - w.process_cpu_s - extra_cpu_s;
    w.other_load = std::clamp(others / total, 0.0, 1.0);
  }
  return w;
}

}  // namespace asyncrl
