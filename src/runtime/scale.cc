#include "asyncrl/runtime/scale.h"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "asyncrl/algo/phase.h"
#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/python.h"
#include "asyncrl/util/affinity.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/sha256.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string m = line.substr(colon + 1);
        m.erase(0, m.find_first_not_of(' '));
        return m;
      }
    }
  }
  return "unknown";
}

std::string UtcNow(const char* format) {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, format, &tm);
  return buf;
}

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string Millions(double v) { return std::isfinite(v) ? Fixed(v / 1e6, 3) + "M" : "-"; }

// Restricts the calling thread to one core while in scope; the threads it starts (a
// trainer's workers and logger) inherit that, so a whole run stays on the core.
class OnCore {
 public:
  explicit OnCore(int core) {
    CPU_ZERO(&saved_);
    saved_ok_ = pthread_getaffinity_np(pthread_self(), sizeof(saved_), &saved_) == 0;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(core, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof(one), &one) != 0) {
      throw std::runtime_error("asyncrl scale: cannot pin to core " + std::to_string(core));
    }
  }
  ~OnCore() {
    if (saved_ok_) pthread_setaffinity_np(pthread_self(), sizeof(saved_), &saved_);
  }
  OnCore(const OnCore&) = delete;
  OnCore& operator=(const OnCore&) = delete;

 private:
  cpu_set_t saved_;
  bool saved_ok_ = false;
};

}  // namespace

std::vector<int> ParseThreadList(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto bad = [&] {
      return InputError("--threads: '" + item + "' is not a thread count (a positive integer up to 1024) in '" +
                        text + "'");
    };
    if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos || item.size() > 4) throw bad();
    const int n = std::stoi(item);
    if (n < 1 || n > 1024) throw bad();
    out.push_back(n);
  }
  if (out.empty() || text.back() == ',') throw InputError("--threads: expected a list like 1,2,4,8,16, got '" + text + "'");
  return out;
}

namespace {

// The overrides every run of the study shares, checked before anything is created.
std::vector<std::string> BaseOverrides(const ScaleOptions& options) {
  if (options.threads.empty()) throw InputError("--threads: no thread counts");
  if (!(options.seconds > 0)) throw InputError("--seconds must be > 0, got " + io::FormatDouble(options.seconds));
  if (options.seeds < 1 || options.seeds > 1000) throw InputError("--seeds must be in [1, 1000]");
  if (options.per_core_baseline && options.threads.front() != 1) {
    throw InputError("--per-core-baseline: the thread list must start with 1 (the baseline), got --threads starting with " +
                     std::to_string(options.threads.front()));
  }
  if (options.per_core_baseline && ThreadCores().empty()) {
    throw InputError("--per-core-baseline: cannot read this process's cores");
  }
  std::vector<std::string> base = options.overrides;
  // a linear lr schedule keeps the horizon a normal run of the config would have
  const io::Config as_given = io::LoadConfigFile(options.config_path, options.overrides);
  if (as_given.optim.lr_schedule == "linear" && as_given.optim.lr_anneal_steps == 0 && as_given.runtime.max_steps > 0) {
    base.push_back("optim.lr_anneal_steps=" + std::to_string(as_given.runtime.max_steps));
  }
  base.push_back("runtime.max_seconds=" + io::FormatDouble(options.seconds));
  base.push_back("runtime.max_steps=0");
  base.push_back("checkpoint.every_seconds=0");
  base.push_back("checkpoint.every_steps=0");
  base.push_back(std::string("runtime.pin=") + (options.pin ? "true" : "false"));
  if (options.target_return) {
    base.push_back("runtime.target_return=" + io::FormatDouble(*options.target_return));
    base.push_back("runtime.stop_on_target=true");
  } else {
    base.push_back("runtime.stop_on_target=false");
  }
  return base;
}

// The output folder: new or empty, and writable.
std::string PrepareOutDir(const ScaleOptions& options) {
  const std::string name = fs::path(options.config_path).stem().string();
  const std::string dir = options.out_dir.empty() ? "out/scale/" + name + "-" + UtcNow("%Y%m%d-%H%M%S") : options.out_dir;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    throw InputError("--out: '" + dir + "' exists and is not empty (choose another folder)");
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError("--out: cannot create '" + dir + "': " + ec.message());
  if (const int e = io::ProbeWritableDir(dir)) {
    throw InputError("--out: '" + dir + "' is not writable: " + std::strerror(e));
  }
  return dir;
}

// The study's runs in order: per seed, per thread count, one run or (per-core baseline,
// 1 thread) one pinned to each core.
std::vector<ScaleRun> PlanRuns(const ScaleOptions& options, const std::string& out_dir) {
  std::vector<ScaleRun> runs;
  for (int seed = 0; seed < options.seeds; ++seed) {
    for (int n : options.threads) {
      std::vector<int> placements = {-1};
      if (options.per_core_baseline && n == 1) placements = ThreadCores();
      for (int core : placements) {
        ScaleRun run;
        run.threads = n;
        run.seed = static_cast<uint64_t>(seed);
        run.core = core;
        run.run_dir = (fs::path(out_dir) / ("threads" + std::to_string(n) + "-seed" + std::to_string(seed) +
                                            (core >= 0 ? "-core" + std::to_string(core) : "")))
                          .string();
        runs.push_back(std::move(run));
      }
    }
  }
  return runs;
}

std::string Clock(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  }
  return buf;
}

// Trains each planned run, a line before it (k/N, what, ETA) and one after it (figures).
// Returns the runs done: all, or up to one stopped by a signal.
std::vector<ScaleRun> TrainRuns(const ScaleOptions& options, const std::vector<std::string>& base,
                                std::vector<ScaleRun> plan, std::ostream& progress) {
  std::vector<ScaleRun> done;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < plan.size(); ++k) {
    ScaleRun& run = plan[k];
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // the measured mean per run once there is one; before, the time limit per run
    const double per_run = k == 0 ? options.seconds + 1.0 : elapsed / static_cast<double>(k);
    progress << "  [" << k + 1 << "/" << plan.size() << "] threads " << run.threads << " seed " << run.seed
             << (run.core >= 0 ? " core " + std::to_string(run.core) : "") << ", elapsed " << Clock(elapsed)
             << ", ETA " << Clock(per_run * static_cast<double>(plan.size() - k)) << std::endl;
    std::vector<std::string> o = base;
    o.push_back("runtime.threads=" + std::to_string(run.threads));
    o.push_back("runtime.seed=" + std::to_string(run.seed));
    TrainOptions t;
    t.run_dir = run.run_dir;
    t.config_path = options.config_path;
    t.console = TrainOptions::Console::kQuiet;
    {
      std::optional<OnCore> on;
      if (run.core >= 0) on.emplace(run.core);
      run.result = Train(io::LoadConfigFile(options.config_path, o), t);
    }
    const TrainResult& r = run.result;
    progress << "        " << Millions(r.steps_per_s) << " steps/s (" << Millions(r.steps_per_s / run.threads)
             << " per thread), " << Fixed(r.updates_per_s, 0) << " updates/s, staleness "
             << Fixed(r.staleness_mean, 2) << " mean / " << Fixed(r.staleness_p95, 0) << " p95";
    if (options.target_return) {
      progress << ", " << (r.solved ? "target at " + Fixed(r.solved_at_s, 2) + " s" : std::string("target not reached"));
    }
    progress << std::endl;
    const bool interrupted = r.stop_reason == "signal";
    done.push_back(std::move(run));
    if (interrupted) break;
  }
  return done;
}

// scale.csv: one row per run, after a comment line with the machine and the study.
std::string ScaleCsv(const ScaleOptions& options, const ScaleResult& out, const std::string& config_hash,
                     unsigned ncores) {
  std::ostringstream csv;
  csv << "# asyncrl scale; nproc=" << ncores << "; cpu=" << CpuModel() << "; config=" << options.config_path
      << "; config_sha256=" << config_hash << "; date=" << UtcNow("%Y-%m-%dT%H:%M:%SZ")
      << "; seconds=" << io::FormatDouble(options.seconds) << "; pin=" << (options.pin ? "true" : "false")
      << "; per_core_baseline=" << (options.per_core_baseline ? "true" : "false") << "\n";
  csv << "threads,seed,core,steps_per_s,updates_per_s,steps_per_s_per_thread,time_to_target_s,steps_to_target,"
         "staleness_mean,staleness_p95";
  for (int p = 0; p < algo::kNumPhases; ++p) csv << ",share_" << algo::PhaseName(static_cast<algo::Phase>(p));
  csv << ",stop_reason,run_dir\n";
  for (const auto& run : out.runs) {
    const TrainResult& r = run.result;
    csv << run.threads << ',' << run.seed << ',' << (run.core >= 0 ? std::to_string(run.core) : "") << ','
        << io::FormatDouble(r.steps_per_s) << ',' << io::FormatDouble(r.updates_per_s) << ','
        << io::FormatDouble(r.steps_per_s / run.threads) << ',' << (r.solved ? io::FormatDouble(r.solved_at_s) : "")
        << ',' << (r.solved ? std::to_string(r.solved_at_steps) : "") << ',' << io::FormatDouble(r.staleness_mean)
        << ',' << io::FormatDouble(r.staleness_p95);
    for (double s : r.phase_shares) csv << ',' << io::FormatDouble(s);
    csv << ',' << r.stop_reason << ',' << run.run_dir << "\n";
  }
  return csv.str();
}

// Per thread count and seed, its runs (several only for a per-core baseline); a figure of
// thread count n is per seed the mean over its runs (the cores), then the median over seeds.
class ByThreads {
 public:
  explicit ByThreads(const std::vector<ScaleRun>& runs) {
    for (const auto& run : runs) by_[run.threads][run.seed].push_back(&run.result);
  }
  template <typename Field>
  double Median(int n, Field field) const {
    std::vector<double> v;
    for (const auto& [seed, runs] : by_.at(n)) {
      double sum = 0;
      for (const TrainResult* r : runs) sum += field(*r);
      v.push_back(sum / static_cast<double>(runs.size()));
    }
    return runtime::Median(v);
  }
  std::vector<int> counts() const {
    std::vector<int> c;
    for (const auto& [n, runs] : by_) c.push_back(n);
    return c;
  }

 private:
  std::map<int, std::map<uint64_t, std::vector<const TrainResult*>>> by_;
};

// The per-core line of scale.md: each core's 1-thread rate, median over seeds.
std::string PerCoreLine(const std::vector<ScaleRun>& runs) {
  std::map<int, std::vector<double>> per_core;
  for (const auto& run : runs) {
    if (run.core >= 0) per_core[run.core].push_back(run.result.steps_per_s);
  }
  std::ostringstream md;
  double lo = INFINITY, hi = 0;
  md << "The 1-thread figure is the mean of one run pinned to each core (per seed; then the median over seeds), "
        "so that the speedups do not depend on which core an unpinned 1-thread run lands on. Per core (median "
        "over seeds):";
  for (const auto& [core, rates] : per_core) {
    const double m = Median(rates);
    lo = std::min(lo, m);
    hi = std::max(hi, m);
    md << " core " << core << " " << Millions(m) << ";";
  }
  md << " fastest / slowest " << Fixed(hi / lo, 2) << "x.\n\n";
  return md.str();
}

// One row of scale.md's table: thread count n against the first thread count.
std::string ScaleMdRow(const ByThreads& by, int n, int first, unsigned ncores) {
  const auto rate_of = [](const TrainResult& r) { return r.steps_per_s; };
  const auto ttt_of = [](const TrainResult& r) { return r.solved ? r.solved_at_s : NAN; };
  const double base_rate = by.Median(first, rate_of), base_ttt = by.Median(first, ttt_of);
  const double rate = by.Median(n, rate_of);
  const double speedup = rate / base_rate;
  const double efficiency = speedup * std::min<double>(first, ncores) / std::min<double>(n, ncores);
  const double ttt = by.Median(n, ttt_of);
  std::ostringstream md;
  md << "| " << n << " | " << Millions(rate) << " | " << Fixed(speedup, 2) << "x | " << Fixed(100.0 * efficiency, 0)
     << "% | " << Fixed(by.Median(n, [](const TrainResult& r) { return r.updates_per_s; }), 0) << " | "
     << Fixed(by.Median(n, [](const TrainResult& r) { return r.staleness_mean; }), 2) << " / "
     << Fixed(by.Median(n, [](const TrainResult& r) { return r.staleness_p95; }), 0) << " | "
     << (std::isfinite(ttt) ? Fixed(ttt, 2) + " s" : std::string("not reached")) << " | "
     << (std::isfinite(ttt) && std::isfinite(base_ttt) ? Fixed(base_ttt / ttt, 2) + "x" : "-") << " |";
  for (int p = 0; p < algo::kNumPhases; ++p) {
    const double share = by.Median(n, [p](const TrainResult& r) {
      return static_cast<size_t>(p) < r.phase_shares.size() ? r.phase_shares[p] : NAN;
    });
    md << ' ' << (std::isfinite(share) ? Fixed(100.0 * share, 1) + "%" : "-") << " |";
  }
  md << "\n";
  return md.str();
}

// scale.md: medians per thread count.
std::string ScaleMd(const ScaleOptions& options, const ScaleResult& out, const io::Config& reference,
                    const std::string& config_hash, unsigned ncores) {
  const ByThreads by(out.runs);
  const int first = options.threads.front();
  std::ostringstream md;
  md << "# Scaling study: `" << options.config_path << "`\n\n"
     << "`asyncrl scale " << options.config_path << "`, " << options.seeds << " seed(s) per thread count, "
     << io::FormatDouble(options.seconds) << " s per run" << (options.pin ? ", workers pinned" : "") << ", "
     << UtcNow("%Y-%m-%d %H:%M UTC") << ", " << ncores << " cores (" << CpuModel() << "), config sha256 "
     << config_hash << ". Medians over seeds; speedups against " << first << " thread(s). Efficiency is the speedup "
     << "divided by min(threads, cores): beyond " << ncores
     << " threads this machine measures oversubscription, not scaling. Time to target: wall seconds until the mean "
     << "of the last 100 episodes first reached " << io::FormatDouble(Resolve(reference).runtime.target_return)
     << (options.target_return ? " (the runs stopped there)" : " (the runs went on to the time limit)") << ".\n\n";
  if (options.per_core_baseline) md << PerCoreLine(out.runs);
  md << "| threads | env steps/s | speedup | efficiency | updates/s | staleness mean / p95 | time to target | its speedup |";
  for (int p = 0; p < algo::kNumPhases; ++p) md << ' ' << algo::PhaseName(static_cast<algo::Phase>(p)) << " |";
  md << "\n|";
  for (int c = 0; c < 8 + algo::kNumPhases; ++c) md << " --- |";
  md << "\n";
  for (int n : by.counts()) md << ScaleMdRow(by, n, first, ncores);
  md << "\nPhase shares are of the workers' wall time (a preempted thread's wait is charged to the "
        "phase it was in). Staleness: global updates applied by other workers between a worker's "
        "parameter sync and its own update. Files: `scale.csv` (every run), `scale.png` (plot), one run "
        "directory per run.\n";
  return md.str();
}

}  // namespace

ScaleResult RunScale(const ScaleOptions& options, std::ostream& progress) {
  const std::vector<std::string> base = BaseOverrides(options);
  const io::Config reference = io::LoadConfigFile(options.config_path, base);
  CheckRunnable(reference);
  const std::string yaml = io::ToYaml(reference);
  const std::string config_hash = Sha256::Hex(yaml.data(), yaml.size()).substr(0, 16);
  ScaleResult out;
  out.out_dir = PrepareOutDir(options);

  const unsigned ncores = std::max(1u, std::thread::hardware_concurrency());
  std::vector<ScaleRun> plan = PlanRuns(options, out.out_dir);
  progress << "asyncrl scale: " << options.config_path << ", threads";
  for (int n : options.threads) progress << ' ' << n;
  progress << ", " << options.seeds << " seed(s), " << io::FormatDouble(options.seconds) << " s each, " << plan.size()
           << " runs, " << ncores << " cores -> " << out.out_dir << std::endl;
  out.runs = TrainRuns(options, base, std::move(plan), progress);

  const std::string csv_path = (fs::path(out.out_dir) / "scale.csv").string();
  io::WriteFileAtomic(csv_path, ScaleCsv(options, out, config_hash, ncores));
  io::WriteFileAtomic((fs::path(out.out_dir) / "scale.md").string(),
                      ScaleMd(options, out, reference, config_hash, ncores));

  // scale.png through the plotting helper
  const std::string script = options.plot_script.empty() ? FindScript("plot_scale.py") : options.plot_script;
  const std::string png = (fs::path(out.out_dir) / "scale.png").string();
  const ScriptResult plot = RunPythonScript(script, {csv_path, png, "--ncores", std::to_string(ncores)});
  std::error_code ec;
  out.plotted = plot.ok && fs::exists(png, ec);
  if (!out.plotted) {
    out.plot_error = "could not draw scale.png with " + script + (plot.output.empty() ? "" : ": " + plot.output);
  }
  return out;
}

}  // namespace asyncrl::runtime
