#include "asyncrl/runtime/report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/io/csv_reader.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/python.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

// summary.json / eval.json, read with nlohmann-json (both are small: eval.json's
// per-episode returns are at most eval.episodes numbers); a missing file is null
nlohmann::json ReadJson(const fs::path& path) { return io::ReadJsonFile(path.string(), /*missing_ok=*/true); }

// the value of key, if the node is an object that has it with a value of T's kind
template <typename T>
std::optional<T> Get(const nlohmann::json& node, const std::string& key) {
  if (!node.is_object()) return std::nullopt;
  const auto it = node.find(key);
  if (it == node.end() || it->is_null()) return std::nullopt;
  try {
    return it->get<T>();
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

// The median of positive numbers in bounded memory, for the log intervals' steps/s (one a
// second of a run of any length): exact for up to kExact values (a run of 11 days at one
// row a second, 8 MB); beyond, counts in log-spaced buckets 0.1% wide from 1e-3 to 1e13,
// so the median it returns (its bucket's centre) is within 0.05% of the exact one.
class BoundedMedian {
 public:
  void Add(double v) {
    if (!(v > 0) || !std::isfinite(v)) return;
    if (counts_.empty() && values_.size() < kExact) {
      values_.push_back(v);
      return;
    }
    if (counts_.empty()) {
      counts_.assign(kBuckets, 0);
      for (double x : values_) Count(x);
      values_ = {};
    }
    Count(v);
  }
  // NaN without values; the upper median for an even count.
  double Median() {
    if (counts_.empty()) {
      if (values_.empty()) return NAN;
      std::nth_element(values_.begin(), values_.begin() + static_cast<long>(values_.size() / 2), values_.end());
      return values_[values_.size() / 2];
    }
    int64_t seen = 0;
    for (size_t b = 0; b < kBuckets; ++b) {
      seen += counts_[b];
      if (seen > n_ / 2) return kLow * std::exp((static_cast<double>(b) + 0.5) * kLogStep);
    }
    return NAN;
  }

 private:
  void Count(double v) {
    const double b = std::floor(std::log(v / kLow) / kLogStep);
    ++counts_[static_cast<size_t>(std::clamp(b, 0.0, static_cast<double>(kBuckets - 1)))];
    ++n_;
  }
  static constexpr size_t kExact = 1000000;
  static constexpr double kLow = 1e-3;
  static constexpr double kLogStep = 0.00099950033308353;  // log(1.001)
  static constexpr size_t kBuckets = 36850;                // log(1e16) / log(1.001)
  std::vector<double> values_;
  std::vector<int64_t> counts_;
  int64_t n_ = 0;
};

// episodes.csv in one pass: the mean of the last 100 returns in file order (the order the
// trainer counted them) after the last row and at its best from the 100th row on.
struct EpisodeFigures {
  int64_t rows = 0;
  double final100 = NAN, best100 = NAN;
  double last_steps = NAN, last_wall = NAN;
};

EpisodeFigures StreamEpisodes(const std::string& path) {
  io::CsvReader in(path, /*allow_empty=*/true);
  EpisodeFigures f;
  if (in.empty()) return f;
  const int wall = in.Require("wall_s"), steps = in.Require("global_steps"), ret = in.Require("return");
  std::array<double, 100> last{};  // a ring of the last 100 returns
  double sum = 0.0;
  int64_t counted = 0;  // finite returns
  while (in.Next()) {
    ++f.rows;
    f.last_steps = in.Number(steps);
    f.last_wall = in.Number(wall);
    const double r = in.Number(ret);
    if (!std::isfinite(r)) continue;  // a damaged cell: not one of the last 100
    const size_t slot = static_cast<size_t>(counted % 100);
    if (counted >= 100) sum -= last[slot];
    last[slot] = r;
    sum += r;
    ++counted;
    // the running sum drifts over millions of additions: renew it from the ring now and then
    if (counted % 1000000 == 0) {
      sum = 0.0;
      for (double v : last) sum += v;
    }
    f.final100 = sum / static_cast<double>(std::min<int64_t>(counted, 100));
    if (counted >= 100 && (std::isnan(f.best100) || f.final100 > f.best100)) f.best100 = f.final100;
  }
  return f;
}

// metrics.csv in one pass. Runs that have the interval_* columns (exact statistics of every
// episode that finished in each log interval) take their episode figures from here, not from
// episodes.csv, which may hold only a sample of the episodes (runtime.episode_log).
struct MetricsFigures {
  int64_t rows = 0;
  bool exact_intervals = false;  // has interval_episodes ... interval_length_mean
  double last_wall = NAN, last_steps = NAN, last_episodes = NAN;
  double last_mean100 = NAN, best_mean100 = NAN;  // mean_return_100, best over rows with >= 100 episodes
  double median_rate = NAN;                       // steps_per_s over the log intervals
};

MetricsFigures StreamMetrics(const std::string& path) {
  io::CsvReader in(path, /*allow_empty=*/true);
  MetricsFigures f;
  if (in.empty()) return f;
  const int wall = in.Require("wall_s"), steps = in.Require("global_steps");
  const int episodes = in.Find("episodes"), mean100 = in.Find("mean_return_100"), rate = in.Find("steps_per_s");
  f.exact_intervals = in.Find("interval_episodes") >= 0;
  BoundedMedian rates;
  while (in.Next()) {
    ++f.rows;
    f.last_wall = in.Number(wall);
    f.last_steps = in.Number(steps);
    if (episodes >= 0) f.last_episodes = in.Number(episodes);
    if (mean100 >= 0) {
      f.last_mean100 = in.Number(mean100);
      const double v = f.last_mean100;
      if (std::isfinite(v) && f.last_episodes >= 100 && (std::isnan(f.best_mean100) || v > f.best_mean100)) {
        f.best_mean100 = v;
      }
    }
    if (rate >= 0) rates.Add(in.Number(rate));
  }
  f.median_rate = rates.Median();
  return f;
}

// eval.csv in one pass: the last evaluation and the best one.
struct EvalFigures {
  struct Row {
    double mean = NAN, std = NAN, steps = NAN;
  };
  int64_t rows = 0;
  Row last, best;
  double last_episodes = NAN;
};

EvalFigures StreamEval(const std::string& path) {
  io::CsvReader in(path, /*allow_empty=*/true);
  EvalFigures f;
  if (in.empty()) return f;
  const int steps = in.Require("global_steps"), mean = in.Require("mean_return"), sd = in.Require("std_return");
  in.Require("due_steps");
  const int episodes = in.Find("episodes");
  while (in.Next()) {
    const EvalFigures::Row row{in.Number(mean), in.Number(sd), in.Number(steps)};
    if (f.rows == 0 || row.mean > f.best.mean) f.best = row;
    f.last = row;
    f.last_episodes = episodes >= 0 ? in.Number(episodes) : NAN;
    ++f.rows;
  }
  return f;
}

struct Run {
  std::string dir;
  std::string name;  // the folder name
  nlohmann::json summary, eval;
  std::optional<MetricsFigures> metrics;
  std::optional<EvalFigures> eval_csv;     // evaluations during training
  std::optional<EpisodeFigures> episodes;  // streamed only when nothing better has the figures
  std::optional<io::Config> config;
  std::string config_text;
};

// The figures of a run, each from where it is exact: summary.json (what training knew at
// the end), else metrics.csv's exact interval columns, else episodes.csv (which then holds
// every episode: runs from before episode sampling), else metrics.csv's last row.
struct Figures {
  double final100 = NAN, best100 = NAN, wall = NAN;
  int64_t steps = 0, episodes = 0;
  std::string source;
};

Figures FiguresOf(const Run& run) {
  const nlohmann::json& s = run.summary;
  const MetricsFigures m = run.metrics.value_or(MetricsFigures{});
  Figures f;
  if (run.episodes) {
    const EpisodeFigures& e = *run.episodes;
    f.final100 = e.final100;
    f.best100 = e.best100;
    f.wall = e.last_wall;
    f.steps = std::isfinite(e.last_steps) ? static_cast<int64_t>(e.last_steps) : 0;
    f.episodes = e.rows;
    f.source = "episodes.csv (every episode) and metrics.csv";
  } else {
    f.final100 = m.last_mean100;
    f.best100 = m.best_mean100;
    f.wall = m.last_wall;
    f.steps = std::isfinite(m.last_steps) ? static_cast<int64_t>(m.last_steps) : 0;
    f.episodes = std::isfinite(m.last_episodes) ? static_cast<int64_t>(m.last_episodes) : 0;
    f.source = m.exact_intervals ? "metrics.csv (exact over every episode, per log interval)" : "metrics.csv";
  }
  if (s.is_object()) {
    f.final100 = Get<double>(s, "final_mean_return_100").value_or(f.final100);
    f.best100 = Get<double>(s, "best_mean_return_100").value_or(f.best100);
    f.wall = Get<double>(s, "wall_s").value_or(f.wall);
    f.steps = Get<int64_t>(s, "global_steps").value_or(f.steps);
    f.episodes = Get<int64_t>(s, "episodes").value_or(f.episodes);
    f.source = "summary.json" + (run.episodes || run.metrics ? ", " + f.source : std::string());
  }
  return f;
}

// whether summary.json lacks a figure the report shows, which then has to come from the logs
bool SummaryIsMissingFigures(const nlohmann::json& s) {
  for (const char* key : {"final_mean_return_100", "best_mean_return_100", "global_steps", "wall_s", "episodes"}) {
    if (!Get<double>(s, key)) return true;
  }
  return false;
}

Run LoadRun(const std::string& dir) {
  std::error_code ec;
  const fs::path d(dir);
  if (!fs::is_directory(d, ec)) throw InputError("run directory '" + dir + "' does not exist");
  Run run;
  run.dir = dir;
  run.name = fs::absolute(d, ec).lexically_normal().filename().string();
  if (run.name.empty()) run.name = fs::absolute(d, ec).lexically_normal().parent_path().filename().string();
  const std::string episodes = (d / "episodes.csv").string(), metrics = (d / "metrics.csv").string();
  const bool has_episodes = fs::exists(episodes, ec), has_metrics = fs::exists(metrics, ec);
  if (!has_episodes && !has_metrics) {
    throw InputError("'" + dir +
                     "' is not a run directory: no episodes.csv or metrics.csv (asyncrl train writes them)");
  }
  if (has_episodes) {
    // the header only: with runtime.episode_log none the file may be empty
    const io::CsvReader header(episodes, /*allow_empty=*/true);
    if (!header.empty()) {
      for (const char* col : {"wall_s", "global_steps", "return"}) header.Require(col);
    }
  }
  if (has_metrics) run.metrics = StreamMetrics(metrics);
  if (fs::exists(d / "eval.csv", ec)) run.eval_csv = StreamEval((d / "eval.csv").string());
  run.summary = ReadJson(d / "summary.json");
  run.eval = ReadJson(d / "eval.json");
  // episodes.csv is read through only for what neither summary.json nor metrics.csv's exact
  // columns hold (a run killed before its summary, from before the interval columns)
  const bool exact_metrics = run.metrics && run.metrics->exact_intervals;
  if (has_episodes && !exact_metrics && (!run.summary.is_object() || SummaryIsMissingFigures(run.summary))) {
    run.episodes = StreamEpisodes(episodes);
  }
  if (fs::exists(d / "config.yaml", ec)) {
    run.config_text = io::ReadFile((d / "config.yaml").string());
    try {
      run.config = io::ParseConfig(run.config_text, (d / "config.yaml").string());
    } catch (const InputError&) {
      // a config of another asyncrl version: the report goes on without it
    }
  }
  return run;
}

double TargetOf(const Run& run) {
  if (const auto t = Get<double>(run.summary, "target_return")) return *t;
  if (run.config) return run.config->runtime.target_return;
  return NAN;
}

std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// 2150773 -> "2,150,773"
std::string Grouped(int64_t v) {
  std::string digits = std::to_string(v < 0 ? -v : v), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return v < 0 ? "-" + out : out;
}

// The machine and build that trained, from summary.json's provenance keys.
std::string TrainedOn(const nlohmann::json& s) {
  if (!s.is_object()) return "unknown (no summary.json yet)";
  const auto cpu = Get<std::string>(s, "cpu_model");
  if (!cpu) return "unknown (run predates provenance)";
  std::string out = *cpu;
  if (const auto n = Get<int>(s, "nproc")) out += Format(", ", *n, " logical CPUs");
  if (const auto version = Get<std::string>(s, "version")) {
    out += "; asyncrl " + *version;
    if (const auto commit = Get<std::string>(s, "git_commit")) {
      out += " (" + *commit + (Get<bool>(s, "git_dirty").value_or(false) ? ", dirty tree" : "") + ")";
    }
  }
  if (const auto compiler = Get<std::string>(s, "compiler")) {
    out += "; " + *compiler;
    if (const auto flags = Get<std::string>(s, "compiler_flags")) out += " `" + *flags + "`";
  }
  return out;
}

std::string Markdown(const Run& run, const std::string& curves_name, const std::string& plot_error) {
  const nlohmann::json& s = run.summary;
  const Figures fig = FiguresOf(run);
  std::string md = "# Run report: " + run.name + "\n\n";
  if (!s.is_object()) {
    md += "No summary.json yet: the run is still going, or it was killed before the end (`asyncrl resume " + run.dir +
          "` continues it). The figures below come from its logs.\n\n";
  }
  md += "| | |\n| --- | --- |\n";
  const auto row = [&](const std::string& k, const std::string& v) { md += "| " + k + " | " + v + " |\n"; };
  const std::string algo = Get<std::string>(s, "algo").value_or(run.config ? run.config->algo : "?");
  const std::string env = Get<std::string>(s, "env_id").value_or(run.config ? run.config->env.id : "?");
  row("algorithm, env", algo + " on " + env);
  if (run.config) {
    row("threads, seed",
        Format(Get<int>(s, "threads").value_or(run.config->runtime.threads), ", ", run.config->runtime.seed));
  }
  if (const auto reason = Get<std::string>(s, "stop_reason")) {
    row("stop reason", *reason + (Get<bool>(s, "resumed").value_or(false) ? " (resumed run)" : ""));
  }
  const double target = TargetOf(run);
  if (const auto solved = Get<bool>(s, "solved")) {
    if (*solved) {
      row("solved", "yes: the mean of 100 episodes reached " + io::FormatDouble(target) + " at " +
                        Fixed(Get<double>(s, "solved_at_s").value_or(NAN), 1) + " s, " +
                        Grouped(Get<int64_t>(s, "solved_at_steps").value_or(0)) + " env steps");
    } else {
      row("solved", std::isfinite(target) ? "no (target " + io::FormatDouble(target) + ")" : "no target");
    }
  }
  row("final / best mean100", Fixed(fig.final100, 1) + " / " + Fixed(fig.best100, 1));
  row("env steps, episodes", Grouped(fig.steps) + ", " + Grouped(fig.episodes));
  row("wall time", Fixed(fig.wall, 1) + " s");
  std::string rate;
  if (const auto sps = Get<double>(s, "steps_per_s"))
    rate = Grouped(std::llround(*sps)) + " env steps/s (last session)";
  if (run.metrics && std::isfinite(run.metrics->median_rate)) {
    rate += std::string(rate.empty() ? "" : "; ") + "median of the log intervals " +
            Grouped(std::llround(run.metrics->median_rate));
  }
  if (!rate.empty()) row("throughput", rate);
  row("trained on", TrainedOn(s));
  row("figures from", fig.source);
  md += "\n## Evaluation\n\n";
  if (const auto mean = Get<double>(run.eval, "mean_return")) {
    md += "Mean return " + Fixed(*mean, 1) + " ± " + Fixed(Get<double>(run.eval, "std_return").value_or(NAN), 1) +
          " over " + Format(Get<int>(run.eval, "episodes").value_or(0)) + " episodes (min " +
          Fixed(Get<double>(run.eval, "min_return").value_or(NAN), 1) + ", max " +
          Fixed(Get<double>(run.eval, "max_return").value_or(NAN), 1) + ", mean length " +
          Fixed(Get<double>(run.eval, "mean_length").value_or(NAN), 1) + "), " +
          Get<std::string>(run.eval, "policy").value_or("?") + ", eval seed " +
          Format(Get<uint64_t>(run.eval, "seed").value_or(0)) + ", checkpoint at " +
          Grouped(Get<int64_t>(run.eval, "global_steps").value_or(0)) + " env steps (`" +
          Get<std::string>(run.eval, "checkpoint").value_or("?") + "`).\n";
    const std::string video = Get<std::string>(run.eval, "video").value_or("");
    if (!video.empty())
      md += "\nVideo: `" + video + "`, " + Get<std::string>(run.eval, "video_codec").value_or("") + ".\n";
  } else {
    md += "Not evaluated yet: `asyncrl eval " + run.dir + "` writes eval.json.\n";
  }
  if (run.eval_csv && run.eval_csv->rows > 0) {
    const EvalFigures& e = *run.eval_csv;
    const auto steps = [](double v) { return Grouped(std::isfinite(v) ? static_cast<int64_t>(v) : 0); };
    md += "\nDuring training (`eval.csv`, " + Format(e.rows) + " evaluations of " +
          Format(std::isfinite(e.last_episodes) ? static_cast<int>(e.last_episodes) : 0) + " episodes): last " +
          Fixed(e.last.mean, 1) + " ± " + Fixed(e.last.std, 1) + " at " + steps(e.last.steps) + " env steps; best " +
          Fixed(e.best.mean, 1) + " ± " + Fixed(e.best.std, 1) + " at " + steps(e.best.steps) + " env steps.\n";
  }
  md += "\n## Curves\n\n";
  md += plot_error.empty() ? "![learning curves](" + curves_name + ")\n"
                           : plot_error + " (`scripts/plot_run.py " + run.dir + "` draws it).\n";
  if (!run.config_text.empty()) md += "\n## Config\n\n```yaml\n" + run.config_text + "```\n";
  return md;
}

void WriteOrInputError(const std::string& path, const std::string& content) {
  try {
    io::WriteFileAtomic(path, content);
  } catch (const InputError&) {
    throw;
  } catch (const IoError&) {
    throw;  // a full disk is not bad input: exit 1, as for every file of a run
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

// the last line a script printed: its error message, without a traceback above it
std::string LastLine(const std::string& text) {
  const size_t nl = text.find_last_of('\n');
  return nl == std::string::npos ? text : text.substr(nl + 1);
}

}  // namespace

ReportResult WriteReport(const std::string& run_dir, const ReportOptions& options) {
  std::vector<Run> runs;
  runs.push_back(LoadRun(run_dir));
  for (const auto& other : options.compare) runs.push_back(LoadRun(other));

  ReportResult result;
  result.curves_path = options.curves_path.empty() ? (fs::path(run_dir) / "curves.png").string() : options.curves_path;
  const std::string script = options.plot_script.empty() ? FindScript("plot_run.py") : options.plot_script;
  std::vector<std::string> args = {run_dir};
  args.insert(args.end(), options.compare.begin(), options.compare.end());
  args.push_back("--out");
  args.push_back(result.curves_path);
  const ScriptResult plot = RunPythonScript(script, args);
  std::error_code ec;
  if (plot.exit_code == 2) throw InputError(LastLine(plot.output));  // e.g. an unwritable --out
  // the PNG could not be written (plot_run.py's EXIT_WRITE_FAILED): the run's I/O error
  if (plot.exit_code == 3) throw IoError(LastLine(plot.output), result.curves_path, EIO);
  result.plotted = plot.ok && fs::exists(result.curves_path, ec);
  if (!result.plotted) {
    std::string why = LastLine(plot.output);
    if (why.empty()) why = plot.exit_code < 0 ? "it did not run" : Format("it exited with ", plot.exit_code);
    result.plot_error = "curves.png was not drawn: " + PythonInterpreter() + " " + script + ": " + why;
  }
  if (options.markdown) {
    result.report_path = (fs::path(run_dir) / "report.md").string();
    const fs::path rel = fs::relative(result.curves_path, run_dir, ec);
    WriteOrInputError(result.report_path,
                      Markdown(runs[0], ec || rel.empty() ? result.curves_path : rel.string(), result.plot_error));
  }
  for (const Run& run : runs) result.episodes += FiguresOf(run).episodes;
  return result;
}

}  // namespace asyncrl::runtime
