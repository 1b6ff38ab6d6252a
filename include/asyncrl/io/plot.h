// Line charts drawn with OpenCV, for learning curves: a grid of panels, each with its
// series, "nice" ticks (1, 2, 5 x 10^k), a grid, dashed reference lines and a legend,
// written as PNG. No Python and no plotting library: what OpenCV draws is enough for
// curves, and the installed asyncrl binary can draw them wherever it runs.
//
// Colours are cv::Scalar in BGR order (OpenCV's, and imwrite's); images are CV_8UC3 BGR.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace asyncrl::io {

struct PlotSeries {
  enum class Style {
    kLine,    // a polyline through the points, broken at non-finite values
    kDots,    // a small dot per point (raw, numerous data: draw these first, light)
    kMarker,  // a larger filled circle per point, with error bars from y_err if given
  };
  std::string label;  // in the legend; empty: not listed
  std::vector<double> x, y;
  std::vector<double> y_err;  // kMarker: half-length of the error bar (empty: none)
  cv::Scalar color{180, 119, 31};
  Style style = Style::kLine;
  int thickness = 2;  // line width / dot radius in pixels
};

struct PlotPanel {
  std::string title;                      // above the panel: what is drawn
  std::string x_label;                    // below the x axis
  std::vector<PlotSeries> series;         // drawn in order
  std::vector<double> hlines;             // dashed grey horizontal lines (e.g. a target return)
  std::vector<std::string> hline_labels;  // beside each hline (may be shorter)
};

// About `target` ticks at multiples of a nice step covering [lo, hi] (lo < hi), from the
// first multiple >= lo to the last <= hi.
std::vector<double> NiceTicks(double lo, double hi, int target);

// A tick label for value v on an axis with tick spacing `step`: SI suffixes for large
// values (1.5M, 200k), enough decimals for small steps, "0" for zero.
std::string TickLabel(double v, double step);

// Draws panels into a grid `columns` wide, each panel_size pixels, under an optional
// figure title. A panel without finite data says so in its middle.
cv::Mat DrawPanels(const std::vector<PlotPanel>& panels, int columns, cv::Size panel_size,
                   const std::string& title = "");

// Encodes a BGR image as PNG and writes it atomically (WriteFileAtomic). Throws
// InputError naming the path when it cannot.
void WritePng(const std::string& path, const cv::Mat& image);

}  // namespace asyncrl::io
