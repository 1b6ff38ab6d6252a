#include "asyncrl/io/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "asyncrl/io/run_dir.h"
#include "asyncrl/util/error.h"

namespace asyncrl::io {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.42;
constexpr double kTitleScale = 0.52;
const cv::Scalar kBlack{0, 0, 0};
const cv::Scalar kAxis{60, 60, 60};
const cv::Scalar kGrid{228, 228, 228};
const cv::Scalar kRef{120, 120, 120};
const cv::Scalar kWhite{255, 255, 255};

// the panel's plot area, in panel pixels
constexpr int kLeft = 66, kRight = 18, kTop = 30, kBottom = 42;

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
  // a range of positive width around the data
  void Widen(double fraction) {
    if (hi - lo <= 0.0) {
      const double pad = lo == 0.0 ? 1.0 : std::abs(lo) * 0.1;
      lo -= pad;
      hi += pad;
    } else {
      const double pad = (hi - lo) * fraction;
      lo -= pad;
      hi += pad;
    }
  }
};

void PutText(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& color,
             int thickness = 1) {
  cv::putText(img, text, at, kFont, scale, color, thickness, cv::LINE_AA);
}

cv::Size TextSize(const std::string& text, double scale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

void DashedLine(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& color) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  constexpr double kDash = 8.0, kGap = 6.0;
  for (double t = 0.0; t < len; t += kDash + kGap) {
    const double t1 = std::min(len, t + kDash);
    const cv::Point p(a.x + static_cast<int>((b.x - a.x) * t / len), a.y + static_cast<int>((b.y - a.y) * t / len));
    const cv::Point q(a.x + static_cast<int>((b.x - a.x) * t1 / len), a.y + static_cast<int>((b.y - a.y) * t1 / len));
    cv::line(img, p, q, color, 1, cv::LINE_AA);
  }
}

void DrawPanel(cv::Mat& img, const PlotPanel& panel) {
  const int w = img.cols, h = img.rows;
  const cv::Rect area(kLeft, kTop, w - kLeft - kRight, h - kTop - kBottom);
  PutText(img, panel.title, {kLeft, 20}, kTitleScale, kBlack);

  Range xr, yr;
  for (const auto& s : panel.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xr.Add(s.x[i]);
      yr.Add(s.y[i]);
      if (i < s.y_err.size() && std::isfinite(s.y_err[i])) {
        yr.Add(s.y[i] - s.y_err[i]);
        yr.Add(s.y[i] + s.y_err[i]);
      }
    }
  }
  cv::rectangle(img, area, kAxis, 1);
  if (xr.empty() || yr.empty()) {
    const std::string text = "no data yet";
    const cv::Size ts = TextSize(text, kTitleScale);
    PutText(img, text, {area.x + (area.width - ts.width) / 2, area.y + area.height / 2}, kTitleScale, kRef);
    return;
  }
  for (double v : panel.hlines) yr.Add(v);
  const bool markers = std::any_of(panel.series.begin(), panel.series.end(),
                                   [](const PlotSeries& s) { return s.style == PlotSeries::Style::kMarker; });
  if (xr.hi - xr.lo <= 0.0) {
    xr.Widen(0.0);
  } else if (markers) {
    xr.hi += (xr.hi - xr.lo) * 0.03;  // room for a marker at the right end
  }
  yr.Widen(0.05);

  const auto px = [&](double x) { return area.x + (x - xr.lo) / (xr.hi - xr.lo) * (area.width - 1); };
  const auto py = [&](double y) {
    return area.y + area.height - 1 - (y - yr.lo) / (yr.hi - yr.lo) * (area.height - 1);
  };
  const auto point = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(px(x))), static_cast<int>(std::lround(py(y))));
  };

  // grid and tick labels
  const std::vector<double> xt = NiceTicks(xr.lo, xr.hi, 6);
  const std::vector<double> yt = NiceTicks(yr.lo, yr.hi, 5);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : xr.hi - xr.lo;
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : yr.hi - yr.lo;
  for (double v : xt) {
    const int x = static_cast<int>(std::lround(px(v)));
    cv::line(img, {x, area.y + 1}, {x, area.y + area.height - 2}, kGrid, 1);
    cv::line(img, {x, area.y + area.height}, {x, area.y + area.height + 4}, kAxis, 1);
    const std::string label = TickLabel(v, xstep);
    const cv::Size ts = TextSize(label, kTickScale);
    PutText(img, label, {x - ts.width / 2, area.y + area.height + 8 + ts.height}, kTickScale, kAxis);
  }
  for (double v : yt) {
    const int y = static_cast<int>(std::lround(py(v)));
    cv::line(img, {area.x + 1, y}, {area.x + area.width - 2, y}, kGrid, 1);
    cv::line(img, {area.x - 4, y}, {area.x, y}, kAxis, 1);
    const std::string label = TickLabel(v, ystep);
    const cv::Size ts = TextSize(label, kTickScale);
    PutText(img, label, {area.x - 7 - ts.width, y + ts.height / 2}, kTickScale, kAxis);
  }
  if (!panel.x_label.empty()) {
    const cv::Size ts = TextSize(panel.x_label, kTickScale);
    PutText(img, panel.x_label, {area.x + area.width - ts.width, h - 4}, kTickScale, kAxis);
  }
  for (size_t i = 0; i < panel.hlines.size(); ++i) {
    const int y = static_cast<int>(std::lround(py(panel.hlines[i])));
    DashedLine(img, {area.x + 1, y}, {area.x + area.width - 2, y}, kRef);
    if (i < panel.hline_labels.size() && !panel.hline_labels[i].empty()) {
      const cv::Size ts = TextSize(panel.hline_labels[i], kTickScale);
      PutText(img, panel.hline_labels[i], {area.x + area.width - ts.width - 4, y - 4}, kTickScale, kRef);
    }
  }

  // the data, clipped to the plot area
  cv::Mat plot = img(area);
  const cv::Point origin(area.x, area.y);
  for (const auto& s : panel.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    if (s.style == PlotSeries::Style::kDots) {
      const int r = std::max(0, s.thickness - 1);
      const cv::Vec3b c(static_cast<uint8_t>(s.color[0]), static_cast<uint8_t>(s.color[1]),
                        static_cast<uint8_t>(s.color[2]));
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        const cv::Point p = point(s.x[i], s.y[i]) - origin;
        for (int dy = -r; dy <= r; ++dy) {
          for (int dx = -r; dx <= r; ++dx) {
            const int x = p.x + dx, y = p.y + dy;
            if (x >= 0 && y >= 0 && x < plot.cols && y < plot.rows) plot.at<cv::Vec3b>(y, x) = c;
          }
        }
      }
    } else if (s.style == PlotSeries::Style::kLine) {
      std::vector<cv::Point> run;
      const auto flush = [&] {
        if (run.size() == 1) cv::circle(plot, run[0], s.thickness, s.color, cv::FILLED, cv::LINE_AA);
        if (run.size() > 1) cv::polylines(plot, run, false, s.color, s.thickness, cv::LINE_AA);
        run.clear();
      };
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          flush();
          continue;
        }
        const cv::Point p = point(s.x[i], s.y[i]) - origin;
        if (run.empty() || run.back() != p) run.push_back(p);
      }
      flush();
    } else {
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        const cv::Point p = point(s.x[i], s.y[i]) - origin;
        if (i < s.y_err.size() && std::isfinite(s.y_err[i]) && s.y_err[i] > 0) {
          const cv::Point lo = point(s.x[i], s.y[i] - s.y_err[i]) - origin;
          const cv::Point hi = point(s.x[i], s.y[i] + s.y_err[i]) - origin;
          cv::line(plot, lo, hi, s.color, 2, cv::LINE_AA);
          cv::line(plot, lo - cv::Point(5, 0), lo + cv::Point(5, 0), s.color, 2, cv::LINE_AA);
          cv::line(plot, hi - cv::Point(5, 0), hi + cv::Point(5, 0), s.color, 2, cv::LINE_AA);
        }
        cv::circle(plot, p, s.thickness + 3, s.color, cv::FILLED, cv::LINE_AA);
        cv::circle(plot, p, s.thickness + 3, kBlack, 1, cv::LINE_AA);
      }
    }
  }

  // the legend, in the corner of the plot area with the least data under it
  std::vector<const PlotSeries*> listed;
  for (const auto& s : panel.series) {
    if (!s.label.empty()) listed.push_back(&s);
  }
  if (listed.empty()) return;
  int text_w = 0;
  for (const auto* s : listed) text_w = std::max(text_w, TextSize(s->label, kTickScale).width);
  constexpr int kRow = 18, kSwatch = 22;
  const cv::Size box(text_w + kSwatch + 18, kRow * static_cast<int>(listed.size()) + 8);
  const std::array<cv::Point, 4> corners = {cv::Point(8, 8), cv::Point(plot.cols - box.width - 8, 8),
                                            cv::Point(8, plot.rows - box.height - 8),
                                            cv::Point(plot.cols - box.width - 8, plot.rows - box.height - 8)};
  size_t best = 0;
  int64_t best_count = std::numeric_limits<int64_t>::max();
  for (size_t c = 0; c < corners.size(); ++c) {
    const cv::Rect r(corners[c], box);
    int64_t count = 0;
    for (const auto& s : panel.series) {
      const size_t n = std::min(s.x.size(), s.y.size());
      for (size_t i = 0; i < n; ++i) {
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && r.contains(point(s.x[i], s.y[i]) - origin)) ++count;
      }
    }
    if (count < best_count) {
      best = c;
      best_count = count;
    }
  }
  const cv::Rect r(corners[best], box);
  cv::rectangle(plot, r, kWhite, cv::FILLED);
  cv::rectangle(plot, r, kGrid, 1);
  for (size_t i = 0; i < listed.size(); ++i) {
    const int y = r.y + 4 + kRow * static_cast<int>(i) + kRow / 2;
    const cv::Point a(r.x + 6, y), b(r.x + 6 + kSwatch, y);
    if (listed[i]->style == PlotSeries::Style::kLine) {
      cv::line(plot, a, b, listed[i]->color, listed[i]->thickness, cv::LINE_AA);
    } else {
      cv::circle(plot, (a + b) / 2, 4, listed[i]->color, cv::FILLED, cv::LINE_AA);
    }
    PutText(plot, listed[i]->label, {b.x + 8, y + 5}, kTickScale, kBlack);
  }
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double residual = raw / mag;
  const double nice = residual < 1.5 ? 1.0 : residual < 3.0 ? 2.0 : residual < 7.0 ? 5.0 : 10.0;
  const double step = nice * mag;
  const double eps = step * 1e-9;
  for (double k = std::ceil((lo - eps) / step);; k += 1.0) {
    const double v = k * step;
    if (v > hi + eps) break;
    ticks.push_back(std::abs(v) < eps ? 0.0 : v);
    if (ticks.size() > 1000) break;
  }
  return ticks;
}

std::string TickLabel(double v, double step) {
  if (!(step > 0.0)) step = std::max(std::abs(v), 1.0);
  if (std::abs(v) < step * 1e-6) return "0";
  char buf[64];
  const double a = std::max(std::abs(v), step);
  if (a >= 1e4) {
    const double scale = a >= 1e9 ? 1e9 : a >= 1e6 ? 1e6 : 1e3;
    const char* suffix = a >= 1e9 ? "G" : a >= 1e6 ? "M" : "k";
    const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step / scale) + 1e-9)), 0, 3);
    std::snprintf(buf, sizeof buf, "%.*f%s", decimals, v / scale, suffix);
  } else if (step < 1e-3) {
    std::snprintf(buf, sizeof buf, "%.1e", v);
  } else {
    const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 4);
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

cv::Mat DrawPanels(const std::vector<PlotPanel>& panels, int columns, cv::Size panel_size, const std::string& title) {
  ASYNCRL_CHECK(columns >= 1 && panel_size.width > kLeft + kRight + 10 && panel_size.height > kTop + kBottom + 10,
                "columns ", columns, ", panel ", panel_size.width, "x", panel_size.height);
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  const int top = title.empty() ? 0 : 38;
  cv::Mat img(top + rows * panel_size.height, cols * panel_size.width, CV_8UC3, kWhite);
  if (!title.empty()) PutText(img, title, {kLeft, 26}, 0.62, kBlack, 1);
  for (size_t i = 0; i < panels.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    cv::Mat view =
        img(cv::Rect(c * panel_size.width, top + r * panel_size.height, panel_size.width, panel_size.height));
    DrawPanel(view, panels[i]);
  }
  return img;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, bytes);
  } catch (const cv::Exception& e) {
    throw InputError("cannot encode '" + path + "' as PNG: " + e.what());
  }
  if (!ok) throw InputError("cannot encode '" + path + "' as PNG");
  try {
    WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

}  // namespace asyncrl::io
