// The report of a run directory: curves.png (learning curves) and report.md (the run's
// figures, the plot, the eval figures, the config), both drawn from the files the trainer
// and `asyncrl eval` leave there: episodes.csv, metrics.csv, summary.json, eval.json,
// config.yaml. Works on a finished run, a stopped one, or one still being written.
//
// curves.png, one panel each, 2 wide:
//   episode return against env steps and against wall time: every episode as a light
//     dot, the mean of the last 100 as a line, the target as a dashed line, and the
//     eval mean +- std (eval.json) as a marker at the steps of its checkpoint
//   then every metrics.csv column that varies (losses, entropy, grad norm, steps/s, lr,
//     ...) against env steps (steps/s against wall time)
// Further run directories are overlaid in the same panels, one colour per run, with a
// legend naming each by its folder name (to compare seeds or algorithms).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "asyncrl/io/plot.h"

namespace asyncrl::runtime {

struct ReportOptions {
  std::vector<std::string> compare;  // more run directories overlaid on the curves
  std::string curves_path;           // empty: <run_dir>/curves.png
  bool markdown = true;              // also write <run_dir>/report.md
};

struct ReportResult {
  std::string curves_path;
  std::string report_path;  // empty without markdown
  int64_t episodes = 0;     // episodes plotted, all runs
  int panels = 0;
};

// The panels of curves.png for these run directories (the first names the target line).
// Throws InputError as WriteReport does.
std::vector<io::PlotPanel> CurvePanels(const std::vector<std::string>& run_dirs);

// Throws InputError for a path that is not a run directory (no episodes.csv) or a CSV
// whose header is not the trainer's; files are written atomically.
ReportResult WriteReport(const std::string& run_dir, const ReportOptions& options = {});

}  // namespace asyncrl::runtime
