// Anti-aliased polygon filling by exact area coverage, for pictures drawn directly at
// their target size (CarRacing's 96x96 observation).
//
// Each pixel (c, r) is the square [c, c+1) x [r, r+1) (y down). A polygon's coverage of a
// pixel is the exact fraction of the square inside it: every edge adds, per pixel row, the
// signed area it encloses to its right into an accumulation row (the idea behind font
// rasterisers such as font-rs), and a running sum along the row turns those into
// coverage. Polygons are grouped into layers: within a layer, coverages add up and colours
// are averaged by coverage, so abutting polygons (road tiles, their borders) meet without
// seams of the colour below; a finished layer is blended over the picture with the
// summed coverage (at most 1) as alpha.
//
// Drawing allocates nothing once Begin has sized the buffers for a picture size.
#pragma once

#include <opencv2/core.hpp>
#include <span>
#include <vector>

namespace asyncrl::env {

struct RasterPoint {
  double x = 0.0, y = 0.0;  // pixels, origin at the top-left corner of the picture
};

class Raster {
 public:
  // Starts a width x height picture of colour (r, g, b) in 0..255; buffers are kept when the
  // size has not changed.
  void Begin(int width, int height, float r, float g, float b);
  // Adds a closed polygon (either winding, not self-intersecting) to the current layer.
  // Parts outside the picture are clipped.
  void Fill(std::span<const RasterPoint> points, float r, float g, float b);
  // Blends the current layer over the picture and starts an empty one.
  void EndLayer();
  // The picture as CV_8UC3 RGB (`out` reused when it already has the size and type).
  void Finish(cv::Mat& out) const;

  int width() const { return w_; }
  int height() const { return h_; }

 private:
  // Accumulates one edge, clipped to the columns [0, w].
  void Edge(RasterPoint a, RasterPoint b);
  // An edge with both ends in the columns [0, w].
  void Segment(double x0, double y0, double x1, double y1);

  int w_ = 0, h_ = 0;
  std::vector<float> acc_;                       // (w + 2) x h signed-area differences, all zero between Fills
  std::vector<float> layer_;                     // w x h x 4: coverage, coverage * r, * g, * b
  std::vector<float> image_;                     // w x h x 3
  int lx0_ = 0, ly0_ = 0, lx1_ = -1, ly1_ = -1;  // the layer's touched pixels, inclusive
};

}  // namespace asyncrl::env
