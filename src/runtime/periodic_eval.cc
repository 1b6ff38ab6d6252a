#include "asyncrl/runtime/periodic_eval.h"

#include <chrono>
#include <exception>

#include "asyncrl/runtime/factory.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

// how often the thread looks at the step count: far below the time any config takes for
// every_steps steps, and a few hundred cheap wake-ups a second at most
constexpr auto kPollInterval = std::chrono::milliseconds(2);

}  // namespace

const std::vector<std::string>& PeriodicEval::CsvHeader() {
  static const std::vector<std::string> header = {"global_steps", "wall_s",     "due_steps",  "episodes",
                                                  "mean_return",  "std_return", "min_return", "max_return",
                                                  "mean_length",  "eval_s",     "policy",     "epsilon"};
  return header;
}

EvalOptions PeriodicEval::OptionsFor(const io::Config& config) {
  EvalOptions o;
  o.episodes = config.eval.episodes;
  o.seed = config.eval.seed;
  o.mode = EvalMode::kGreedy;
  o.epsilon = EvalEpsilonFor(config);
  return o;
}

PeriodicEval::PeriodicEval(const io::Config& config, const std::string& csv_path, EvalSource source, bool append,
                           PeriodicEvalState resume, std::function<void(const std::string&)> on_error)
    : every_(config.eval.every_steps),
      options_(OptionsFor(config)),
      source_(std::move(source)),
      on_error_(std::move(on_error)),
      evaluator_(config),
      params_(evaluator_.model().num_params()),
      csv_(csv_path, CsvHeader(), append),
      state_(resume) {
  ASYNCRL_CHECK(every_ > 0);
  ValidateEvalOptions(options_);
}

PeriodicEval::~PeriodicEval() { Stop(false); }

void PeriodicEval::Start() {
  ASYNCRL_CHECK(!thread_.joinable());
  thread_ = std::thread([this] { Loop(); });
}

void PeriodicEval::Stop(bool finish) {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    finish_ = finish;
  }
  if (!finish) abandon_.store(true, std::memory_order_relaxed);
  wake_.notify_all();
  thread_.join();
}

PeriodicEvalState PeriodicEval::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return state_;
}

std::vector<uint8_t> PeriodicEval::SaveState() const {
  const PeriodicEvalState s = state();
  ByteWriter w;
  w.WriteI64(s.rows);
  w.WriteI64(s.last_due);
  return w.Take();
}

PeriodicEvalState PeriodicEval::RestoreState(std::span<const uint8_t> bytes, const std::string& what) {
  ByteReader r(bytes, what + " (eval)");
  PeriodicEvalState s;
  s.rows = r.ReadI64();
  s.last_due = r.ReadI64();
  r.ExpectEnd();
  if (s.rows < 0 || s.last_due < 0) r.Fail(Format("implausible eval counters ", s.rows, ", ", s.last_due));
  return s;
}

void PeriodicEval::Loop() {
  try {
    while (true) {
      {
        std::unique_lock<std::mutex> lock(mu_);
        wake_.wait_for(lock, kPollInterval, [this] { return stop_; });
        if (stop_) break;
      }
      const int64_t steps = source_.global_steps();
      if (steps / every_ * every_ > state().last_due) Evaluate(steps);
    }
    bool finish;
    {
      std::lock_guard<std::mutex> lock(mu_);
      finish = finish_;
    }
    if (finish) {
      const int64_t steps = source_.global_steps();
      if (steps / every_ * every_ > state().last_due) Evaluate(steps);
    }
  } catch (const Cancelled&) {
    // stopped mid-evaluation: no row
  } catch (const std::exception& e) {
    if (on_error_) on_error_(std::string("evaluator: ") + e.what());
  }
}

void PeriodicEval::Evaluate(int64_t steps) {
  const int64_t due = steps / every_ * every_;
  const double wall = source_.wall_s();
  source_.read_params(params_.data());
  const auto on_episode = [this](int, const EpisodeOutcome&) {
    if (abandon_.load(std::memory_order_relaxed)) throw Cancelled{};
  };
  const EvalResult r = evaluator_.Run(params_, options_, on_episode);
  csv_.Row({std::to_string(steps), io::FormatDouble(wall), std::to_string(due), std::to_string(r.episodes.size()),
            io::FormatDouble(r.stats.mean), io::FormatDouble(r.stats.std), io::FormatDouble(r.stats.min),
            io::FormatDouble(r.stats.max), io::FormatDouble(r.stats.mean_length), io::FormatDouble(r.wall_s),
            EvalModeName(options_.mode), io::FormatDouble(options_.epsilon)});
  csv_.Flush();
  std::lock_guard<std::mutex> lock(mu_);
  ++state_.rows;
  state_.last_due = due;
}

}  // namespace asyncrl::runtime
