// The report of a run directory: curves.png (learning curves) and report.md (the run's
// figures, the plot, the eval figures, the config), both drawn from the files the trainer
// and `asyncrl eval` leave there: episodes.csv, metrics.csv, eval.csv, summary.json, eval.json,
// config.yaml. Works on a finished run, a stopped one, or one still being written.
//
// Every file is read in one pass through a fixed buffer (io::CsvReader), so memory does
// not grow with the run's length. The figures come from where they are exact: summary.json
// (what training knew at the end: solved at, final and best mean100, steps, episodes,
// the machine and build that trained), else metrics.csv's interval_* columns (exact over
// every episode, also when episodes.csv holds only a sample, runtime.episode_log), else,
// for runs from before those columns and without a summary, episodes.csv streamed.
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
  int64_t episodes = 0;     // episodes the runs finished, all runs (summary.json, else the logs)
  bool plotted = false;     // curves.png written
  std::string plot_error;   // one line, why not: "curves.png was not drawn: ..."
};

// Throws InputError for a path that is not a run directory (neither episodes.csv nor
// metrics.csv; with runtime.episode_log none episodes.csv may be missing or empty), a CSV
// whose header lacks the trainer's columns, or a curves path the script cannot write (it exits 2);
// a plot that cannot be drawn for want of Python or matplotlib is plotted = false, not
// an error. Files are written atomically.
ReportResult WriteReport(const std::string& run_dir, const ReportOptions& options = {});

}  // namespace asyncrl::runtime
