#include "asyncrl/env/raster.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "asyncrl/util/error.h"

namespace asyncrl::env {

namespace {

// The integral of clamp(u, 0, 1) from -inf to u.
inline double RampIntegral(double u) {
  if (u <= 0.0) return 0.0;
  if (u < 1.0) return 0.5 * u * u;
  return u - 0.5;
}

}  // namespace

void Raster::Begin(int width, int height, float r, float g, float b) {
  ASYNCRL_CHECK(width > 0 && height > 0, "Raster size ", width, "x", height);
  if (width != w_ || height != h_) {
    w_ = width;
    h_ = height;
    acc_.assign(static_cast<std::size_t>(w_ + 2) * h_, 0.0f);
    layer_.assign(static_cast<std::size_t>(w_) * h_ * 4, 0.0f);
    image_.resize(static_cast<std::size_t>(w_) * h_ * 3);
  }
  for (std::size_t i = 0; i < image_.size(); i += 3) {
    image_[i] = r;
    image_[i + 1] = g;
    image_[i + 2] = b;
  }
  lx0_ = ly0_ = 0;
  lx1_ = ly1_ = -1;
}

void Raster::Segment(double x0, double y0, double x1, double y1) {
  double dir = 1.0;
  if (y0 > y1) {
    std::swap(x0, x1);
    std::swap(y0, y1);
    dir = -1.0;
  }
  if (y1 <= 0.0 || y0 >= h_ || y1 == y0) return;
  const double dxdy = (x1 - x0) / (y1 - y0);
  const int r0 = static_cast<int>(std::floor(std::max(y0, 0.0)));
  const int r1 = std::min(h_, static_cast<int>(std::ceil(std::min(y1, static_cast<double>(h_)))));
  const int stride = w_ + 2;
  for (int r = r0; r < r1; ++r) {
    const double ys = std::max(y0, static_cast<double>(r)), ye = std::min(y1, static_cast<double>(r + 1));
    if (ye <= ys) continue;
    const double xs = x0 + (ys - y0) * dxdy, xe = x0 + (ye - y0) * dxdy;
    const double d = (ye - ys) * dir;  // signed height of the piece in this row
    const double lo = std::max(0.0, std::min(xs, xe)), hi = std::min(static_cast<double>(w_), std::max(xs, xe));
    float* row = acc_.data() + static_cast<std::size_t>(r) * stride;
    const int i0 = static_cast<int>(lo), i1 = static_cast<int>(hi);
    // f(j): the area this piece covers to its right within pixel j, as a running total
    // that reaches d past the piece; row[j] gets its differences
    double prev = 0.0;
    if (hi - lo < 1e-7) {  // (near-)vertical: the share of pixel i0 right of x
      const double xm = 0.5 * (lo + hi);
      prev = d * std::clamp(i0 + 1 - xm, 0.0, 1.0);
      row[i0] += static_cast<float>(prev);
      row[i0 + 1] += static_cast<float>(d - prev);
      continue;
    }
    const double scale = d / (hi - lo);
    for (int j = i0; j <= i1; ++j) {
      const double f = scale * (RampIntegral(j + 1 - lo) - RampIntegral(j + 1 - hi));
      row[j] += static_cast<float>(f - prev);
      prev = f;
    }
    row[i1 + 1] += static_cast<float>(d - prev);
  }
}

void Raster::Edge(RasterPoint a, RasterPoint b) {
  if (a.y == b.y) return;  // horizontal edges enclose nothing
  const double w = w_;
  // split where the edge crosses x = 0 and x = w, then clamp: left of the picture an edge
  // counts as lying on its left border, right of it as not there at all
  double ts[4] = {0.0, 0.0, 0.0, 1.0};
  int n = 1;
  const double dx = b.x - a.x;
  if (dx != 0.0) {
    for (double edge_x : {0.0, w}) {
      const double t = (edge_x - a.x) / dx;
      if (t > 0.0 && t < 1.0) ts[n++] = t;
    }
  }
  if (n == 3 && ts[1] > ts[2]) std::swap(ts[1], ts[2]);  // both crossings, in order
  ts[n++] = 1.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double t0 = ts[k], t1 = ts[k + 1];
    const double xa = a.x + dx * t0, xb = a.x + dx * t1;
    const double ya = a.y + (b.y - a.y) * t0, yb = a.y + (b.y - a.y) * t1;
    if (0.5 * (xa + xb) >= w) continue;
    Segment(std::clamp(xa, 0.0, w), ya, std::clamp(xb, 0.0, w), yb);
  }
}

void Raster::Fill(std::span<const RasterPoint> points, float r, float g, float b) {
  if (points.size() < 3) return;
  double min_x = points[0].x, max_x = points[0].x, min_y = points[0].y, max_y = points[0].y;
  for (const RasterPoint& p : points) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  if (max_x <= 0.0 || min_x >= w_ || max_y <= 0.0 || min_y >= h_) return;
  if (!(std::isfinite(min_x) && std::isfinite(max_x) && std::isfinite(min_y) && std::isfinite(max_y))) return;
  for (std::size_t i = 0; i < points.size(); ++i) Edge(points[i], points[(i + 1) % points.size()]);

  const int c0 = static_cast<int>(std::max(0.0, min_x));
  const int c1 = std::min(w_ - 1, static_cast<int>(std::min(max_x, static_cast<double>(w_))));
  const int clear_end = std::min(w_ + 1, static_cast<int>(std::min(max_x, static_cast<double>(w_))) + 1);
  const int r0 = static_cast<int>(std::max(0.0, min_y));
  const int r1 = std::min(h_ - 1, static_cast<int>(std::ceil(std::min(max_y, static_cast<double>(h_)))) - 1);
  const int stride = w_ + 2;
  for (int y = r0; y <= r1; ++y) {
    float* row = acc_.data() + static_cast<std::size_t>(y) * stride;
    float* out = layer_.data() + static_cast<std::size_t>(y) * w_ * 4;
    float sum = 0.0f;
    for (int x = c0; x <= c1; ++x) {
      sum += row[x];
      row[x] = 0.0f;
      const float c = std::min(1.0f, std::abs(sum));
      if (c > 0.0f) {
        float* p = out + static_cast<std::ptrdiff_t>(x) * 4;
        p[0] += c;
        p[1] += c * r;
        p[2] += c * g;
        p[3] += c * b;
      }
    }
    for (int x = c1 + 1; x <= clear_end; ++x) row[x] = 0.0f;
  }
  if (lx1_ < lx0_) {
    lx0_ = c0, lx1_ = c1, ly0_ = r0, ly1_ = r1;
  } else {
    lx0_ = std::min(lx0_, c0), lx1_ = std::max(lx1_, c1), ly0_ = std::min(ly0_, r0), ly1_ = std::max(ly1_, r1);
  }
}

void Raster::EndLayer() {
  for (int y = ly0_; y <= ly1_; ++y) {
    float* layer = layer_.data() + static_cast<std::size_t>(y) * w_ * 4;
    float* image = image_.data() + static_cast<std::size_t>(y) * w_ * 3;
    for (int x = lx0_; x <= lx1_; ++x) {
      float* l = layer + static_cast<std::ptrdiff_t>(x) * 4;
      const float cov = l[0];
      if (cov > 0.0f) {
        const float alpha = std::min(1.0f, cov), inv = 1.0f / cov;
        float* p = image + static_cast<std::ptrdiff_t>(x) * 3;
        for (int k = 0; k < 3; ++k) p[k] += (l[k + 1] * inv - p[k]) * alpha;
      }
      l[0] = l[1] = l[2] = l[3] = 0.0f;
    }
  }
  lx0_ = ly0_ = 0;
  lx1_ = ly1_ = -1;
}

void Raster::Finish(cv::Mat& out) const {
  out.create(h_, w_, CV_8UC3);
  for (int y = 0; y < h_; ++y) {
    uint8_t* dst = out.ptr<uint8_t>(y);
    const float* src = image_.data() + static_cast<std::size_t>(y) * w_ * 3;
    for (int i = 0; i < w_ * 3; ++i) dst[i] = static_cast<uint8_t>(std::clamp(src[i] + 0.5f, 0.0f, 255.0f));
  }
}

}  // namespace asyncrl::env
