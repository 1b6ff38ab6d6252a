// asyncrl.train / resume / evaluate: runtime::Train, Resume and Evaluate with the GIL
// released, the CLI's resolution path (config, overrides, plugins, run directory), and a
// Python callback fed from the session's main thread through a queue.
//
// The session runs on a C++ thread of its own while the calling Python thread waits on a
// queue with the GIL released, taking it only to call the callback with each metrics row
// (and to check for signals): neither the workers nor the session's main thread ever wait
// for the GIL on the callback's account (a Python env's own steps aside, python_env.cc).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "asyncrl/env/plugin.h"
#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/report.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/runtime/transfer.h"
#include "asyncrl/util/error.h"
#include "bindings.h"
#include "python_env.h"

namespace py = pybind11;

namespace asyncrl::python {
namespace {

namespace fs = std::filesystem;
using runtime::TrainOptions;
using runtime::TrainResult;

TrainOptions::Console ConsoleOf(const std::string& name) {
  if (name == "auto") return TrainOptions::Console::kAuto;
  if (name == "live") return TrainOptions::Console::kLive;
  if (name == "plain") return TrainOptions::Console::kPlain;
  if (name == "quiet") return TrainOptions::Console::kQuiet;
  throw InputError("console must be auto, live, plain or quiet, not '" + name + "'");
}

// Paths of plugins made absolute (as the CLI records them), then loaded.
std::vector<std::string> LoadedPlugins(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    const fs::path canonical = fs::canonical(p, ec);
    out.push_back(ec ? fs::absolute(p).lexically_normal().string() : canonical.string());
  }
  try {
    env::LoadPlugins(out);
  } catch (const InputError& e) {
    throw InputError(std::string("env.plugins: ") + e.what());
  }
  return out;
}

// metrics.csv text -> a Python number: the count columns as int, the rest as float
py::object Cell(const std::string& column, const std::string& text) {
  const bool count = column == "global_steps" || column == "updates" || column == "episodes" ||
                     column == "nonfinite_updates" || column == "interval_episodes";
  try {
    if (count) return py::int_(std::stoll(text));
    return py::float_(std::stod(text));
  } catch (const std::exception&) {
    return py::float_(std::stod("nan"));
  }
}

struct Row {
  const std::vector<std::string>* columns;  // MetricsHeader() or LegacyMetricsHeader(): static
  std::vector<std::string> cells;
};

// Runs `run` (a session given its hooks) to its end on a thread of its own, while this
// thread waits with the GIL released and takes it only to feed the callback (when there is
// one) and, every 50 ms, to let Python handle a signal that came while Python's own handler
// was in place (before the session's SignalGuard, or after it): that KeyboardInterrupt also
// stops the run with its checkpoint. Rethrows what the session threw; an exception raised
// by the callback or a signal handler is raised after the session ended.
TrainResult Drive(const py::object& callback,
                  const std::function<TrainResult(const decltype(TrainOptions::on_metrics_row)&,
                                                  const decltype(TrainOptions::stop_requested)&)>& run) {
  std::mutex mu;  // guards rows, done
  std::condition_variable cv;
  std::deque<Row> rows;
  bool done = false;
  std::atomic<bool> stop{false};
  TrainResult result;
  std::exception_ptr error;

  decltype(TrainOptions::on_metrics_row) on_row;
  if (!callback.is_none()) {
    on_row = [&](const std::vector<std::string>& columns, const std::vector<std::string>& cells) {
      {
        std::lock_guard<std::mutex> lock(mu);
        rows.push_back(Row{&columns, cells});
      }
      cv.notify_one();
    };
  }
  const auto stop_requested = [&] { return stop.load(std::memory_order_relaxed); };
  std::thread session([&] {
    try {
      result = run(on_row, stop_requested);
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      done = true;
    }
    cv.notify_one();
  });

  std::optional<py::error_already_set> raised;
  bool finished = false;
  while (!finished) {
    std::deque<Row> batch;
    {
      py::gil_scoped_release nogil;
      std::unique_lock<std::mutex> lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done || !rows.empty(); });
      batch.swap(rows);
      finished = done;
    }
    for (const Row& row : batch) {
      if (stop.load() || raised) break;
      py::dict d;
      for (size_t i = 0; i < row.cells.size() && i < row.columns->size(); ++i) {
        d[py::str((*row.columns)[i])] = Cell((*row.columns)[i], row.cells[i]);
      }
      try {
        const py::object answer = callback(d);
        if (!answer.is_none() && !answer.cast<bool>()) stop.store(true);
      } catch (py::error_already_set& e) {
        raised.emplace(std::move(e));
        stop.store(true);
      }
    }
    if (!raised && PyErr_CheckSignals() != 0) {
      raised.emplace();  // fetches the handler's exception (KeyboardInterrupt)
      stop.store(true);
    }
  }
  {
    py::gil_scoped_release nogil;
    session.join();
  }
  ReapThreadStates();  // the workers' (a Python env's)
  if (error) std::rethrow_exception(error);
  if (raised) throw std::move(*raised);
  return result;
}

// What every session's end shares: curves.png and report.md like the CLI (their failure is
// a warning), then the stop reason as Python sees it.
void Conclude(const TrainResult& r, const std::string& run_dir, bool report) {
  if (report) {
    py::gil_scoped_release nogil;
    try {
      const runtime::ReportResult rep = runtime::WriteReport(run_dir);
      if (!rep.plotted) std::fprintf(stderr, "asyncrl: %s\n", rep.plot_error.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "asyncrl: curves.png and report.md were not written: %s\n", e.what());
    }
  }
  if (r.stop_reason == "signal") {
    const std::string message = "asyncrl: stopped by a signal at " + std::to_string(r.global_steps) +
                                " steps; checkpoint " + r.last_checkpoint + " (asyncrl.resume('" + run_dir +
                                "') continues)";
    PyErr_SetString(PyExc_KeyboardInterrupt, message.c_str());
    throw py::error_already_set();
  }
  if (r.stop_reason == "error" || r.stop_reason == "nonfinite") {
    // a Python env's exception as itself (its traceback is also the run's error line)
    if (RaiseEnvFailure()) throw py::error_already_set();
    throw std::runtime_error("asyncrl: the run stopped (" + r.stop_reason + "): " + r.error +
                             (r.last_checkpoint.empty() ? "" : "; checkpoint " + r.last_checkpoint));
  }
}

// A session's failure before or outside its stop conditions: an env's own exception first.
[[noreturn]] void Rethrow() {
  try {
    throw;
  } catch (const py::error_already_set&) {
    throw;
  } catch (const InputError& e) {
    if (RaiseEnvFailure()) throw py::error_already_set();
    throw py::value_error(e.what());
  } catch (const IoError& e) {
    PyErr_SetString(PyExc_OSError, e.what());
    throw py::error_already_set();
  } catch (const std::exception& e) {
    if (RaiseEnvFailure()) throw py::error_already_set();
    throw std::runtime_error(e.what());
  }
}

// Main thread only: elsewhere Python's own SIGINT handling is left alone (a signal handler
// in Python only ever runs on the main thread).
bool OnMainThread() {
  py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

// asyncrl.train: config file (or "" for defaults) and its overrides, the CLI's way.
std::string Train(const std::string& config_path, const std::vector<std::string>& overrides, const std::string& run_dir,
                  const std::string& console, const py::object& callback, bool report) {
  ClearEnvFailure();
  const bool signals = OnMainThread();
  TrainOptions options;
  try {
    io::Config config =
        config_path.empty() ? io::ParseConfig("", "", overrides) : io::LoadConfigFile(config_path, overrides);
    config.env.plugins = LoadedPlugins(config.env.plugins);
    options.config_path = config_path;
    options.run_dir = !run_dir.empty() ? run_dir
                      : !config.runtime.run_dir.empty()
                          ? config.runtime.run_dir
                          : io::DefaultRunDir(config_path.empty() ? "python" : config_path);
    options.console = ConsoleOf(console);
    options.handle_signals = signals;
    {
      py::gil_scoped_release nogil;  // CheckRunnable builds an env: a Python env takes the GIL itself
      runtime::CheckRunnable(config);
      runtime::CheckTransfer(config);
      io::CreateRunDir(options.run_dir);
    }
    if (options.console != TrainOptions::Console::kQuiet) {
      std::fprintf(stderr, "asyncrl train: %s on %s, %d %s, seed %llu -> %s\n", config.algo.c_str(),
                   config.env.id.c_str(), config.runtime.threads, config.runtime.threads == 1 ? "thread" : "threads",
                   static_cast<unsigned long long>(config.runtime.seed), options.run_dir.c_str());
    }
    const TrainResult r = Drive(callback, [&](const auto& on_row, const auto& stop) {
      TrainOptions o = options;
      o.on_metrics_row = on_row;
      o.stop_requested = stop;
      return runtime::Train(config, o);
    });
    Conclude(r, options.run_dir, report);
  } catch (...) {
    Rethrow();
  }
  return options.run_dir;
}

// asyncrl.resume: the run-length keys that may change, as `asyncrl resume`.
std::string Resume(const std::string& run_dir, std::optional<int64_t> max_steps, std::optional<double> max_seconds,
                   std::optional<double> target_return, std::optional<int> threads, const std::string& console,
                   const py::object& callback, bool report) {
  ClearEnvFailure();
  runtime::ResumeOptions options;
  options.run_dir = run_dir;
  options.max_steps = max_steps;
  options.max_seconds = max_seconds;
  options.target_return = target_return;
  options.threads = threads;
  options.handle_signals = OnMainThread();
  try {
    options.console = ConsoleOf(console);
    // the plugins the run trained with, before its env id is looked up
    const fs::path yaml = fs::path(run_dir) / "config.yaml";
    std::error_code ec;
    if (fs::is_regular_file(yaml, ec)) LoadedPlugins(io::LoadConfigFile(yaml.string()).env.plugins);
    const TrainResult r = Drive(callback, [&](const auto& on_row, const auto& stop) {
      runtime::ResumeOptions o = options;
      o.on_metrics_row = on_row;
      o.stop_requested = stop;
      return runtime::Resume(o);
    });
    Conclude(r, run_dir, report);
  } catch (...) {
    Rethrow();
  }
  return run_dir;
}

runtime::EvalMode ModeOf(const std::string& name) {
  if (name == "greedy") return runtime::EvalMode::kGreedy;
  if (name == "sample") return runtime::EvalMode::kSample;
  if (name == "random") return runtime::EvalMode::kRandom;
  throw InputError("policy must be greedy, sample or random, not '" + name + "'");
}

// asyncrl.evaluate: `asyncrl eval`'s episodes and eval.json (in a run directory, or at json).
std::string Evaluate(const std::string& target, int episodes, const std::string& policy_mode, uint64_t seed,
                     double epsilon, int noop_max, const std::string& video, const std::string& json) {
  ClearEnvFailure();
  try {
    runtime::EvalOptions o;
    o.episodes = episodes;
    o.mode = ModeOf(policy_mode);
    o.seed = seed;
    o.epsilon = epsilon;
    o.noop_max = noop_max;
    o.video_path = video;
    runtime::ValidateEvalOptions(o);
    std::string text;
    {
      py::gil_scoped_release nogil;
      const runtime::Policy policy = runtime::LoadPolicy(target);
      const runtime::EvalResult r = runtime::Evaluate(policy, o);
      text = runtime::EvalJson(policy, o, r);
      std::string out = json;
      if (out.empty() && !policy.run_dir.empty()) out = (fs::path(policy.run_dir) / "eval.json").string();
      if (!out.empty()) io::WriteFileAtomic(out, text);
    }
    return text;
  } catch (...) {
    Rethrow();
  }
}

}  // namespace

void BindTrainer(py::module_& m) {
  m.def("_train", &Train, py::arg("config_path"), py::arg("overrides"), py::arg("run_dir"), py::arg("console"),
        py::arg("callback"), py::arg("report"),
        "Trains like `asyncrl train`; returns the run directory (asyncrl.train wraps it).");
  m.def("_resume", &Resume, py::arg("run_dir"), py::arg("max_steps"), py::arg("max_seconds"), py::arg("target_return"),
        py::arg("threads"), py::arg("console"), py::arg("callback"), py::arg("report"),
        "Continues a run like `asyncrl resume`; returns its directory (asyncrl.resume wraps it).");
  m.def("_evaluate", &Evaluate, py::arg("target"), py::arg("episodes"), py::arg("policy"), py::arg("seed"),
        py::arg("epsilon"), py::arg("noop_max"), py::arg("video"), py::arg("json"),
        "Evaluates like `asyncrl eval`; returns eval.json's text (asyncrl.evaluate wraps it).");
  m.def("_config_keys", &io::ConfigKeys);
}

}  // namespace asyncrl::python
