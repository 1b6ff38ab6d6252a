#include "asyncrl/runtime/scale.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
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
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "asyncrl/algo/phase.h"
#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/distributed.h"
#include "asyncrl/runtime/python.h"
#include "asyncrl/runtime/signal_guard.h"
#include "asyncrl/util/affinity.h"
#include "asyncrl/util/cpu_time.h"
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

std::vector<int> ParseThreadList(const std::string& text, const std::string& flag) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  const std::string what = flag == "--ranks" ? "rank count" : "thread count";
  while (std::getline(ss, item, ',')) {
    const auto bad = [&] {
      return InputError(flag + ": '" + item + "' is not a " + what + " (a positive integer up to 1024) in '" + text +
                        "'");
    };
    if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos || item.size() > 4) throw bad();
    const int n = std::stoi(item);
    if (n < 1 || n > 1024) throw bad();
    out.push_back(n);
  }
  if (out.empty() || text.back() == ',')
    throw InputError(flag + ": expected a list like 1,2,4,8,16, got '" + text + "'");
  return out;
}

int ThreadsPerRank(const ScaleOptions& options, int ranks) {
  const int t = options.threads.empty() ? 1 : options.threads.front();
  return options.split_threads ? t / std::max(ranks, 1) : t;
}

namespace {

// An executable named without a slash, searched on PATH; with one, checked as given.
bool FindExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::stringstream ss(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (!dir.empty() && access((fs::path(dir) / name).c_str(), X_OK) == 0) return true;
  }
  return false;
}

// --ranks: what a ranks study needs, checked before anything is created.
void CheckRanks(const ScaleOptions& options) {
  if (options.ranks.empty()) {
    if (options.split_threads) throw InputError("--split-threads needs --ranks");
    return;
  }
  if (options.threads.size() != 1) {
    throw InputError("--ranks: give one thread count per rank with --threads (or --threads T --split-threads to "
                     "deal T workers over the ranks), not a list");
  }
  if (options.per_core_baseline) throw InputError("--per-core-baseline and --ranks do not go together");
  if (options.pin) {
    throw InputError("--pin and --ranks do not go together: every rank on a machine would pin its workers to the "
                     "same cores (use mpirun's own binding through --mpi-args)");
  }
  for (int r : options.ranks) {
    if (options.split_threads && options.threads.front() % r != 0) {
      throw InputError("--split-threads: " + std::to_string(options.threads.front()) + " threads cannot be dealt over " +
                       std::to_string(r) + " ranks evenly");
    }
  }
  const bool multi = std::any_of(options.ranks.begin(), options.ranks.end(), [](int r) { return r > 1; });
  if (multi && !BuiltWithMpi()) {
    throw InputError("--ranks: this asyncrl was built without MPI (install libopenmpi-dev and openmpi-bin, "
                     "scripts/install_deps.sh, and rebuild)");
  }
  if (multi && !FindExecutable(options.mpirun)) {
    throw InputError("--ranks: cannot find '" + options.mpirun + "' (install openmpi-bin, or name it with --mpirun)");
  }
}

// The overrides every run of the study shares, checked before anything is created.
std::vector<std::string> BaseOverrides(const ScaleOptions& options) {
  if (options.threads.empty()) throw InputError("--threads: no thread counts");
  if (!(options.seconds > 0)) throw InputError("--seconds must be > 0, got " + io::FormatDouble(options.seconds));
  if (options.seeds < 1 || options.seeds > 1000) throw InputError("--seeds must be in [1, 1000]");
  if (options.repeats < 1 || options.repeats > 1000) {
    throw InputError("--repeats must be in [1, 1000], got " + std::to_string(options.repeats));
  }
  if (options.quiet_machine && !(options.quiet_wait_s >= 0)) {
    throw InputError("--quiet-wait must be >= 0 seconds, got " + io::FormatDouble(options.quiet_wait_s));
  }
  if (options.quiet_machine && (options.retries < 0 || options.retries > 100)) {
    throw InputError("--retries must be in [0, 100], got " + std::to_string(options.retries));
  }
  CheckRanks(options);
  if (options.per_core_baseline && options.threads.front() != 1) {
    throw InputError(
        "--per-core-baseline: the thread list must start with 1 (the baseline), got --threads starting with " +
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
  const std::string dir =
      options.out_dir.empty() ? "out/scale/" + name + "-" + UtcNow("%Y%m%d-%H%M%S") : options.out_dir;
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
  if (!options.ranks.empty()) {
    for (int round = 0; round < options.repeats; ++round) {
      for (int seed = 0; seed < options.seeds; ++seed) {
        for (int r : options.ranks) {
          ScaleRun run;
          run.ranks = r;
          run.threads = ThreadsPerRank(options, r);
          run.seed = static_cast<uint64_t>(seed);
          run.round = round;
          run.run_dir = (fs::path(out_dir) / ("ranks" + std::to_string(r) + "x" + std::to_string(run.threads) +
                                              "-seed" + std::to_string(seed) +
                                              (options.repeats > 1 ? "-round" + std::to_string(round) : "")))
                            .string();
          runs.push_back(std::move(run));
        }
      }
    }
    return runs;
  }
  for (int round = 0; round < options.repeats; ++round) {
    for (int seed = 0; seed < options.seeds; ++seed) {
      for (int n : options.threads) {
        std::vector<int> placements = {-1};
        if (options.per_core_baseline && n == 1) placements = ThreadCores();
        for (int core : placements) {
          ScaleRun run;
          run.threads = n;
          run.seed = static_cast<uint64_t>(seed);
          run.core = core;
          run.round = round;
          run.run_dir = (fs::path(out_dir) / ("threads" + std::to_string(n) + "-seed" + std::to_string(seed) +
                                              (core >= 0 ? "-core" + std::to_string(core) : "") +
                                              (options.repeats > 1 ? "-round" + std::to_string(round) : "")))
                            .string();
          runs.push_back(std::move(run));
        }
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

std::string Percent(double v) { return std::isfinite(v) ? Fixed(100.0 * v, 0) + "%" : "-"; }

// What a run got of the machine, for the live output (util/cpu_time.h).
std::string CpuNote(const TrainResult& r) {
  const int could = std::min(r.threads * std::max(r.distributed.ranks, 1), std::max(r.usable_cores, 1));
  return "CPU " + Percent(r.cpu_of_usable) + " of " + std::to_string(could) + (could == 1 ? " core" : " cores") +
         ", other processes " + Percent(r.other_load) + ", " + Millions(r.steps_per_cpu_s) + " steps/CPU-s" +
         (r.corun_iterations >= 20 ? " (co-running " + Millions(r.corun_steps_per_cpu_s) + ", " +
                                         Percent(r.corun_share) + " of the timed iterations)"
                                   : std::string()) +
         (r.contended ? "  CONTENDED" : "");
}

// --quiet-machine: samples the usable cores (this process idle) until other processes use
// at most kMaxOtherLoad of them, for at most limit_s; returns the seconds waited.
double WaitForQuiet(double limit_s, std::ostream& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const double sample_s = std::clamp(limit_s / 4.0, 0.2, 1.0);
  bool said = false;
  for (;;) {
    const CpuMeter meter;
    std::this_thread::sleep_for(std::chrono::duration<double>(sample_s));
    const CpuWindow w = meter.Read();
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!std::isfinite(w.other_load) || w.other_load <= kMaxOtherLoad) return waited;
    if (waited >= limit_s) {
      progress << "        machine still busy after " << Fixed(waited, 0) << " s (other processes "
               << Percent(w.other_load) << "): running anyway" << std::endl;
      return waited;
    }
    if (!said) {
      progress << "        waiting up to " << Fixed(limit_s, 0) << " s for a quiet machine (other processes "
               << Percent(w.other_load) << ")" << std::endl;
      said = true;
    }
  }
}

double ChildrenCpuSeconds() {
  rusage u{};
  if (getrusage(RUSAGE_CHILDREN, &u) != 0) return 0.0;
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The environment of a child `asyncrl train` (the ceiling's, a --ranks run's): this one's,
// drawing no curves (ASYNCRL_PYTHON, runtime/python.h: a plot after one process's run
// would load the machine while others still train), plus `extra` where not already set.
std::vector<std::string> ChildEnvironment(const std::vector<std::string>& extra) {
  std::vector<std::string> env = {"ASYNCRL_PYTHON=/bin/true"};
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "ASYNCRL_PYTHON=", 15) != 0) env.emplace_back(*e);
  }
  for (const auto& x : extra) {
    const std::string key = x.substr(0, x.find('=') + 1);
    if (std::none_of(env.begin(), env.end(), [&](const std::string& e) { return e.rfind(key, 0) == 0; })) {
      env.push_back(x);
    }
  }
  return env;
}

// Starts args[0] (searched on PATH) with stdout and stderr to `log`; 0 and *error set when
// it cannot be started.
pid_t SpawnLogged(const std::vector<std::string>& args, const std::vector<std::string>& env_strings,
                  const std::string& log, std::string* error, bool own_group = false) {
  std::vector<std::string> a = args, e = env_strings;
  std::vector<char*> argv, env;
  for (auto& x : a) argv.push_back(x.data());
  argv.push_back(nullptr);
  for (auto& x : e) env.push_back(x.data());
  env.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  if (own_group) {
    // the terminal's Ctrl-C reaches the study only, which forwards it as the child needs
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &fa, &attr, argv.data(), env.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    *error = "cannot start " + args[0] + ": " + std::strerror(rc);
    return 0;
  }
  return pid;
}

// Waits for a child; true when it exited 0.
bool WaitChild(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return false;
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string ThisExecutable(const ScaleOptions& options) {
  std::error_code ec;
  return options.asyncrl_exe.empty() ? fs::read_symlink("/proc/self/exe", ec).string() : options.asyncrl_exe;
}

// --ceiling: `processes` independent 1-thread `asyncrl train` runs of the study's config at
// once (nothing shared between them: the most any runtime could get from the host now).
ScaleCeiling RunCeiling(const ScaleOptions& options, const std::vector<std::string>& base, int round,
                        const std::string& out_dir, int processes) {
  ScaleCeiling c;
  c.round = round;
  c.processes = processes;
  c.dir = (fs::path(out_dir) / ("ceiling-round" + std::to_string(round))).string();
  fs::create_directories(c.dir);
  const std::string exe = ThisExecutable(options);
  const double children0 = ChildrenCpuSeconds();
  const CpuMeter meter;
  const std::vector<std::string> env = ChildEnvironment({});
  std::vector<pid_t> pids;
  for (int k = 0; k < processes; ++k) {
    const std::string dir = (fs::path(c.dir) / ("proc" + std::to_string(k))).string();
    std::vector<std::string> args = {exe, "train", options.config_path, "--run-dir", dir};
    for (const auto& o : base) args.insert(args.end(), {"--set", o});
    args.insert(args.end(), {"--set", "runtime.threads=1", "--set", "runtime.seed=" + std::to_string(k)});
    const pid_t pid = SpawnLogged(args, env, dir + ".log", &c.error);
    if (pid == 0) break;
    pids.push_back(pid);
  }
  for (size_t k = 0; k < pids.size(); ++k) {
    if (!WaitChild(pids[k]) && c.error.empty()) {
      c.error =
          "ceiling process " + std::to_string(k) + " failed (see " + c.dir + "/proc" + std::to_string(k) + ".log)";
    }
  }
  const double children_cpu = ChildrenCpuSeconds() - children0;
  // others' load over the whole window, the ceiling's processes (startup included) not counted
  const CpuWindow w = meter.Read(children_cpu);
  if (!c.error.empty()) return c;
  double rate = 0, steps = 0, cpu = 0, got = 0;
  for (int k = 0; k < processes; ++k) {
    std::ifstream in(fs::path(c.dir) / ("proc" + std::to_string(k)) / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.contains("steps_per_s") || !j["steps_per_s"].is_number()) {
      c.error = "ceiling process " + std::to_string(k) + " left no readable summary.json";
      return c;
    }
    rate += j["steps_per_s"].get<double>();
    steps += j.value("global_steps", 0.0);
    const auto number = [&j](const char* key) {
      return j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
    };
    cpu += number("worker_cpu_s");
    got += number("cpu_of_usable");
  }
  c.steps_per_s = rate;
  c.steps_per_cpu_s = cpu > 0 ? steps / cpu : NAN;
  // each process could use one core: the mean of what they got in their training windows
  c.cpu_of_usable = got / processes;
  c.other_load = w.other_load;
  c.contended = (std::isfinite(c.other_load) && c.other_load > kMaxOtherLoad) ||
                (std::isfinite(c.cpu_of_usable) && c.cpu_of_usable < kMinCpuOfUsable);
  return c;
}

// Waits for a child of its own process group, forwarding the study's Ctrl-C / SIGTERM as
// `forward` (the child then checkpoints and stops as a run does); true when it exited 0,
// *interrupted when a signal came.
bool WaitChildForwarding(pid_t pid, int forward, bool* interrupted) {
  const SignalGuard guard(true);
  bool sent = false;
  for (;;) {
    int status = 0;
    const pid_t got = waitpid(pid, &status, WNOHANG);
    if (got == pid) return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (got < 0 && errno != EINTR) return false;
    if (guard.received() != 0 && !sent) {
      kill(pid, forward);
      sent = true;
      *interrupted = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// A --ranks run: `mpirun -np R <mpirun args> --bind-to none asyncrl train` (R = 1: `asyncrl
// train` alone) as a child in its own process group; its figures from rank 0's
// summary.json, its CPU over the whole child tree (every rank, mpirun, start-up and exit),
// measured here: a rank's own CPU accounting sees the other ranks as other processes.
TrainResult RunRanks(const ScaleOptions& options, const std::vector<std::string>& base, const ScaleRun& run) {
  std::vector<std::string> args, extra;
  if (run.ranks > 1) {
    args = {options.mpirun, "-np", std::to_string(run.ranks)};
    args.insert(args.end(), options.mpirun_args.begin(), options.mpirun_args.end());
    const auto& m = options.mpirun_args;
    if (std::find(m.begin(), m.end(), "--bind-to") == m.end()) args.insert(args.end(), {"--bind-to", "none"});
    // more ranks than slots is a one-machine study's normal case; root needs OpenMPI's consent
    extra = {"OMPI_MCA_rmaps_base_oversubscribe=1"};
    if (geteuid() == 0) extra.insert(extra.end(), {"OMPI_ALLOW_RUN_AS_ROOT=1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"});
  }
  args.insert(args.end(), {ThisExecutable(options), "train", options.config_path, "--run-dir", run.run_dir, "--quiet"});
  for (const auto& o : base) args.insert(args.end(), {"--set", o});
  args.insert(args.end(), {"--set", "runtime.threads=" + std::to_string(run.threads), "--set",
                           "runtime.seed=" + std::to_string(run.seed)});
  TrainResult r;
  r.threads = run.threads;
  const double children0 = ChildrenCpuSeconds();
  const CpuMeter meter;
  std::string error;
  const pid_t pid = SpawnLogged(args, ChildEnvironment(extra), run.run_dir + ".log", &error, true);
  bool interrupted = false;
  // mpirun forwards SIGUSR1 to every rank, which checkpoints and stops (docs/DISTRIBUTED.md)
  const bool ok = pid != 0 && WaitChildForwarding(pid, run.ranks > 1 ? SIGUSR1 : SIGINT, &interrupted);
  const double children_cpu = ChildrenCpuSeconds() - children0;
  const CpuWindow w = meter.Read(children_cpu);
  std::ifstream in(fs::path(run.run_dir) / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("steps_per_s")) {
    r.stop_reason = interrupted ? "signal" : "error";
    r.error = !error.empty() ? error : "the run left no readable summary.json (see " + run.run_dir + ".log)";
    r.steps_per_s = NAN;
    return r;
  }
  const auto num = [&j](const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
  };
  r.solved = j.value("solved", false);
  r.solved_at_s = num("solved_at_s");
  r.solved_at_steps = static_cast<int64_t>(j.value("solved_at_steps", int64_t{-1}));
  r.final_mean_return_100 = num("final_mean_return_100");
  r.best_mean_return_100 = num("best_mean_return_100");
  r.global_steps = static_cast<int64_t>(j.value("global_steps", int64_t{0}));
  r.updates = static_cast<int64_t>(j.value("updates", int64_t{0}));
  r.episodes = static_cast<int64_t>(j.value("episodes", int64_t{0}));
  r.wall_s = num("wall_s");
  r.steps_per_s = num("steps_per_s");
  r.updates_per_s = num("updates_per_s");
  r.staleness_mean = num("staleness_mean");
  r.staleness_p95 = num("staleness_p95");
  r.stop_reason = interrupted ? "signal" : j.value("stop_reason", std::string(ok ? "" : "error"));
  if (!ok && r.error.empty()) r.error = j.value("error", "exited non-zero (see " + run.run_dir + ".log)");
  for (int p = 0; p < algo::kNumPhases; ++p) {
    const std::string name = algo::PhaseName(static_cast<algo::Phase>(p));
    r.phase_shares.push_back(num(("share_" + name).c_str()));
    r.phase_cpu_shares.push_back(num(("cpu_share_" + name).c_str()));
  }
  r.corun_steps_per_cpu_s = num("corun_steps_per_cpu_s");
  r.solo_steps_per_cpu_s = num("solo_steps_per_cpu_s");
  r.corun_iterations = static_cast<int64_t>(j.value("corun_iterations", int64_t{0}));
  r.corun_share = num("corun_share");
  r.distributed.ranks = run.ranks;
  r.distributed.threads_per_rank = run.threads;
  r.distributed.cross_rank_staleness_mean = run.ranks > 1 ? num("cross_rank_staleness_mean") : 0.0;
  r.distributed.cross_rank_staleness_p95 = run.ranks > 1 ? num("cross_rank_staleness_p95") : 0.0;
  r.distributed.bytes_exchanged = static_cast<int64_t>(j.value("bytes_exchanged", int64_t{0}));
  // the CPU of the whole job: every rank, all its threads (communication included), mpirun
  const int total = run.ranks * run.threads;
  r.cpu_wall_s = w.wall_s;
  r.process_cpu_s = children_cpu;
  r.usable_cores = w.usable_cores;
  r.cpu_of_usable = w.wall_s > 0 ? children_cpu / (w.wall_s * std::min(total, std::max(w.usable_cores, 1))) : NAN;
  r.other_load = w.other_load;
  // worker CPU: rank 0's own workers only are in its summary, so the job's CPU stands in
  r.worker_cpu_s = run.ranks == 1 ? num("worker_cpu_s") : children_cpu;
  r.worker_wall_s = run.ranks == 1 ? num("worker_wall_s") : NAN;
  r.worker_cpu_min = run.ranks == 1 ? num("worker_cpu_min") : NAN;
  r.steps_per_cpu_s = children_cpu > 0 ? static_cast<double>(r.global_steps) / children_cpu : NAN;
  r.contended = (std::isfinite(r.other_load) && r.other_load > kMaxOtherLoad) ||
                (std::isfinite(r.cpu_of_usable) && r.cpu_of_usable < kMinCpuOfUsable);
  return r;
}

// Trains each planned run, a line before it (k/N, what, ETA) and one after it (figures, the
// CPU it got); with --ceiling, each round's ceiling first. Keeps the runs done: all, or up
// to one stopped by a signal.
void TrainRuns(const ScaleOptions& options, const std::vector<std::string>& base, std::vector<ScaleRun> plan,
               ScaleResult& out, std::ostream& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int ncores = UsableCores();
  for (size_t k = 0; k < plan.size(); ++k) {
    ScaleRun& run = plan[k];
    if (options.ceiling && (k == 0 || plan[k - 1].round != run.round)) {
      if (options.quiet_machine) WaitForQuiet(options.quiet_wait_s, progress);
      progress << "  [round " << run.round + 1 << "/" << options.repeats << "] ceiling: " << ncores
               << " independent 1-thread processes at once" << std::endl;
      out.ceilings.push_back(RunCeiling(options, base, run.round, out.out_dir, ncores));
      const ScaleCeiling& c = out.ceilings.back();
      if (!c.error.empty()) {
        progress << "        " << c.error << std::endl;
      } else {
        progress << "        " << Millions(c.steps_per_s) << " steps/s summed, CPU " << Percent(c.cpu_of_usable)
                 << " of " << ncores << " cores, other processes " << Percent(c.other_load) << ", "
                 << Millions(c.steps_per_cpu_s) << " steps/CPU-s" << (c.contended ? "  CONTENDED" : "") << std::endl;
      }
    }
    if (options.ceiling && !out.ceilings.empty()) {
      run.ceiling_steps_per_s = out.ceilings.back().steps_per_s;
      run.ceiling_steps_per_cpu_s = out.ceilings.back().steps_per_cpu_s;
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // the measured mean per run once there is one; before, the time limit per run
    const double per_run = k == 0 ? options.seconds + 1.0 : elapsed / static_cast<double>(k);
    progress << "  [" << k + 1 << "/" << plan.size() << "] "
             << (options.ranks.empty() ? "threads " + std::to_string(run.threads)
                                       : "ranks " + std::to_string(run.ranks) + " x " + std::to_string(run.threads) +
                                             " threads")
             << " seed " << run.seed
             << (run.core >= 0 ? " core " + std::to_string(run.core) : "")
             << (options.repeats > 1 ? " round " + std::to_string(run.round + 1) : "") << ", elapsed " << Clock(elapsed)
             << ", ETA " << Clock(per_run * static_cast<double>(plan.size() - k)) << std::endl;
    std::vector<std::string> o = base;
    o.push_back("runtime.threads=" + std::to_string(run.threads));
    o.push_back("runtime.seed=" + std::to_string(run.seed));
    TrainOptions t;
    t.run_dir = run.run_dir;
    t.config_path = options.config_path;
    t.console = TrainOptions::Console::kQuiet;
    for (;;) {
      if (options.quiet_machine) run.quiet_wait_s += WaitForQuiet(options.quiet_wait_s, progress);
      {
        std::optional<OnCore> on;
        if (run.core >= 0) on.emplace(run.core);
        run.result = options.ranks.empty() ? Train(io::LoadConfigFile(options.config_path, o), t)
                                           : RunRanks(options, base, run);
      }
      if (!options.quiet_machine || !run.result.contended || run.attempts > options.retries ||
          run.result.stop_reason == "signal") {
        break;
      }
      // a disturbed run is done again; its directory stays, renamed
      progress << "        disturbed (" << CpuNote(run.result) << "): running it again" << std::endl;
      fs::rename(run.run_dir, run.run_dir + "-disturbed" + std::to_string(run.attempts));
      ++run.attempts;
    }
    const TrainResult& r = run.result;
    if (!r.error.empty() && !options.ranks.empty()) progress << "        failed: " << r.error << std::endl;
    progress << "        " << Millions(r.steps_per_s) << " steps/s ("
             << Millions(r.steps_per_s / (run.threads * run.ranks)) << " per thread), " << Fixed(r.updates_per_s, 0) << " updates/s, staleness " << Fixed(r.staleness_mean, 2)
             << " mean / " << Fixed(r.staleness_p95, 0) << " p95";
    if (options.target_return) {
      progress << ", "
               << (r.solved ? "target at " + Fixed(r.solved_at_s, 2) + " s" : std::string("target not reached"));
    }
    progress << "\n        " << CpuNote(r) << std::endl;
    const bool interrupted = r.stop_reason == "signal";
    out.runs.push_back(std::move(run));
    if (interrupted) break;
  }
}

// scale.csv: one row per run, after a comment line with the machine and the study. The
// columns after run_dir (issue 25) come last, so readers of the older file keep working.
std::string ScaleCsv(const ScaleOptions& options, const ScaleResult& out, const std::string& config_hash,
                     unsigned ncores) {
  std::ostringstream csv;
  csv << "# asyncrl scale; nproc=" << ncores << "; cpu=" << CpuModel() << "; config=" << options.config_path
      << "; config_sha256=" << config_hash << "; date=" << UtcNow("%Y-%m-%dT%H:%M:%SZ")
      << "; seconds=" << io::FormatDouble(options.seconds) << "; pin=" << (options.pin ? "true" : "false")
      << "; per_core_baseline=" << (options.per_core_baseline ? "true" : "false") << "; repeats=" << options.repeats
      << "; ceiling=" << (options.ceiling ? "true" : "false")
      << "; quiet_machine=" << (options.quiet_machine ? "true" : "false")
      << "; axis=" << (options.ranks.empty() ? "threads" : "ranks")
      << "; split_threads=" << (options.split_threads ? "true" : "false") << "\n";
  csv << "threads,seed,core,steps_per_s,updates_per_s,steps_per_s_per_thread,time_to_target_s,steps_to_target,"
         "staleness_mean,staleness_p95";
  for (int p = 0; p < algo::kNumPhases; ++p) csv << ",share_" << algo::PhaseName(static_cast<algo::Phase>(p));
  csv << ",stop_reason,run_dir,round,attempts,quiet_wait_s,cpu_wall_s,process_cpu_s,usable_cores,cpu_of_usable,"
         "other_load,worker_cpu_s,worker_wall_s,worker_cpu_min,steps_per_cpu_s,contended,ceiling_steps_per_s";
  for (int p = 0; p < algo::kNumPhases; ++p) csv << ",cpu_share_" << algo::PhaseName(static_cast<algo::Phase>(p));
  // later columns: the ceiling's steps per CPU-second (issue 25), the ranks (issue 21)
  csv << ",ceiling_steps_per_cpu_s,ranks,total_workers,cross_rank_staleness_mean,bytes_exchanged,"
         "corun_share,corun_iterations,corun_steps_per_cpu_s,solo_steps_per_cpu_s\n";
  for (const auto& run : out.runs) {
    const TrainResult& r = run.result;
    csv << run.threads << ',' << run.seed << ',' << (run.core >= 0 ? std::to_string(run.core) : "") << ','
        << io::FormatDouble(r.steps_per_s) << ',' << io::FormatDouble(r.updates_per_s) << ','
        << io::FormatDouble(r.steps_per_s / (run.threads * run.ranks)) << ','
        << (r.solved ? io::FormatDouble(r.solved_at_s) : "")
        << ',' << (r.solved ? std::to_string(r.solved_at_steps) : "") << ',' << io::FormatDouble(r.staleness_mean)
        << ',' << io::FormatDouble(r.staleness_p95);
    for (double s : r.phase_shares) csv << ',' << io::FormatDouble(s);
    csv << ',' << r.stop_reason << ',' << run.run_dir;
    csv << ',' << run.round << ',' << run.attempts << ',' << io::FormatDouble(run.quiet_wait_s) << ','
        << io::FormatDouble(r.cpu_wall_s) << ',' << io::FormatDouble(r.process_cpu_s) << ',' << r.usable_cores << ','
        << io::FormatDouble(r.cpu_of_usable) << ',' << io::FormatDouble(r.other_load) << ','
        << io::FormatDouble(r.worker_cpu_s) << ',' << io::FormatDouble(r.worker_wall_s) << ','
        << io::FormatDouble(r.worker_cpu_min) << ',' << io::FormatDouble(r.steps_per_cpu_s) << ','
        << (r.contended ? "true" : "false") << ','
        << (std::isfinite(run.ceiling_steps_per_s) ? io::FormatDouble(run.ceiling_steps_per_s) : "");
    for (int p = 0; p < algo::kNumPhases; ++p) {
      csv << ',' << io::FormatDouble(static_cast<size_t>(p) < r.phase_cpu_shares.size() ? r.phase_cpu_shares[p] : NAN);
    }
    csv << ',' << (std::isfinite(run.ceiling_steps_per_cpu_s) ? io::FormatDouble(run.ceiling_steps_per_cpu_s) : "")
        << ',' << run.ranks << ',' << run.ranks * run.threads << ','
        << io::FormatDouble(r.distributed.cross_rank_staleness_mean) << ',' << r.distributed.bytes_exchanged << ','
        << io::FormatDouble(r.corun_share) << ',' << r.corun_iterations << ','
        << io::FormatDouble(r.corun_steps_per_cpu_s) << ',' << io::FormatDouble(r.solo_steps_per_cpu_s);
    csv << "\n";
  }
  return csv.str();
}

// ceiling.csv: one row per round's ceiling.
std::string CeilingCsv(const ScaleResult& out) {
  std::ostringstream csv;
  csv << "round,processes,steps_per_s,steps_per_cpu_s,cpu_of_usable,other_load,contended,dir,error\n";
  for (const auto& c : out.ceilings) {
    csv << c.round << ',' << c.processes << ',' << io::FormatDouble(c.steps_per_s) << ','
        << io::FormatDouble(c.steps_per_cpu_s) << ',' << io::FormatDouble(c.cpu_of_usable) << ','
        << io::FormatDouble(c.other_load) << ',' << (c.contended ? "true" : "false") << ',' << c.dir << ",\"" << c.error
        << "\"\n";
  }
  return csv.str();
}

// Per thread count, per (seed, round), its runs (several only for a per-core baseline); a
// figure of thread count n is per (seed, round) the mean over its runs (the cores), then the
// median over seeds and rounds.
class ByThreads {
 public:
  // by_ranks: grouped by the ranks of a --ranks study instead of the threads
  explicit ByThreads(const std::vector<ScaleRun>& runs, bool by_ranks = false) : by_ranks_(by_ranks) {
    for (const auto& run : runs) {
      by_[by_ranks ? run.ranks : run.threads][{run.seed, run.round}].push_back(&run);
      workers_[by_ranks ? run.ranks : run.threads] = run.ranks * run.threads;
    }
  }
  // the worker threads of count n, over all its ranks
  int Workers(int n) const { return workers_.at(n); }
  // a row's label: the thread count, or `ranks x threads per rank`
  std::string Label(int n) const {
    return by_ranks_ ? std::to_string(n) + " x " + std::to_string(Workers(n) / n) : std::to_string(n);
  }
  template <typename Field>
  double Median(int n, Field field) const {
    std::vector<double> v;
    for (const auto& [key, runs] : by_.at(n)) {
      double sum = 0;
      for (const ScaleRun* r : runs) sum += field(*r);
      v.push_back(sum / static_cast<double>(runs.size()));
    }
    return runtime::Median(v);
  }
  // how many of thread count n's runs were contended, of how many
  std::pair<int, int> Contended(int n) const {
    int c = 0, all = 0;
    for (const auto& [key, runs] : by_.at(n)) {
      for (const ScaleRun* r : runs) {
        c += r->result.contended ? 1 : 0;
        ++all;
      }
    }
    return {c, all};
  }
  std::vector<int> counts() const {
    std::vector<int> c;
    for (const auto& [n, runs] : by_) c.push_back(n);
    return c;
  }

 private:
  std::map<int, std::map<std::pair<uint64_t, int>, std::vector<const ScaleRun*>>> by_;
  std::map<int, int> workers_;
  bool by_ranks_ = false;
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

// Steps per CPU-second of a worker while another of the run's workers runs at the same time
// on another core (worker_link.h, "co-running"); a 1-worker run has no such time: its solo
// figure. NaN with fewer than kMinCorun co-running samples: too few to say.
constexpr int64_t kMinCorun = 20;
double SharedRateOf(const ScaleRun& r) {
  if (r.ranks * r.threads == 1) return r.result.solo_steps_per_cpu_s;
  return r.result.corun_iterations >= kMinCorun ? r.result.corun_steps_per_cpu_s : NAN;
}

double RateOf(const ScaleRun& r) { return r.result.steps_per_s; }
double CpuRateOf(const ScaleRun& r) { return r.result.steps_per_cpu_s; }

std::string ContendedCell(const ByThreads& by, int n) {
  const auto [c, all] = by.Contended(n);
  if (c == 0) return "no";
  return all == 1 ? "**yes**" : "**yes " + std::to_string(c) + "/" + std::to_string(all) + "**";
}

// One row of scale.md's table: thread count n against the first thread count.
std::string ScaleMdRow(const ByThreads& by, int n, int first, unsigned ncores, bool ceiling) {
  const auto ttt_of = [](const ScaleRun& r) { return r.result.solved ? r.result.solved_at_s : NAN; };
  const double base_rate = by.Median(first, RateOf), base_ttt = by.Median(first, ttt_of);
  const double rate = by.Median(n, RateOf);
  const double speedup = rate / base_rate;
  // against what the cores allow: threads (or a ranks count's workers) beyond them add nothing
  const double efficiency =
      speedup * std::min<double>(by.Workers(first), ncores) / std::min<double>(by.Workers(n), ncores);
  const double ttt = by.Median(n, ttt_of);
  const double cpu_rate = by.Median(n, CpuRateOf);
  std::ostringstream md;
  md << "| " << by.Label(n) << " | " << Millions(rate) << " | " << Fixed(speedup, 2) << "x | " << Fixed(100.0 * efficiency, 0)
     << "% | " << Fixed(by.Median(n, [](const ScaleRun& r) { return r.result.updates_per_s; }), 0) << " | "
     << Fixed(by.Median(n, [](const ScaleRun& r) { return r.result.staleness_mean; }), 2) << " / "
     << Fixed(by.Median(n, [](const ScaleRun& r) { return r.result.staleness_p95; }), 0) << " | "
     << (std::isfinite(ttt) ? Fixed(ttt, 2) + " s" : std::string("not reached")) << " | "
     << (std::isfinite(ttt) && std::isfinite(base_ttt) ? Fixed(base_ttt / ttt, 2) + "x" : "-") << " |";
  for (int p = 0; p < algo::kNumPhases; ++p) {
    const double share = by.Median(n, [p](const ScaleRun& r) {
      return static_cast<size_t>(p) < r.result.phase_shares.size() ? r.result.phase_shares[p] : NAN;
    });
    md << ' ' << (std::isfinite(share) ? Fixed(100.0 * share, 1) + "%" : "-") << " |";
  }
  // the CPU columns (issue 25)
  md << ' ' << Percent(by.Median(n, [](const ScaleRun& r) { return r.result.cpu_of_usable; })) << " | "
     << Percent(by.Median(n, [](const ScaleRun& r) { return r.result.other_load; })) << " | " << Millions(cpu_rate)
     << " | "
     << Fixed(by.Median(n, [&](const ScaleRun& r) { return r.result.steps_per_cpu_s; }) / by.Median(first, CpuRateOf),
              2)
     << "x | " << Millions(by.Median(n, SharedRateOf)) << " | "
     << Fixed(by.Median(n, SharedRateOf) / by.Median(first, SharedRateOf), 2) << "x | "
     << Percent(by.Median(n, [](const ScaleRun& r) { return r.result.corun_share; })) << " | ";
  if (ceiling) {
    md << Percent(by.Median(n, [](const ScaleRun& r) { return r.result.steps_per_s / r.ceiling_steps_per_s; }))
       << " | "
       << Fixed(by.Median(n, [](const ScaleRun& r) { return r.result.steps_per_cpu_s / r.ceiling_steps_per_cpu_s; }),
                2)
       << "x | ";
  }
  md << ContendedCell(by, n) << " |\n";
  return md.str();
}

// The second table: where the workers' CPU time goes, and how much of its wall each got.
std::string CpuSharesRow(const ByThreads& by, int n) {
  std::ostringstream md;
  md << "| " << by.Label(n) << " | "
     << Percent(by.Median(n,
                          [](const ScaleRun& r) {
                            return r.result.worker_wall_s > 0 ? r.result.worker_cpu_s / r.result.worker_wall_s : NAN;
                          }))
     << " | " << Percent(by.Median(n, [](const ScaleRun& r) { return r.result.worker_cpu_min; })) << " |";
  for (int p = 0; p < algo::kNumPhases; ++p) {
    const double share = by.Median(n, [p](const ScaleRun& r) {
      return static_cast<size_t>(p) < r.result.phase_cpu_shares.size() ? r.result.phase_cpu_shares[p] : NAN;
    });
    md << ' ' << (std::isfinite(share) ? Fixed(100.0 * share, 1) + "%" : "-") << " |";
  }
  md << "\n";
  return md.str();
}

// scale.md: medians per thread count.
std::string ScaleMd(const ScaleOptions& options, const ScaleResult& out, const io::Config& reference,
                    const std::string& config_hash, unsigned ncores) {
  const bool by_ranks = !options.ranks.empty();
  const ByThreads by(out.runs, by_ranks);
  const int first = by_ranks ? options.ranks.front() : options.threads.front();
  std::ostringstream md;
  const std::string unit = by_ranks ? "rank count" : "thread count";
  md << "# Scaling study: `" << options.config_path << "`" << (by_ranks ? " over MPI ranks" : "") << "\n\n"
     << "`asyncrl scale " << options.config_path << "`, " << options.seeds << " seed(s) per " << unit << ", "
     << options.repeats << " round(s), " << io::FormatDouble(options.seconds) << " s per run"
     << (options.pin ? ", workers pinned" : "") << (options.quiet_machine ? ", --quiet-machine" : "")
     << (options.ceiling ? ", --ceiling" : "") << ", " << UtcNow("%Y-%m-%d %H:%M UTC") << ", " << ncores
     << " usable cores (" << CpuModel() << "), config sha256 " << config_hash
     << ". Medians over seeds and rounds; speedups against " << first << (by_ranks ? " rank(s)" : " thread(s)")
     << ". Efficiency is the speedup divided by min(worker threads, cores) (against the first count's): beyond "
     << ncores << " threads this machine measures oversubscription, not scaling. ";
  if (by_ranks) {
    md << "Ranks: each count R ran `" << options.mpirun << " -np R";
    for (const auto& a : options.mpirun_args) md << ' ' << a;
    md << " --bind-to none asyncrl train` (R = 1: `asyncrl train`, no MPI) with "
       << (options.split_threads ? std::to_string(options.threads.front()) + " worker threads dealt over the ranks"
                                 : std::to_string(options.threads.front()) + " worker threads per rank")
       << "; a row reads `R x threads per rank`. Its CPU figures are the whole job's (every rank, all threads, "
          "mpirun, start-up), measured by the study; steps/CPU-s is env steps per CPU second of the job. ";
  }
  md << "Time to target: wall seconds until the mean "
     << "of the last 100 episodes first reached " << io::FormatDouble(Resolve(reference).runtime.target_return)
     << (options.target_return ? " (the runs stopped there)" : " (the runs went on to the time limit)") << ".\n\n";
  if (options.per_core_baseline) md << PerCoreLine(out.runs);
  int contended = 0;
  for (const auto& run : out.runs) contended += run.result.contended ? 1 : 0;
  if (contended > 0) {
    md << "**Contended: " << contended << " of " << out.runs.size()
       << " runs shared the machine** (other processes used more than " << Fixed(100.0 * kMaxOtherLoad, 0)
       << "% of the usable cores, or the run got less than " << Fixed(100.0 * kMinCpuOfUsable, 0)
       << "% of the CPU its threads could use). Their steps/s and speedups are the host's as much as the "
          "runtime's: more threads win a larger share of the cores from the other processes. Read the "
          "steps/CPU-s ratio instead, or run again with --quiet-machine.\n\n";
  }
  md << (by_ranks ? "| ranks x threads" : "| threads") << " | env steps/s | speedup | efficiency | updates/s | staleness mean / p95 | time to target | its "
        "speedup |";
  for (int p = 0; p < algo::kNumPhases; ++p) md << ' ' << algo::PhaseName(static_cast<algo::Phase>(p)) << " |";
  md << " CPU of usable | other load | steps/CPU-s | its ratio | co-running steps/CPU-s | its ratio | co-running |"
     << (options.ceiling ? " of ceiling | CPU-s of ceiling |" : "") << " contended |";
  md << "\n|";
  for (int c = 0; c < 8 + algo::kNumPhases + 8 + (options.ceiling ? 2 : 0); ++c) md << " --- |";
  md << "\n";
  for (int n : by.counts()) md << ScaleMdRow(by, n, first, ncores, options.ceiling);
  md << "\nPhase shares are of the workers' wall time (a preempted thread's wait is charged to the "
        "phase it was in). Staleness: global updates applied by other workers between a worker's "
        "parameter sync and its own update. CPU of usable: the process's CPU seconds over wall x "
        "min(threads, usable cores). Other load: the share of the usable cores' time other processes used "
        "(/proc/stat less this process). steps/CPU-s: env steps per CPU second of the worker threads, and its ratio to "
     << first
     << " thread(s): what the runtime lost to sharing in the CPU time it got. Co-running steps/CPU-s: the same "
        "from the workers' timed iterations during which another worker of the run ran on another core at the "
        "same time (with 1 worker: from all its timed iterations), and its ratio: what a worker loses while "
        "another one works on the same parameters beside it. An idle machine shows that loss in steps/CPU-s "
        "too; a busy one hides it there, as the run's threads seldom run at once, but not in this column "
        "(docs/SCALING.md). Co-running: those iterations' share of the timed ones; '-' with fewer than "
     << kMinCorun << " of them.\n\n";
  if (options.ceiling) {
    md << "Ceiling per round (" << ncores << " independent 1-thread processes at once, summed steps/s):";
    for (const auto& c : out.ceilings) {
      md << " round " << c.round + 1 << " "
         << (c.error.empty() ? Millions(c.steps_per_s) + (c.contended ? " (contended)" : "") : "failed: " + c.error)
         << ";";
    }
    md << " \"of ceiling\" is each run's steps/s against its own round's ceiling; \"CPU-s of ceiling\" its "
          "steps per CPU-second against the ceiling processes' (the 1-thread rate per CPU-second when every core "
          "is busy, in the same minute and beside the same other load: the baseline that does not move with the "
          "machine's load, docs/SCALING.md).\n\n";
  }
  md << "Where the workers' CPU time goes (shares of the timed iterations that kept their core) and how much "
        "of its wall time a worker thread ran:\n\n"
     << (by_ranks ? "| ranks" : "| threads") << " | worker CPU / wall | least worker |";
  for (int p = 0; p < algo::kNumPhases; ++p) md << ' ' << algo::PhaseName(static_cast<algo::Phase>(p)) << " |";
  md << "\n|";
  for (int c = 0; c < 3 + algo::kNumPhases; ++c) md << " --- |";
  md << "\n";
  for (int n : by.counts()) md << CpuSharesRow(by, n);
  md << "\nFiles: `scale.csv` (every run), `scale.png` (plot)" << (options.ceiling ? ", `ceiling.csv`" : "")
     << ", one run directory per run.\n";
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

  // the cores this process may use (sched_getaffinity), not the machine's
  const unsigned ncores = static_cast<unsigned>(UsableCores());
  std::vector<ScaleRun> plan = PlanRuns(options, out.out_dir);
  progress << "asyncrl scale: " << options.config_path;
  if (options.ranks.empty()) {
    progress << ", threads";
    for (int n : options.threads) progress << ' ' << n;
  } else {
    progress << ", ranks";
    for (int r : options.ranks) progress << ' ' << r << 'x' << ThreadsPerRank(options, r);
  }
  progress << ", " << options.seeds << " seed(s), " << io::FormatDouble(options.seconds) << " s each, " << plan.size()
           << " runs, " << ncores << " cores -> " << out.out_dir << std::endl;
  TrainRuns(options, base, std::move(plan), out, progress);

  const std::string csv_path = (fs::path(out.out_dir) / "scale.csv").string();
  io::WriteFileAtomic(csv_path, ScaleCsv(options, out, config_hash, ncores));
  if (options.ceiling) io::WriteFileAtomic((fs::path(out.out_dir) / "ceiling.csv").string(), CeilingCsv(out));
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
