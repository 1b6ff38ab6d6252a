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
#include "asyncrl/io/plot.h"
#include "asyncrl/io/run_dir.h"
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

// matplotlib's first colours, BGR
const cv::Scalar kPalette[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                               {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127}};
cv::Scalar Light(const cv::Scalar& c) {
  return {c[0] * 0.3 + 255 * 0.7, c[1] * 0.3 + 255 * 0.7, c[2] * 0.3 + 255 * 0.7};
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

bool Varies(const std::vector<double>& v) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  return lo < hi;
}

std::vector<io::PlotPanel> BuildPanels(const std::vector<Run>& runs) {
  const bool overlay = runs.size() > 1;
  std::vector<io::PlotPanel> panels(2);
  panels[0].title = "episode return vs env steps";
  panels[0].x_label = "env steps";
  panels[1].title = "episode return vs wall time";
  panels[1].x_label = "wall seconds";
  // raw dots first (all runs), lines above them
  for (size_t r = 0; r < runs.size(); ++r) {
    const Run& run = runs[r];
    const cv::Scalar color = kPalette[r % std::size(kPalette)];
    for (int p = 0; p < 2; ++p) {
      const Run::Curve& curve = p == 0 ? run.by_steps : run.by_wall;
      io::PlotSeries dots;
      dots.label = overlay ? "" : "episodes";
      dots.x = curve.x;
      dots.y = curve.ret;
      dots.color = Light(color);
      dots.style = io::PlotSeries::Style::kDots;
      dots.thickness = 2;
      panels[p].series.push_back(std::move(dots));
    }
  }
  for (size_t r = 0; r < runs.size(); ++r) {
    const Run& run = runs[r];
    const cv::Scalar color = kPalette[r % std::size(kPalette)];
    for (int p = 0; p < 2; ++p) {
      const Run::Curve& curve = p == 0 ? run.by_steps : run.by_wall;
      io::PlotSeries line;
      line.label = overlay ? run.name : "mean of the last 100";
      line.x = curve.x;
      line.y = curve.mean100;
      line.color = color;
      panels[p].series.push_back(std::move(line));
    }
    const auto mean = Get<double>(run.eval, "mean_return");
    const auto steps = Get<double>(run.eval, "global_steps");
    if (mean && steps) {
      io::PlotSeries marker;
      const int n = Get<int>(run.eval, "episodes").value_or(0);
      marker.label = overlay ? "" : Format("eval: mean +- std of ", n, " episodes");
      marker.x = {*steps};
      marker.y = {*mean};
      marker.y_err = {Get<double>(run.eval, "std_return").value_or(0.0)};
      marker.color = color;
      marker.style = io::PlotSeries::Style::kMarker;
      panels[0].series.push_back(marker);
      if (const auto wall = Get<double>(run.eval, "train_wall_s")) {
        marker.x = {*wall};
        panels[1].series.push_back(std::move(marker));
      }
    }
  }
  const double target = TargetOf(runs[0]);
  if (std::isfinite(target)) {
    for (int p = 0; p < 2; ++p) {
      panels[p].hlines.push_back(target);
      panels[p].hline_labels.push_back("target " + io::FormatDouble(target));
    }
  }

  // one panel per metrics column that varies in some run, in the first header's order
  static const std::vector<std::string> kNotPlotted = {"wall_s", "global_steps", "updates", "episodes",
                                                       "mean_return_100"};
  std::vector<std::string> columns;
  for (const Run& run : runs) {
    if (!run.metrics) continue;
    for (const auto& name : run.metrics->header) {
      if (std::find(kNotPlotted.begin(), kNotPlotted.end(), name) != kNotPlotted.end()) continue;
      if (std::find(columns.begin(), columns.end(), name) != columns.end()) continue;
      if (Varies(run.metrics->columns[static_cast<size_t>(run.metrics->Find(name))])) columns.push_back(name);
    }
  }
  for (const auto& name : columns) {
    io::PlotPanel panel;
    const bool rate = name == "steps_per_s";
    panel.title = rate ? "env steps per second vs wall time" : name + " vs env steps";
    panel.x_label = rate ? "wall seconds" : "env steps";
    for (size_t r = 0; r < runs.size(); ++r) {
      const Run& run = runs[r];
      if (!run.metrics || run.metrics->Find(name) < 0) continue;
      io::PlotSeries line;
      line.label = overlay ? run.name : "";
      line.x = run.metrics->Column(rate ? "wall_s" : "global_steps", run.dir);
      line.y = run.metrics->Column(name, run.dir);
      line.color = kPalette[r % std::size(kPalette)];
      line.thickness = 1;
      panel.series.push_back(std::move(line));
    }
    panels.push_back(std::move(panel));
  }
  return panels;
}

std::string FigureTitle(const Run& run) {
  std::string t = run.name;
  const std::string algo = Get<std::string>(run.summary, "algo").value_or(run.config ? run.config->algo : "");
  const std::string env = Get<std::string>(run.summary, "env_id").value_or(run.config ? run.config->env.id : "");
  if (!algo.empty() || !env.empty()) t += ": " + algo + " on " + env;
  if (const auto threads = Get<int>(run.summary, "threads"))
    t += Format(", ", *threads, *threads == 1 ? " thread" : " threads");
  if (const auto solved = Get<bool>(run.summary, "solved"); solved && run.summary.IsMap()) {
    if (*solved) {
      t += ", solved at " + Fixed(Get<double>(run.summary, "solved_at_s").value_or(NAN), 1) + " s";
    } else {
      t += ", not solved (" + Get<std::string>(run.summary, "stop_reason").value_or("?") + ")";
    }
  }
  return t;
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

std::string Markdown(const Run& run, const std::string& curves_name) {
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
  md += "\n## Curves\n\n![learning curves](" + curves_name + ")\n";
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

}  // namespace

std::vector<io::PlotPanel> CurvePanels(const std::vector<std::string>& run_dirs) {
  ASYNCRL_CHECK(!run_dirs.empty());
  std::vector<Run> runs;
  for (const auto& d : run_dirs) runs.push_back(LoadRun(d));
  return BuildPanels(runs);
}

ReportResult WriteReport(const std::string& run_dir, const ReportOptions& options) {
  std::vector<Run> runs;
  runs.push_back(LoadRun(run_dir));
  for (const auto& other : options.compare) runs.push_back(LoadRun(other));

  ReportResult result;
  const std::vector<io::PlotPanel> panels = BuildPanels(runs);
  std::string title = FigureTitle(runs[0]);
  if (runs.size() > 1) title = Format(runs.size(), " runs: ") + runs[0].name + " and others";
  const cv::Mat image = io::DrawPanels(panels, 2, cv::Size(640, 360), title);
  result.curves_path = options.curves_path.empty() ? (fs::path(run_dir) / "curves.png").string() : options.curves_path;
  io::WritePng(result.curves_path, image);
  if (options.markdown) {
    result.report_path = (fs::path(run_dir) / "report.md").string();
    std::error_code ec;
    const fs::path rel = fs::relative(result.curves_path, run_dir, ec);
    WriteOrInputError(result.report_path, Markdown(runs[0], ec || rel.empty() ? result.curves_path : rel.string()));
  }
  for (const Run& run : runs) result.episodes += static_cast<int64_t>(run.episodes.rows());
  result.panels = static_cast<int>(panels.size());
  return result;
}

}  // namespace asyncrl::runtime
