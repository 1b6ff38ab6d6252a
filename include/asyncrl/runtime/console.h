// The live console status line of a training run. On a terminal it rewrites one line in
// place; otherwise (a log file, CI) it prints one plain line per log interval.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

namespace asyncrl::runtime {

class StatusLine {
 public:
  enum class Mode { kAuto, kLive, kPlain, kQuiet };
  struct Figures {
    double wall_s = 0.0;
    int64_t global_steps = 0;
    double steps_per_s = 0.0;
    int64_t episodes = 0;
    double mean100 = 0.0;  // NaN before the first episode
    double target = 0.0;   // NaN: none
    float lr = 0.0f;
    int64_t max_steps = 0;
    double max_seconds = 0.0;
    // the interval's process CPU / (wall x could_use_cores), could_use_cores = min(threads,
    // usable cores), and the other processes' share of those cores: below
    // kStatusCpuWarn the line warns (issue 25); NaN: not measured
    double cpu_of_usable = NAN;
    int could_use_cores = 0;
    double other_load = NAN;
    int ranks = 1;  // MPI ranks training the model; > 1 is shown
  };
  // the status line warns when the process got less than this share of the CPU its
  // threads could use
  static constexpr double kStatusCpuWarn = 0.8;

  explicit StatusLine(Mode mode, std::FILE* out = stderr);
  void Show(const Figures& f);
  // Ends a live line with a newline.
  void Finish();
  static std::string Render(const Figures& f);

 private:
  Mode mode_;
  std::FILE* out_;
  bool shown_ = false;
};

// 1234567 -> "1.23M", 12345 -> "12.3k"
std::string HumanCount(double value);
// 75 -> "1:15", 3725 -> "1:02:05"
std::string HumanDuration(double seconds);

}  // namespace asyncrl::runtime
