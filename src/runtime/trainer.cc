#include "asyncrl/runtime/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "asyncrl/algo/a3c.h"
#include "asyncrl/env/env.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/optim/param_server.h"
#include "asyncrl/runtime/console.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "asyncrl/util/sha256.h"

namespace asyncrl::runtime {
namespace {

using Clock = std::chrono::steady_clock;

// Set by the signal handler (atomic, lock-free: async-signal-safe).
std::atomic<int> g_signal{0};
extern "C" void OnStopSignal(int signum) { g_signal.store(signum, std::memory_order_relaxed); }

// Seed streams, so that every derived seed is distinct.
constexpr uint64_t kStreamInit = 1;
constexpr uint64_t kStreamEnv = 1000;
constexpr uint64_t kStreamWorker = 100000;

nn::InitKind ParseInit(const std::string& name) {
  if (name == "orthogonal") return nn::InitKind::kOrthogonal;
  if (name == "xavier") return nn::InitKind::kXavier;
  if (name == "he") return nn::InitKind::kHe;
  throw InputError("model.init: '" + name + "' is not one of orthogonal, xavier, he");
}

nn::ModelSpec MakeModelSpec(const io::Config& config) {
  nn::ModelSpec spec;
  spec.torso = config.model.torso;
  spec.hidden = config.model.hidden;
  spec.activation = config.model.activation;
  spec.lstm = config.model.lstm;
  spec.init = ParseInit(config.model.init);
  spec.policy_gain = config.model.policy_gain;
  spec.value_gain = config.model.value_gain;
  spec.head = nn::HeadKind::kPolicyValue;
  return spec;
}

algo::A3COptions MakeA3COptions(const io::Config& config) {
  algo::A3COptions o;
  o.t_max = config.a3c.t_max;
  o.gamma = config.a3c.gamma;
  o.entropy_beta = config.a3c.entropy_beta;
  o.value_coef = config.a3c.value_coef;
  return o;
}

enum class StopReason : int { kNone = 0, kMaxSteps, kMaxSeconds, kTarget, kSignal, kNonFinite, kError };
const char* StopName(StopReason r) {
  switch (r) {
    case StopReason::kNone: return "none";
    case StopReason::kMaxSteps: return "max_steps";
    case StopReason::kMaxSeconds: return "max_seconds";
    case StopReason::kTarget: return "target_return";
    case StopReason::kSignal: return "signal";
    case StopReason::kNonFinite: return "nonfinite";
    case StopReason::kError: return "error";
  }
  return "none";
}

// Loss and gradient statistics of one worker, summed over a log interval.
struct IntervalStats {
  double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, grad_norm = 0.0;
  int64_t samples = 0, updates = 0;
  void Add(const IntervalStats& o) {
    policy_loss += o.policy_loss;
    value_loss += o.value_loss;
    entropy += o.entropy;
    grad_norm += o.grad_norm;
    samples += o.samples;
    updates += o.updates;
  }
};

struct EpisodeRow {
  double wall_s;
  int64_t global_steps;
  int worker;
  double ret;
  int64_t length;
};

// State shared by the workers and the main thread.
class Shared {
 public:
  Shared(const io::Config& config, size_t num_params, Clock::time_point start)
      : server(num_params, {static_cast<float>(config.optim.rms_decay), static_cast<float>(config.optim.rms_eps)}),
        schedule(optim::LrSchedule::Parse(config.optim.lr_schedule), config.optim.lr,
                 config.optim.lr_anneal_steps),
        start_(start),
        target_(config.runtime.target_return),
        stop_on_target_(config.runtime.stop_on_target),
        max_steps_(config.runtime.max_steps) {}

  optim::ParamServer server;        // racy by design inside, atomic counters
  const optim::LrSchedule schedule;  // immutable

  double Elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  // first reason wins (atomic)
  void RequestStop(StopReason r) {
    int expected = 0;
    stop_.compare_exchange_strong(expected, static_cast<int>(r), std::memory_order_relaxed);
  }
  bool stopping() const { return stop_.load(std::memory_order_relaxed) != 0; }
  StopReason reason() const { return static_cast<StopReason>(stop_.load(std::memory_order_relaxed)); }

  void CheckStepLimit(int64_t global_steps) {
    if (max_steps_ > 0 && global_steps >= max_steps_) RequestStop(StopReason::kMaxSteps);
  }

  void EpisodeFinished(int worker, double ret, int64_t length) {
    const double wall = Elapsed();
    const int64_t steps = server.global_steps();
    std::lock_guard<std::mutex> lock(episodes_mu_);
    pending_.push_back({wall, steps, worker, ret, length});
    last100_.push_back(ret);
    sum100_ += ret;
    if (last100_.size() > 100) {
      sum100_ -= last100_.front();
      last100_.pop_front();
    }
    ++episodes_;
    if (last100_.size() == 100) {
      const double mean = sum100_ / 100.0;
      best100_ = std::max(best100_, mean);
      if (!solved_ && std::isfinite(target_) && mean >= target_) {
        solved_ = true;
        solved_at_s_ = wall;
        solved_at_steps_ = steps;
        if (stop_on_target_) RequestStop(StopReason::kTarget);
      }
    }
  }

  struct EpisodeSnapshot {
    int64_t episodes = 0;
    double mean100 = NAN, best100 = NAN;
    bool solved = false;
    double solved_at_s = 0.0;
    int64_t solved_at_steps = 0;
  };
  EpisodeSnapshot Episodes(std::vector<EpisodeRow>* drain) {
    std::lock_guard<std::mutex> lock(episodes_mu_);
    EpisodeSnapshot s;
    s.episodes = episodes_;
    if (!last100_.empty()) s.mean100 = sum100_ / static_cast<double>(last100_.size());
    s.best100 = best100_;
    s.solved = solved_;
    s.solved_at_s = solved_at_s_;
    s.solved_at_steps = solved_at_steps_;
    if (drain != nullptr) {
      drain->assign(pending_.begin(), pending_.end());
      pending_.clear();
    }
    return s;
  }

  std::atomic<int64_t> nonfinite_updates{0};  // atomic

  void RecordError(const std::string& message) {
    std::lock_guard<std::mutex> lock(error_mu_);
    if (error_.empty()) error_ = message;
  }
  std::string error() {
    std::lock_guard<std::mutex> lock(error_mu_);
    return error_;
  }

 private:
  const Clock::time_point start_;
  const double target_;
  const bool stop_on_target_;
  const int64_t max_steps_;
  std::atomic<int> stop_{0};  // atomic: a StopReason

  std::mutex episodes_mu_;  // guards the fields below up to the next blank line
  std::vector<EpisodeRow> pending_;
  std::deque<double> last100_;
  double sum100_ = 0.0;
  double best100_ = -INFINITY;
  int64_t episodes_ = 0;
  bool solved_ = false;
  double solved_at_s_ = 0.0;
  int64_t solved_at_steps_ = 0;

  std::mutex error_mu_;  // guards error_
  std::string error_;
};

// One worker thread's end of the runtime.
class Slot : public algo::WorkerContext {
 public:
  Slot(Shared& shared, int id, float clip_norm, int max_nonfinite)
      : shared_(shared), id_(id), clip_norm_(clip_norm), max_nonfinite_(max_nonfinite) {}

  void SyncParams(float* dst) override { shared_.server.Sync(dst); }

  bool SubmitGradient(float* grad, int64_t env_steps, const algo::LossStats& stats) override {
    const size_t n = shared_.server.size();
    const float norm = optim::ClipByGlobalNorm(grad, n, clip_norm_);
    const bool finite = std::isfinite(norm) && std::isfinite(stats.policy_loss) && std::isfinite(stats.value_loss);
    if (!finite) {
      // the update never reaches the server; the steps were still taken
      shared_.nonfinite_updates.fetch_add(1, std::memory_order_relaxed);
      shared_.CheckStepLimit(shared_.server.AddSteps(env_steps));
      if (++consecutive_nonfinite_ >= max_nonfinite_) {
        shared_.RecordError(Format("worker ", id_, ": ", consecutive_nonfinite_,
                                   " consecutive non-finite losses or gradients (runtime.max_nonfinite = ",
                                   max_nonfinite_, "); lower optim.lr or check the env's rewards"));
        shared_.RequestStop(StopReason::kNonFinite);
      }
      return false;
    }
    consecutive_nonfinite_ = 0;
    const float lr = shared_.schedule.At(shared_.server.global_steps());
    shared_.server.Apply(grad, lr);
    const int64_t t = shared_.server.AddUpdate(env_steps);
    {
      std::lock_guard<std::mutex> lock(mu_);
      stats_.policy_loss += stats.policy_loss;
      stats_.value_loss += stats.value_loss;
      stats_.entropy += stats.entropy * stats.samples;
      stats_.grad_norm += norm;
      stats_.samples += stats.samples;
      stats_.updates += 1;
    }
    shared_.CheckStepLimit(t);
    return true;
  }

  void EpisodeFinished(double episode_return, int64_t length) override {
    shared_.EpisodeFinished(id_, episode_return, length);
  }

  IntervalStats TakeStats() {
    std::lock_guard<std::mutex> lock(mu_);
    IntervalStats s = stats_;
    stats_ = {};
    return s;
  }

 private:
  Shared& shared_;
  const int id_;
  const float clip_norm_;
  const int max_nonfinite_;
  int consecutive_nonfinite_ = 0;  // owned by the worker thread
  std::mutex mu_;                  // guards stats_ (worker adds, main thread takes)
  IntervalStats stats_;
};

std::string Sha256OfParams(const optim::ParamServer& server) {
  return Sha256::Hex(server.params(), server.size() * sizeof(float));
}

}  // namespace

io::Config Resolve(const io::Config& config) {
  io::Config c = config;
  const env::EnvSpec spec = env::SpecOf(c.env.id);
  if (std::isnan(c.runtime.target_return) && spec.has_reward_threshold) c.runtime.target_return = spec.reward_threshold;
  if (c.optim.lr_schedule == "linear" && c.optim.lr_anneal_steps == 0) c.optim.lr_anneal_steps = c.runtime.max_steps;
  return c;
}

void CheckRunnable(const io::Config& config) {
  io::Validate(config);
  if (config.algo != "a3c") throw InputError("algo: '" + config.algo + "' is not implemented yet (one of: a3c)");
  std::unique_ptr<env::Env> env;
  try {
    env = env::Make(config.env.id, config.env.max_episode_steps);
  } catch (const InputError& e) {
    throw InputError(std::string("env.id: ") + e.what());
  }
  if (!env->action_space().discrete()) {
    throw InputError(Format("env.id: ", config.env.id, " has a continuous action space (",
                            env->action_space().ToString(), "); algo a3c needs Discrete(n) for now"));
  }
  nn::Model model(MakeModelSpec(config), nn::Shape{env->observation_space().shape}, env->action_space().n);
  const io::Config resolved = Resolve(config);
  optim::LrSchedule(optim::LrSchedule::Parse(resolved.optim.lr_schedule), resolved.optim.lr,
                    resolved.optim.lr_anneal_steps);
}

int ExitCode(const TrainResult& result) {
  if (result.stop_reason == "signal") return 130;
  if (result.stop_reason == "nonfinite" || result.stop_reason == "error") return 1;
  return 0;
}

TrainResult Train(const io::Config& raw_config, const TrainOptions& options) {
  CheckRunnable(raw_config);
  const io::Config config = Resolve(raw_config);
  const nn::ModelSpec model_spec = MakeModelSpec(config);
  const int threads = config.runtime.threads;

  // build everything a worker needs before the run directory exists and before any thread
  // starts: nothing allocates inside the rollout loop
  std::vector<std::unique_ptr<algo::A3CWorker>> workers;
  for (int i = 0; i < threads; ++i) {
    workers.push_back(std::make_unique<algo::A3CWorker>(
        MakeA3COptions(config), model_spec, env::Make(config.env.id, config.env.max_episode_steps),
        DeriveSeed(config.runtime.seed, kStreamEnv + i), DeriveSeed(config.runtime.seed, kStreamWorker + i)));
  }
  nn::Model& model0 = workers[0]->model();
  model0.Init(DeriveSeed(config.runtime.seed, kStreamInit));

  io::CreateRunDir(options.run_dir);
  const std::filesystem::path dir(options.run_dir);
  io::WriteFileAtomic((dir / "config.yaml").string(), io::ToYaml(config));

  const auto start = Clock::now();
  Shared shared(config, model0.num_params(), start);
  shared.server.Initialise(model0.params());

  io::CsvWriter metrics((dir / "metrics.csv").string(),
                        {"wall_s", "global_steps", "updates", "episodes", "mean_return_100", "steps_per_s",
                         "policy_loss", "value_loss", "entropy", "grad_norm", "lr", "nonfinite_updates"});
  io::CsvWriter episodes_csv((dir / "episodes.csv").string(), {"wall_s", "global_steps", "worker", "return", "length"});

  std::vector<std::unique_ptr<Slot>> slots;
  for (int i = 0; i < threads; ++i) {
    slots.push_back(std::make_unique<Slot>(shared, i, static_cast<float>(config.optim.clip_norm),
                                           config.runtime.max_nonfinite));
  }

  struct sigaction old_int {}, old_term {};
  if (options.handle_signals) {
    g_signal.store(0);
    struct sigaction sa {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
  }

  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (int i = 0; i < threads; ++i) {
    pool.emplace_back([&shared, &workers, &slots, i] {
      try {
        while (!shared.stopping()) workers[i]->RunIteration(*slots[i]);
      } catch (const std::exception& e) {
        shared.RecordError(Format("worker ", i, ": ", e.what()));
        shared.RequestStop(StopReason::kError);
      }
    });
  }

  StatusLine status(options.console == TrainOptions::Console::kAuto    ? StatusLine::Mode::kAuto
                    : options.console == TrainOptions::Console::kLive  ? StatusLine::Mode::kLive
                    : options.console == TrainOptions::Console::kPlain ? StatusLine::Mode::kPlain
                                                                       : StatusLine::Mode::kQuiet);
  std::vector<EpisodeRow> rows;
  double last_wall = 0.0;
  int64_t last_steps = 0;
  auto log_interval = [&](bool final_row) {
    const double wall = shared.Elapsed();
    const int64_t steps = shared.server.global_steps();
    const int64_t updates = shared.server.updates();
    const auto ep = shared.Episodes(&rows);
    for (const auto& r : rows) {
      episodes_csv.Row({io::FormatDouble(r.wall_s), std::to_string(r.global_steps), std::to_string(r.worker),
                        io::FormatDouble(r.ret), std::to_string(r.length)});
    }
    episodes_csv.Flush();
    IntervalStats sum;
    for (auto& s : slots) sum.Add(s->TakeStats());
    const double dt = wall - last_wall;
    const double rate = dt > 0 ? static_cast<double>(steps - last_steps) / dt : 0.0;
    const double n = std::max<double>(1.0, static_cast<double>(sum.samples));
    const float lr = shared.schedule.At(steps);
    if (dt > 1e-3 || final_row) {
      metrics.Row({io::FormatDouble(wall), std::to_string(steps), std::to_string(updates), std::to_string(ep.episodes),
                   io::FormatDouble(ep.mean100), io::FormatDouble(rate), io::FormatDouble(sum.policy_loss / n),
                   io::FormatDouble(sum.value_loss / n), io::FormatDouble(sum.entropy / n),
                   io::FormatDouble(sum.updates > 0 ? sum.grad_norm / static_cast<double>(sum.updates) : NAN),
                   io::FormatDouble(lr), std::to_string(shared.nonfinite_updates.load())});
      metrics.Flush();
    }
    StatusLine::Figures f;
    f.wall_s = wall;
    f.global_steps = steps;
    f.steps_per_s = rate;
    f.episodes = ep.episodes;
    f.mean100 = ep.mean100;
    f.target = config.runtime.target_return;
    f.lr = lr;
    f.max_steps = config.runtime.max_steps;
    f.max_seconds = config.runtime.max_seconds;
    status.Show(f);
    last_wall = wall;
    last_steps = steps;
  };

  const auto log_every = std::chrono::duration<double>(config.runtime.log_every_s);
  auto next_log = start + std::chrono::duration_cast<Clock::duration>(log_every);
  while (!shared.stopping()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (options.handle_signals && g_signal.load(std::memory_order_relaxed) != 0) shared.RequestStop(StopReason::kSignal);
    if (config.runtime.max_seconds > 0 && shared.Elapsed() >= config.runtime.max_seconds) {
      shared.RequestStop(StopReason::kMaxSeconds);
    }
    if (Clock::now() >= next_log) {
      log_interval(false);
      next_log += std::chrono::duration_cast<Clock::duration>(log_every);
    }
  }
  for (auto& t : pool) t.join();
  log_interval(true);
  status.Finish();
  if (options.handle_signals) {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }

  TrainResult result;
  const auto ep = shared.Episodes(nullptr);
  result.solved = ep.solved;
  result.solved_at_s = ep.solved_at_s;
  result.solved_at_steps = ep.solved_at_steps;
  result.final_mean_return_100 = ep.mean100;
  result.best_mean_return_100 = ep.best100;
  result.global_steps = shared.server.global_steps();
  result.updates = shared.server.updates();
  result.episodes = ep.episodes;
  result.nonfinite_updates = shared.nonfinite_updates.load();
  result.wall_s = shared.Elapsed();
  result.steps_per_s = result.wall_s > 0 ? static_cast<double>(result.global_steps) / result.wall_s : 0.0;
  result.threads = threads;
  result.stop_reason = StopName(shared.reason());
  result.error = shared.error();
  result.params_sha256 = Sha256OfParams(shared.server);

  io::JsonObject summary;
  summary.Add("solved", result.solved)
      .Add("solved_at_s", result.solved ? result.solved_at_s : NAN)
      .Add("solved_at_steps", result.solved ? result.solved_at_steps : int64_t{-1})
      .Add("final_mean_return_100", result.final_mean_return_100)
      .Add("best_mean_return_100", result.best_mean_return_100)
      .Add("target_return", config.runtime.target_return)
      .Add("global_steps", result.global_steps)
      .Add("updates", result.updates)
      .Add("episodes", result.episodes)
      .Add("nonfinite_updates", result.nonfinite_updates)
      .Add("wall_s", result.wall_s)
      .Add("steps_per_s", result.steps_per_s)
      .Add("threads", result.threads)
      .Add("algo", config.algo)
      .Add("env_id", config.env.id)
      .Add("seed", static_cast<int64_t>(config.runtime.seed))
      .Add("model", model0.Signature())
      .Add("stop_reason", result.stop_reason)
      .Add("params_sha256", result.params_sha256);
  if (!result.error.empty()) summary.Add("error", result.error);
  io::WriteFileAtomic((dir / "summary.json").string(), summary.ToString());
  return result;
}

}  // namespace asyncrl::runtime
