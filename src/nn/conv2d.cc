#include <algorithm>
#include <type_traits>

#include "asyncrl/nn/init.h"
#include "asyncrl/nn/layers.h"
#include "asyncrl/util/error.h"

namespace asyncrl::nn {

namespace {

std::string KernelString(const char* tag, int h, int w) { return h == w ? Format(tag, h) : Format(tag, h, "x", w); }

// Runs of N floats (N > 0: known at compile time, so the copy is a few vector moves;
// N = 0: n at run time). Plain loops the compiler vectorises.
template <int N>
inline void CopyRun(const float* __restrict src, float* __restrict dst, int n) {
  if constexpr (N > 0) {
    for (int i = 0; i < N; ++i) dst[i] = src[i];
  } else {
    for (int i = 0; i < n; ++i) dst[i] = src[i];
  }
}
template <int N>
inline void AddRun(const float* __restrict src, float* __restrict dst, int n) {
  if constexpr (N > 0) {
    for (int i = 0; i < N; ++i) dst[i] += src[i];
  } else {
    for (int i = 0; i < n; ++i) dst[i] += src[i];
  }
}
inline void ZeroRun(float* dst, int n) {
  for (int i = 0; i < n; ++i) dst[i] = 0.0f;
}

// im2col reads the image and writes col; col2im reads col and adds into the image.
template <bool kAdd>
using ImagePtr = std::conditional_t<kAdd, float*, const float*>;
template <bool kAdd>
using ColPtr = std::conditional_t<kAdd, const float*, float*>;

// im2col (kAdd = false: col <- patches of in) or its adjoint col2im (kAdd = true:
// in += scatter of col, in zeroed by the caller), for one input layout. KW > 0 fixes the
// kernel width at compile time (CHW runs are kernel_w floats long; HWC runs are
// kernel_w * in_c floats and need no specialisation).
template <bool kAdd, ImageLayout kLayout, int KW>
void Patches(const Conv2dShape& s, ImagePtr<kAdd> img_base, Eigen::Index img_stride, int batch, ColPtr<kAdd> col) {
  const int cin = s.in_c, ih = s.in_h, iw = s.in_w, kh = s.kernel_h;
  const int kw = KW > 0 ? KW : s.kernel_w;
  const int oh = s.out_h(), ow = s.out_w();
  const int patch = s.patch_size();
  constexpr bool kChw = kLayout == ImageLayout::kCHW;
  // CHW: one run per (c, ky) of kw floats; HWC: one run per ky of kw * cin floats
  const int run = kChw ? kw : kw * cin;
  const size_t plane = static_cast<size_t>(ih) * iw;
  ColPtr<kAdd> c_ptr = col;
  for (int b = 0; b < batch; ++b) {
    ImagePtr<kAdd> img = img_base + b * img_stride;
    for (int oy = 0; oy < oh; ++oy) {
      const int iy0 = oy * s.stride_h - s.pad_h;
      for (int ox = 0; ox < ow; ++ox, c_ptr += patch) {
        const int ix0 = ox * s.stride_w - s.pad_w;
        ColPtr<kAdd> d = c_ptr;
        if (ix0 >= 0 && ix0 + kw <= iw && iy0 >= 0 && iy0 + kh <= ih) {
          // inside the image: no bounds checks
          if constexpr (kChw) {
            ImagePtr<kAdd> base = img + static_cast<size_t>(iy0) * iw + ix0;
            for (int c = 0; c < cin; ++c, base += plane) {
              for (int ky = 0; ky < kh; ++ky, d += kw) {
                if constexpr (kAdd) {
                  AddRun<KW>(d, base + ky * iw, kw);
                } else {
                  CopyRun<KW>(base + ky * iw, d, kw);
                }
              }
            }
          } else {
            ImagePtr<kAdd> base = img + (static_cast<size_t>(iy0) * iw + ix0) * cin;
            for (int ky = 0; ky < kh; ++ky, d += run) {
              if constexpr (kAdd) {
                AddRun<0>(d, base + static_cast<size_t>(ky) * iw * cin, run);
              } else {
                CopyRun<0>(base + static_cast<size_t>(ky) * iw * cin, d, run);
              }
            }
          }
          continue;
        }
        // at the border: padding reads as zero, and receives nothing
        for (int c = 0; c < (kChw ? cin : 1); ++c) {
          for (int ky = 0; ky < kh; ++ky, d += run) {
            const int iy = iy0 + ky;
            if (iy < 0 || iy >= ih) {
              if constexpr (!kAdd) ZeroRun(d, run);
              continue;
            }
            for (int kx = 0; kx < kw; ++kx) {
              const int ix = ix0 + kx;
              const int n = kChw ? 1 : cin;
              ImagePtr<kAdd> src = kChw ? img + c * plane + static_cast<size_t>(iy) * iw + ix
                                        : img + (static_cast<size_t>(iy) * iw + ix) * cin;
              if (ix < 0 || ix >= iw) {
                if constexpr (!kAdd) ZeroRun(d + kx * n, n);
              } else if constexpr (kAdd) {
                AddRun<0>(d + kx * n, src, n);
              } else {
                CopyRun<0>(src, d + kx * n, n);
              }
            }
          }
        }
      }
    }
  }
}

template <bool kAdd>
void PatchesDispatch(const Conv2dShape& s, ImageLayout layout, ImagePtr<kAdd> img, Eigen::Index stride, int batch,
                     ColPtr<kAdd> col) {
  if (layout == ImageLayout::kHWC) return Patches<kAdd, ImageLayout::kHWC, 0>(s, img, stride, batch, col);
  switch (s.kernel_w) {
    case 3:
      return Patches<kAdd, ImageLayout::kCHW, 3>(s, img, stride, batch, col);
    case 4:
      return Patches<kAdd, ImageLayout::kCHW, 4>(s, img, stride, batch, col);
    case 5:
      return Patches<kAdd, ImageLayout::kCHW, 5>(s, img, stride, batch, col);
    case 8:
      return Patches<kAdd, ImageLayout::kCHW, 8>(s, img, stride, batch, col);
    default:
      return Patches<kAdd, ImageLayout::kCHW, 0>(s, img, stride, batch, col);
  }
}

}  // namespace

bool Conv2dShape::Valid() const {
  return in_c > 0 && in_h > 0 && in_w > 0 && out_c > 0 && kernel_h > 0 && kernel_w > 0 && stride_h > 0 &&
         stride_w > 0 && pad_h >= 0 && pad_w >= 0 && in_h + 2 * pad_h >= kernel_h && in_w + 2 * pad_w >= kernel_w;
}

Conv2d::Conv2d(const Conv2dShape& shape, ImageLayout input_layout, InitKind init, float gain)
    : s_(shape), layout_(input_layout), init_(init), gain_(gain) {
  ASYNCRL_CHECK(s_.Valid(), "Conv2d shape");
}

std::string Conv2d::Describe() const {
  return Format(layout_ == ImageLayout::kHWC ? "conv(hwc) " : "conv ", s_.in_c, "x", s_.in_h, "x", s_.in_w, "->",
                s_.out_c, "x", s_.out_h(), "x", s_.out_w(), " ", KernelString("k", s_.kernel_h, s_.kernel_w), " ",
                KernelString("s", s_.stride_h, s_.stride_w), " ", KernelString("p", s_.pad_h, s_.pad_w));
}

size_t Conv2d::num_params() const { return static_cast<size_t>(s_.out_c) * s_.patch_size() + s_.out_c; }

void Conv2d::Bind(float* params, float* grads) {
  const size_t nw = static_cast<size_t>(s_.out_c) * s_.patch_size();
  Rebind(w_, params, s_.out_c, s_.patch_size());
  Rebind(b_, params + nw, s_.out_c);
  Rebind(dw_, grads, s_.out_c, s_.patch_size());
  Rebind(db_, grads + nw, s_.out_c);
}

void Conv2d::Init(uint64_t seed) {
  Rng rng(seed);
  InitWeight(init_, w_, gain_, s_.patch_size(), s_.out_c * s_.kernel_h * s_.kernel_w, rng);
  b_.setZero();
}

int Conv2d::PatchIndex(int c, int ky, int kx) const {
  return layout_ == ImageLayout::kCHW ? (c * s_.kernel_h + ky) * s_.kernel_w + kx
                                      : (ky * s_.kernel_w + kx) * s_.in_c + c;
}

// One column of col per output pixel (sample-major, then row-major pixels), written front
// to back; the reads are runs of kernel_w floats (CHW: one channel's row) or
// kernel_w * in_c floats (HWC: all channels of kernel_w adjacent pixels).
void Conv2d::Im2col(const float* in, Eigen::Index in_stride, int batch, float* col) const {
  PatchesDispatch<false>(s_, layout_, in, in_stride, batch, col);
}

void Conv2d::Col2im(const float* dcol, int batch, float* dx) const {
  const size_t in_rows = static_cast<size_t>(input_rows());
  std::fill(dx, dx + in_rows * batch, 0.0f);
  PatchesDispatch<true>(s_, layout_, dx, static_cast<Eigen::Index>(in_rows), batch, dcol);
}

ConstView Conv2d::Forward(ConstView in) {
  ASYNCRL_DCHECK(in.rows() == input_rows());
  const int batch = static_cast<int>(in.cols());
  const Eigen::Index n = static_cast<Eigen::Index>(batch) * s_.out_h() * s_.out_w();
  col_.resize(s_.patch_size(), n);
  Im2col(in.data(), in.outerStride(), batch, col_.data());
  y_.resize(output_rows(), batch);
  MatrixMap y(y_.data(), s_.out_c, n);
  y.colwise() = b_;
  gemm_y_.AddProduct(w_, false, col_, false, y);
  return View(y_);
}

ConstView Conv2d::Backward(ConstView grad_out, bool want_input_grad) {
  const int batch = static_cast<int>(grad_out.cols());
  ASYNCRL_DCHECK(grad_out.rows() == output_rows());
  const Eigen::Index n = static_cast<Eigen::Index>(batch) * s_.out_h() * s_.out_w();
  ASYNCRL_DCHECK(col_.cols() == n);
  const float* g = grad_out.data();
  if (grad_out.outerStride() != grad_out.rows()) {
    dy_contig_ = grad_out;
    g = dy_contig_.data();
  }
  Eigen::Map<const Matrix> dy(g, s_.out_c, n);
  // dW = dY colᵀ, computed as its transpose col dYᵀ: packing the big col operand as the
  // left-hand side reads it in its own (column-major) order, which measured faster
  dwt_.setZero(s_.patch_size(), s_.out_c);
  gemm_dw_.AddProduct(col_, false, dy, true, dwt_);
  dw_ += dwt_.transpose();
  db_.noalias() += dy.rowwise().sum();
  if (!want_input_grad) return Empty();
  dcol_.setZero(s_.patch_size(), n);
  gemm_dcol_.AddProduct(w_, true, dy, false, dcol_);
  dx_.resize(input_rows(), batch);
  Col2im(dcol_.data(), batch, dx_.data());
  return View(dx_);
}

double Conv2d::ForwardFlops(int batch) const {
  const double n = static_cast<double>(batch) * s_.out_h() * s_.out_w();
  return (2.0 * s_.out_c * s_.patch_size() + s_.out_c) * n;
}

double Conv2d::BackwardFlops(int batch, bool input_grad) const {
  const double n = static_cast<double>(batch) * s_.out_h() * s_.out_w();
  const double k = s_.patch_size();
  // dW, db; then dcol and the col2im additions
  return (2.0 * s_.out_c * k + s_.out_c) * n + (input_grad ? (2.0 * s_.out_c * k + k) * n : 0.0);
}

}  // namespace asyncrl::nn
