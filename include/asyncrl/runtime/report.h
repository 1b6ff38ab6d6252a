// The report of a run directory: curves.png (learning curves) and report.md (the run's
// figures, the plot, the eval figures, the config), both drawn from the files the trainer
// and `asyncrl eval` leave there: episodes.csv, metrics.csv, eval.csv, summary.json, eval.json,
// config.yaml. Works on a finished run, a stopped one, or one still being written.
//
// curves.png is drawn by scripts/plot_run.py (matplotlib; see its docstring for the
// panels), run with runtime::PythonInterpreter(); without Python or matplotlib report.md
// is still written and says why there is no plot.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace asyncrl::runtime {

struct ReportOptions {
  std::vector<std::string> compare;  // more run directories overlaid on the curves
  std::string curves_path;           // empty: <run_dir>/curves.png
  bool markdown = true;              // also write <run_dir>/report.md
  std::string plot_script;           // empty: scripts/plot_run.py (runtime::FindScript)
};

struct ReportResult {
  std::string curves_path;
  std::string report_path;  // empty without markdown
  int64_t episodes = 0;     // episodes in the runs' episodes.csv, all runs
  bool plotted = false;     // curves.png written
  std::string plot_error;   // one line, why not: "curves.png was not drawn: ..."
};

// Throws InputError for a path that is not a run directory (no episodes.csv), a CSV whose
// header is not the trainer's, or a curves path the script cannot write (it exits 2);
// a plot that cannot be drawn for want of Python or matplotlib is plotted = false, not
// an error. Files are written atomically.
ReportResult WriteReport(const std::string& run_dir, const ReportOptions& options = {});

}  // namespace asyncrl::runtime
