#include "asyncrl/runtime/report.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/python.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

// A numeric CSV file, by column.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
  int64_t skipped_rows = 0;  // rows with the wrong number of fields (e.g. one being written)

  int Find(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
  const std::vector<double>& Column(const std::string& name, const std::string& path) const {
    const int i = Find(name);
    if (i < 0) throw InputError("'" + path + "' has no column '" + name + "'");
    return columns[static_cast<size_t>(i)];
  }
  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (!out.empty() && !out.back().empty() && out.back().back() == '\r') out.back().pop_back();
  return out;
}

Table ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read '" + path + "'");
  Table t;
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw InputError("'" + path + "' is empty (no header)");
  t.header = Split(line);
  t.columns.resize(t.header.size());
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = Split(line);
    if (cells.size() != t.header.size()) {
      ++t.skipped_rows;
      continue;
    }
    for (size_t i = 0; i < cells.size(); ++i) {
      char* end = nullptr;
      const double v = std::strtod(cells[i].c_str(), &end);
      t.columns[i].push_back(end == cells[i].c_str() ? NAN : v);
    }
  }
  return t;
}

// summary.json / eval.json: JSON is YAML's flow style, so yaml-cpp reads them
YAML::Node ReadJson(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return YAML::Node();
  try {
    return YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw InputError("cannot parse '" + path.string() + "': " + e.what());
  }
}

template <typename T>
std::optional<T> Get(const YAML::Node& node, const std::string& key) {
  if (!node || !node.IsMap() || !node[key] || node[key].IsNull()) return std::nullopt;
  try {
    return node[key].as<T>();
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

struct Run {
  std::string dir;
  std::string name;  // the folder name
  Table episodes;
  std::optional<Table> metrics;
  YAML::Node summary, eval;
  std::optional<Table> eval_csv;  // evaluations during training
  std::optional<io::Config> config;
  std::string config_text;
  std::vector<double> mean100;  // per episode row, in file order: the mean of the last 100 returns
  // the episodes sorted by env steps and by wall time, with the mean of the last 100 in
  // that order: rows are appended in the order workers report them, which a worker
  // descheduled between stamping and reporting an episode can leave slightly unsorted
  struct Curve {
    std::vector<double> x, ret, mean100;
  };
  Curve by_steps, by_wall;
};

std::vector<double> RunningMean100(const std::vector<double>& values) {
  std::vector<double> out;
  out.reserve(values.size());
  std::deque<double> last;
  double sum = 0.0;
  for (double r : values) {
    last.push_back(r);
    sum += r;
    if (last.size() > 100) {
      sum -= last.front();
      last.pop_front();
    }
    out.push_back(sum / static_cast<double>(last.size()));
  }
  return out;
}

Run::Curve SortedCurve(const std::vector<double>& x, const std::vector<double>& ret) {
  std::vector<size_t> order(x.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[a] < x[b]; });
  Run::Curve c;
  for (size_t i : order) {
    c.x.push_back(x[i]);
    c.ret.push_back(ret[i]);
  }
  c.mean100 = RunningMean100(c.ret);
  return c;
}

Run LoadRun(const std::string& dir) {
  std::error_code ec;
  const fs::path d(dir);
  if (!fs::is_directory(d, ec)) throw InputError("run directory '" + dir + "' does not exist");
  Run run;
  run.dir = dir;
  run.name = fs::absolute(d, ec).lexically_normal().filename().string();
  if (run.name.empty()) run.name = fs::absolute(d, ec).lexically_normal().parent_path().filename().string();
  const fs::path episodes = d / "episodes.csv";
  if (!fs::exists(episodes, ec)) {
    throw InputError("'" + dir + "' has no episodes.csv: not a run directory (asyncrl train writes one)");
  }
  run.episodes = ReadCsv(episodes.string());
  for (const char* col : {"wall_s", "global_steps", "return"}) run.episodes.Column(col, episodes.string());
  if (fs::exists(d / "metrics.csv", ec)) {
    run.metrics = ReadCsv((d / "metrics.csv").string());
    for (const char* col : {"wall_s", "global_steps"}) run.metrics->Column(col, (d / "metrics.csv").string());
  }
  if (fs::exists(d / "eval.csv", ec)) {
    run.eval_csv = ReadCsv((d / "eval.csv").string());
    for (const char* col : {"global_steps", "due_steps", "mean_return", "std_return"}) {
      run.eval_csv->Column(col, (d / "eval.csv").string());
    }
  }
  run.summary = ReadJson(d / "summary.json");
  run.eval = ReadJson(d / "eval.json");
  if (fs::exists(d / "config.yaml", ec)) {
    run.config_text = io::ReadFile((d / "config.yaml").string());
    try {
      run.config = io::ParseConfig(run.config_text, (d / "config.yaml").string());
    } catch (const InputError&) {
      // a config of another asyncrl version: the report goes on without it
    }
  }
  const std::vector<double>& returns = run.episodes.Column("return", episodes.string());
  run.mean100 = RunningMean100(returns);
  run.by_steps = SortedCurve(run.episodes.Column("global_steps", episodes.string()), returns);
  run.by_wall = SortedCurve(run.episodes.Column("wall_s", episodes.string()), returns);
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

std::string Hardware() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) model = line.substr(colon + 2);
      break;
    }
  }
  if (model.empty()) model = "unknown CPU";
  return Format(model, ", ", std::thread::hardware_concurrency(), " logical CPUs");
}

// the curves line of report.md: the image, or why there is none
std::string Markdown(const Run& run, const std::string& curves_name, const std::string& plot_error) {
  const YAML::Node& s = run.summary;
  std::string md = "# Run report: " + run.name + "\n\n";
  if (!s.IsMap()) {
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
  const double final100 =
      Get<double>(s, "final_mean_return_100").value_or(run.mean100.empty() ? NAN : run.mean100.back());
  double best100 = NAN;
  if (const auto b = Get<double>(s, "best_mean_return_100")) {
    best100 = *b;
  } else if (run.mean100.size() >= 100) {
    best100 = *std::max_element(run.mean100.begin() + 99, run.mean100.end());
  }
  row("final / best mean100", Fixed(final100, 1) + " / " + Fixed(best100, 1));
  const std::string path = run.dir + "/episodes.csv";
  const auto& steps = run.episodes.Column("global_steps", path);
  const auto& wall = run.episodes.Column("wall_s", path);
  const int64_t total_steps =
      Get<int64_t>(s, "global_steps").value_or(steps.empty() ? 0 : static_cast<int64_t>(steps.back()));
  const double total_wall = Get<double>(s, "wall_s").value_or(wall.empty() ? 0.0 : wall.back());
  row("env steps, episodes",
      Grouped(total_steps) + ", " +
          Grouped(Get<int64_t>(s, "episodes").value_or(static_cast<int64_t>(run.episodes.rows()))));
  row("wall time", Fixed(total_wall, 1) + " s");
  std::string rate;
  if (const auto sps = Get<double>(s, "steps_per_s"))
    rate = Grouped(std::llround(*sps)) + " env steps/s (last session)";
  if (run.metrics && run.metrics->Find("steps_per_s") >= 0) {
    std::vector<double> v;
    for (double x : run.metrics->Column("steps_per_s", run.dir)) {
      if (std::isfinite(x) && x > 0) v.push_back(x);
    }
    if (!v.empty()) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      rate += std::string(rate.empty() ? "" : "; ") + "median of the log intervals " +
              Grouped(std::llround(v[v.size() / 2]));
    }
  }
  if (!rate.empty()) row("throughput", rate);
  row("hardware", Hardware() + " (the machine that wrote this report)");
  md += "\n## Evaluation\n\n";
  if (const auto mean = Get<double>(run.eval, "mean_return")) {
    md += "Mean return " + Fixed(*mean, 1) + " ± " + Fixed(Get<double>(run.eval, "std_return").value_or(NAN), 1) +
          " over " + Format(Get<int>(run.eval, "episodes").value_or(0)) + " episodes (min " +
          Fixed(Get<double>(run.eval, "min_return").value_or(NAN), 1) + ", max " +
          Fixed(Get<double>(run.eval, "max_return").value_or(NAN), 1) + ", mean length " +
          Fixed(Get<double>(run.eval, "mean_length").value_or(NAN), 1) + "), " +
          Get<std::string>(run.eval, "policy").value_or("?") + ", eval seed " +
          Format(Get<int64_t>(run.eval, "seed").value_or(0)) + ", checkpoint at " +
          Grouped(Get<int64_t>(run.eval, "global_steps").value_or(0)) + " env steps (`" +
          Get<std::string>(run.eval, "checkpoint").value_or("?") + "`).\n";
    const std::string video = Get<std::string>(run.eval, "video").value_or("");
    if (!video.empty())
      md += "\nVideo: `" + video + "`, " + Get<std::string>(run.eval, "video_codec").value_or("") + ".\n";
  } else {
    md += "Not evaluated yet: `asyncrl eval " + run.dir + "` writes eval.json.\n";
  }
  if (run.eval_csv && run.eval_csv->rows() > 0) {
    const Table& e = *run.eval_csv;
    const std::string path = run.dir + "/eval.csv";
    const auto& mean = e.Column("mean_return", path);
    const auto& std_ = e.Column("std_return", path);
    const auto& steps = e.Column("global_steps", path);
    const size_t last = e.rows() - 1;
    size_t best = 0;
    for (size_t i = 1; i < e.rows(); ++i) {
      if (mean[i] > mean[best]) best = i;
    }
    const int episodes = e.Find("episodes") >= 0 ? static_cast<int>(e.Column("episodes", path)[last]) : 0;
    md += "\nDuring training (`eval.csv`, " + Format(e.rows()) + " evaluations of " + Format(episodes) +
          " episodes): last " + Fixed(mean[last], 1) + " ± " + Fixed(std_[last], 1) + " at " +
          Grouped(static_cast<int64_t>(steps[last])) + " env steps; best " + Fixed(mean[best], 1) + " ± " +
          Fixed(std_[best], 1) + " at " + Grouped(static_cast<int64_t>(steps[best])) + " env steps.\n";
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
  for (const Run& run : runs) result.episodes += static_cast<int64_t>(run.episodes.rows());
  return result;
}

}  // namespace asyncrl::runtime
