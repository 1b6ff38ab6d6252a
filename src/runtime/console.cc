#include "asyncrl/runtime/console.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "asyncrl/util/error.h"

namespace asyncrl::runtime {

std::string HumanCount(double v) {
  char buf[32];
  const double a = std::fabs(v);
  if (a >= 1e9) std::snprintf(buf, sizeof buf, "%.2fG", v / 1e9);
  else if (a >= 1e6) std::snprintf(buf, sizeof buf, "%.2fM", v / 1e6);
  else if (a >= 1e4) std::snprintf(buf, sizeof buf, "%.1fk", v / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

std::string HumanDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "-";
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

StatusLine::StatusLine(Mode mode, std::FILE* out) : mode_(mode), out_(out) {
  if (mode_ == Mode::kAuto) mode_ = isatty(fileno(out_)) ? Mode::kLive : Mode::kPlain;
}

std::string StatusLine::Render(const Figures& f) {
  // ETA from whichever limit comes first
  double eta = NAN;
  if (f.max_steps > 0 && f.steps_per_s > 0) eta = static_cast<double>(f.max_steps - f.global_steps) / f.steps_per_s;
  if (f.max_seconds > 0) eta = std::isnan(eta) ? f.max_seconds - f.wall_s : std::min(eta, f.max_seconds - f.wall_s);
  char mean[48];
  if (std::isnan(f.mean100)) std::snprintf(mean, sizeof mean, "-");
  else if (std::isnan(f.target)) std::snprintf(mean, sizeof mean, "%.1f", f.mean100);
  else std::snprintf(mean, sizeof mean, "%.1f/%g", f.mean100, f.target);
  char buf[256];
  std::snprintf(buf, sizeof buf, "[%s] steps %s  %s/s  episodes %s  mean100 %s  lr %.2e  ETA %s",
                HumanDuration(f.wall_s).c_str(), HumanCount(static_cast<double>(f.global_steps)).c_str(),
                HumanCount(f.steps_per_s).c_str(), HumanCount(static_cast<double>(f.episodes)).c_str(), mean,
                static_cast<double>(f.lr), HumanDuration(eta).c_str());
  std::string line = buf;
  if (std::isfinite(f.cpu_of_usable) && f.cpu_of_usable < kStatusCpuWarn && f.could_use_cores > 0) {
    // the figures above are then the host's as much as the runtime's
    char warn[128];
    std::snprintf(warn, sizeof warn, "  ! CPU %.0f%% of %d core%s", 100.0 * f.cpu_of_usable, f.could_use_cores,
                  f.could_use_cores == 1 ? "" : "s");
    line += warn;
    if (std::isfinite(f.other_load)) {
      std::snprintf(warn, sizeof warn, " (other processes %.0f%%)", 100.0 * f.other_load);
      line += warn;
    }
  }
  if (f.ranks > 1) return Format("[", f.ranks, " ranks] ", line);
  return line;
}

void StatusLine::Show(const Figures& f) {
  if (mode_ == Mode::kQuiet) return;
  const std::string line = Render(f);
  if (mode_ == Mode::kLive) std::fprintf(out_, "\r%s\033[K", line.c_str());
  else std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
  shown_ = true;
}

void StatusLine::Finish() {
  if (mode_ == Mode::kLive && shown_) std::fputc('\n', out_);
  std::fflush(out_);
}

}  // namespace asyncrl::runtime
