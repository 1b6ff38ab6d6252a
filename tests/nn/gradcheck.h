// The one gradient-check helper of the nn tests, and its one tolerance policy.
//
// Numeric derivative: central difference n_i = (f(x + h e_i) - f(x - h e_i)) / (x+ - x-)
// with h = 1e-2 on the float value x_i (x+ and x- are the float values actually stored,
// so float rounding of the step does not bias n_i). The scalar loss f is computed by the
// caller in double precision from float forward passes, usually a fixed random projection
// sum_k r_k out_k of the output, so that every output contributes.
//
// Tolerance policy: coordinate i passes iff
//     |a_i - n_i| <= rtol * (|a_i| + |n_i|) + atol * s,   rtol = 1e-2, atol = 1e-3,
// where a_i is the analytic gradient and s = max_i |n_i| over the checked coordinates of
// that tensor. rtol bounds the relative error of every gradient of a size that matters;
// the atol * s term absorbs the float rounding noise of the forward pass (about
// 1e-6 |f| / h) on coordinates whose gradient is a thousandth of the largest one. A check
// passes iff every checked coordinate passes; it reports the worst ratio
// |a - n| / (rtol (|a| + |n|) + atol s), which is <= 1 on success. h = 1e-2 keeps the
// rounding noise well below rtol and the truncation error (h^2 f''' / 6) far below it for
// the smooth functions checked.
//
// Kinks: a ReLU network is piecewise linear in each parameter, with a kink wherever a
// ReLU's input crosses zero, and a step across a kink makes the central difference
// meaningless. Such checks pass options.region, a fingerprint of the ReLU activity
// pattern (ReluPattern) read after every loss(); a coordinate whose x + h or x - h has a
// pattern other than x's is skipped. Within one pattern the function is smooth (linear in
// a ReLU torso), so the remaining coordinates are held to the same tolerance. Skipping
// depends on f only, never on the analytic gradient, so it cannot hide a wrong gradient;
// the check fails if more than max_skipped_fraction of the coordinates were skipped.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <numeric>
#include <string>
#include <vector>

#include "asyncrl/nn/layers.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::nn::testing {

// Prints the seed of a randomised test and returns it.
inline uint64_t TestSeed(uint64_t seed) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::printf("[   seed   ] %s.%s seed=%llu\n", info ? info->test_suite_name() : "?", info ? info->name() : "?",
              static_cast<unsigned long long>(seed));
  return seed;
}

inline Matrix RandomNormal(Eigen::Index rows, Eigen::Index cols, Rng& rng, float scale = 1.0f) {
  Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * static_cast<float>(rng.Normal());
  return m;
}

inline Matrix RandomUniform(Eigen::Index rows, Eigen::Index cols, Rng& rng, float lo, float hi) {
  Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = static_cast<float>(rng.Uniform(lo, hi));
  return m;
}

// sum_k r_k out_k in double.
inline double Project(ConstView out, const Matrix& r) {
  ASYNCRL_CHECK(out.rows() == r.rows() && out.cols() == r.cols());
  double s = 0.0;
  for (Eigen::Index j = 0; j < out.cols(); ++j)
    for (Eigen::Index i = 0; i < out.rows(); ++i) s += static_cast<double>(r(i, j)) * static_cast<double>(out(i, j));
  return s;
}
inline double Project(const Matrix& out, const Matrix& r) { return Project(View(out), r); }

struct GradCheckOptions {
  double step = 1e-2;
  double rtol = 1e-2;
  double atol = 1e-3;
  size_t max_coords = 300;  // more coordinates than this: a seeded random sample
  uint64_t seed = 0;        // of the coordinate sample
  // ReLU networks: the activity pattern after the last loss() (see above); empty: smooth
  std::function<uint64_t()> region;
  double max_skipped_fraction = 0.5;
};

struct GradCheckResult {
  std::string what;
  size_t size = 0, checked = 0, skipped = 0, failed = 0;
  double worst_ratio = 0.0;
  size_t worst_index = 0;
  double worst_analytic = 0.0, worst_numeric = 0.0;
  bool ok = false;

  std::string Summary() const {
    return Format(what, ": ", ok ? "ok" : "FAILED", ", checked ", checked, " of ", size,
                  ", skipped (ReLU pattern changed) ", skipped, ", failed ", failed, ", worst ratio ", worst_ratio,
                  " at [", worst_index, "] analytic ", worst_analytic, " numeric ", worst_numeric);
  }
};

// Checks analytic[i] = d loss / d x[i]. loss() reads x; x is restored afterwards.
inline GradCheckResult CheckGradient(const std::string& what, float* x, size_t n, const float* analytic,
                                     const std::function<double()>& loss, const GradCheckOptions& opt = {}) {
  GradCheckResult r;
  r.what = what;
  r.size = n;
  std::vector<size_t> coords(n);
  std::iota(coords.begin(), coords.end(), size_t{0});
  if (n > opt.max_coords) {
    Rng rng(opt.seed);
    for (size_t i = 0; i < opt.max_coords; ++i) std::swap(coords[i], coords[i + rng.Below(n - i)]);
    coords.resize(opt.max_coords);
    std::sort(coords.begin(), coords.end());
  }
  const std::vector<float> a(analytic, analytic + n);  // loss() may reuse the buffer
  // the forward pass at x: its ReLU pattern is the reference
  loss();
  const uint64_t region0 = opt.region ? opt.region() : 0;
  std::vector<double> numeric(coords.size());
  std::vector<bool> skip(coords.size(), false);
  double scale = 0.0;
  for (size_t k = 0; k < coords.size(); ++k) {
    float& xi = x[coords[k]];
    const float saved = xi;
    const float xp = static_cast<float>(saved + opt.step);
    const float xm = static_cast<float>(saved - opt.step);
    xi = xp;
    const double fp = loss();
    skip[k] = opt.region && opt.region() != region0;
    xi = xm;
    const double fm = loss();
    skip[k] = skip[k] || (opt.region && opt.region() != region0);
    xi = saved;
    numeric[k] = (fp - fm) / (static_cast<double>(xp) - xm);
    if (!skip[k]) scale = std::max(scale, std::abs(numeric[k]));
  }
  loss();  // leaves the forward state of the unperturbed x behind
  for (size_t k = 0; k < coords.size(); ++k) {
    if (skip[k]) {
      ++r.skipped;
      continue;
    }
    ++r.checked;
    const double ak = a[coords[k]], nk = numeric[k];
    const double bound = opt.rtol * (std::abs(ak) + std::abs(nk)) + opt.atol * scale + 1e-12;
    const double ratio = std::abs(ak - nk) / bound;
    if (ratio > 1.0) ++r.failed;
    if (ratio >= r.worst_ratio) {
      r.worst_ratio = ratio;
      r.worst_index = coords[k];
      r.worst_analytic = ak;
      r.worst_numeric = nk;
    }
  }
  const bool too_many_skipped =
      static_cast<double>(r.skipped) > opt.max_skipped_fraction * static_cast<double>(coords.size());
  r.ok = r.failed == 0 && !too_many_skipped && (n == 0 || r.checked > 0);
  return r;
}

// A layer with its own parameter and gradient buffers.
struct BoundLayer {
  std::vector<float> params, grads;
};
inline BoundLayer BindAndInit(Layer& layer, uint64_t seed) {
  BoundLayer b{std::vector<float>(layer.num_params()), std::vector<float>(layer.num_params())};
  layer.Bind(b.params.data(), b.grads.data());
  layer.Init(seed);
  return b;
}

struct LayerCheck {
  GradCheckResult params, input;
};

// The standard check of a layer: random projection r of the output as the loss, the
// parameter gradient from Backward into zeroed grads, and d loss / d input.
inline LayerCheck CheckLayer(Layer& layer, Matrix input, uint64_t seed, const GradCheckOptions& opt = {}) {
  BoundLayer buf = BindAndInit(layer, DeriveSeed(seed, 1));
  Rng rng(DeriveSeed(seed, 2));
  const Matrix r = RandomNormal(layer.output_rows(), input.cols(), rng);
  const auto loss = [&] { return Project(layer.Forward(View(input)), r); };
  layer.Forward(View(input));
  const ConstView dx_view = layer.Backward(View(r), true);
  const Matrix dx = dx_view;
  GradCheckOptions o = opt;
  o.seed = DeriveSeed(seed, 3);
  LayerCheck c;
  c.params =
      CheckGradient(layer.Describe() + " params", buf.params.data(), buf.params.size(), buf.grads.data(), loss, o);
  c.input = CheckGradient(layer.Describe() + " input", input.data(), input.size(), dx.data(), loss, o);
  return c;
}

// FNV-1a hash of which units of every ReLU layer of the model are active (> 0) after
// its last Forward.
inline uint64_t ReluPattern(const Model& model) {
  uint64_t h = 1469598103934665603ULL;
  for (size_t i = 0; i < model.num_layers(); ++i) {
    const auto* relu = dynamic_cast<const ReLU*>(&model.layer(i));
    if (relu == nullptr) continue;
    const Matrix& y = relu->output();
    for (Eigen::Index k = 0; k < y.size(); ++k) h = (h ^ (y.data()[k] > 0.0f ? 1u : 2u)) * 1099511628211ULL;
  }
  return h;
}

}  // namespace asyncrl::nn::testing
