// The layers models are built from. A layer owns no parameters: Bind points its Eigen
// maps at num_params() floats of a model's flat parameter buffer and as many of its
// gradient buffer. It owns its activations and scratch matrices, sized on the first
// Forward/Backward of a batch size and reused while the batch size stays the same, so
// the steady state allocates nothing.
//
// Batches are column-major: (rows = features) x (cols = samples). Forward returns a view
// of the layer's own output, valid until its next Forward. Backward adds d loss / d params
// into the bound gradients and, when asked, returns d loss / d input (a view valid until
// the next Backward). A layer may keep a view of its input for Backward (KeepsInputView):
// whoever calls Forward then keeps the input alive and unchanged until Backward.
#pragma once

#include <cstdint>
#include <new>
#include <string>
#include <vector>

#include "asyncrl/nn/eigen.h"  // Eigen, minus GCC 12 false warnings (see there)
#include "asyncrl/nn/gemm.h"
#include "asyncrl/nn/model.h"

namespace asyncrl::nn {

// A read-only view of a column-major float matrix (any outer stride).
using ConstView = Eigen::Map<const Matrix, Eigen::Unaligned, Eigen::OuterStride<>>;
using VectorMap = Eigen::Map<Vector>;

inline ConstView View(const Matrix& m) {
  return ConstView(m.data(), m.rows(), m.cols(), Eigen::OuterStride<>(m.rows()));
}
inline ConstView View(const MatrixMap& m) {
  return ConstView(m.data(), m.rows(), m.cols(), Eigen::OuterStride<>(m.rows()));
}
inline ConstView View(const Eigen::Ref<const Matrix>& m) {
  return ConstView(m.data(), m.rows(), m.cols(), Eigen::OuterStride<>(m.outerStride()));
}

// Points a view at other's data (Map's operator= would copy coefficients instead).
inline void Rebind(ConstView& view, const ConstView& other) { new (&view) ConstView(other); }
inline void Rebind(MatrixMap& map, float* data, Eigen::Index rows, Eigen::Index cols) {
  new (&map) MatrixMap(data, rows, cols);
}
inline void Rebind(VectorMap& map, float* data, Eigen::Index size) { new (&map) VectorMap(data, size); }

class Layer {
 public:
  virtual ~Layer() = default;

  // Kind and shape for Model::Signature, e.g. "linear 4->128".
  virtual std::string Describe() const = 0;
  virtual int input_rows() const = 0;
  virtual int output_rows() const = 0;

  virtual size_t num_params() const { return 0; }
  // Points the parameter and gradient views at num_params() floats of each buffer.
  virtual void Bind(float* /*params*/, float* /*grads*/) {}
  // Initialises the bound parameters; deterministic for a seed.
  virtual void Init(uint64_t /*seed*/) {}

  // in: input_rows() x B.
  virtual ConstView Forward(ConstView in) = 0;
  // grad_out: output_rows() x B of the last Forward. Returns d loss / d input when
  // want_input_grad, else an empty view (and skips that work).
  virtual ConstView Backward(ConstView grad_out, bool want_input_grad) = 0;

  // Whether Forward keeps a view of its input that Backward reads.
  virtual bool KeepsInputView() const { return false; }

  // Floating point operations (multiply-add = 2, element-wise op = 1) actually computed.
  virtual double ForwardFlops(int batch) const = 0;
  virtual double BackwardFlops(int batch, bool input_grad) const = 0;

 protected:
  static ConstView Empty() { return ConstView(nullptr, 0, 0, Eigen::OuterStride<>(1)); }
};

// y = W x + b; W is (out x in) column-major, then b (out). Params: out*in + out.
class Linear : public Layer {
 public:
  Linear(int in, int out, InitKind init = InitKind::kOrthogonal, float gain = 1.0f);

  std::string Describe() const override;
  int input_rows() const override { return in_; }
  int output_rows() const override { return out_; }
  size_t num_params() const override { return static_cast<size_t>(out_) * in_ + out_; }
  void Bind(float* params, float* grads) override;
  void Init(uint64_t seed) override;
  ConstView Forward(ConstView in) override;
  ConstView Backward(ConstView grad_out, bool want_input_grad) override;
  bool KeepsInputView() const override { return true; }
  double ForwardFlops(int batch) const override;
  double BackwardFlops(int batch, bool input_grad) const override;

  MatrixMap& weight() { return w_; }
  VectorMap& bias() { return b_; }
  MatrixMap& weight_grad() { return dw_; }
  VectorMap& bias_grad() { return db_; }

 private:
  int in_, out_;
  InitKind init_;
  float gain_;
  MatrixMap w_{nullptr, 0, 0}, dw_{nullptr, 0, 0};
  VectorMap b_{nullptr, 0}, db_{nullptr, 0};
  ConstView x_ = Empty();
  Buffer y_, dx_;
  Gemm gemm_y_, gemm_dw_, gemm_dx_;
};

// Pixel order of an image stored in one column.
enum class ImageLayout {
  kCHW,  // channel-major: x[(c * H + y) * W + x] (observations)
  kHWC,  // channels-last: x[(y * W + x) * C + c] (Conv2d outputs)
};

struct Conv2dShape {
  int in_c = 1, in_h = 1, in_w = 1;
  int out_c = 1;
  int kernel_h = 1, kernel_w = 1;
  int stride_h = 1, stride_w = 1;
  int pad_h = 0, pad_w = 0;  // zero padding on both sides

  int out_h() const { return (in_h + 2 * pad_h - kernel_h) / stride_h + 1; }
  int out_w() const { return (in_w + 2 * pad_w - kernel_w) / stride_w + 1; }
  // Rows of one column of the im2col matrix: in_c * kernel_h * kernel_w.
  int patch_size() const { return in_c * kernel_h * kernel_w; }
  bool Valid() const;
};

// 2-D convolution (cross-correlation) of each column's image, as im2col + one GEMM for
// the whole batch: col (patch_size x B*out_h*out_w) holds one receptive field per column
// and Y = W col, so the output of each sample is channels-last (HWC) with no reordering.
// The input is CHW (an observation) or HWC (another Conv2d's output); the patch order
// follows the input so that im2col copies contiguous runs: (c, ky, kx) for CHW,
// (ky, kx, c) for HWC. Params: W (out_c x patch_size) column-major, then b (out_c).
// Backward: dW += dY colᵀ (computed as (col dYᵀ)ᵀ), db += row sums of dY, and for the
// input gradient dcol = Wᵀ dY followed by col2im.
class Conv2d : public Layer {
 public:
  Conv2d(const Conv2dShape& shape, ImageLayout input_layout, InitKind init = InitKind::kOrthogonal, float gain = 1.0f);

  std::string Describe() const override;
  int input_rows() const override { return s_.in_c * s_.in_h * s_.in_w; }
  int output_rows() const override { return s_.out_c * s_.out_h() * s_.out_w(); }
  size_t num_params() const override;
  void Bind(float* params, float* grads) override;
  void Init(uint64_t seed) override;
  ConstView Forward(ConstView in) override;
  ConstView Backward(ConstView grad_out, bool want_input_grad) override;
  double ForwardFlops(int batch) const override;
  double BackwardFlops(int batch, bool input_grad) const override;

  const Conv2dShape& shape() const { return s_; }
  ImageLayout input_layout() const { return layout_; }
  // Column of W holding the weight of input channel c at kernel offset (ky, kx).
  int PatchIndex(int c, int ky, int kx) const;
  MatrixMap& weight() { return w_; }
  VectorMap& bias() { return b_; }

 protected:
  // im2col of a batch: in (input_rows x batch, column stride in_stride) -> col
  // (patch_size x batch*out_h*out_w). Virtual only so tests can plant a wrong offset.
  virtual void Im2col(const float* in, Eigen::Index in_stride, int batch, float* col) const;
  // The adjoint of Im2col: dx (input_rows x batch, zeroed here) += scatter of dcol.
  virtual void Col2im(const float* dcol, int batch, float* dx) const;

 private:
  Conv2dShape s_;
  ImageLayout layout_;
  InitKind init_;
  float gain_;
  MatrixMap w_{nullptr, 0, 0}, dw_{nullptr, 0, 0};
  VectorMap b_{nullptr, 0}, db_{nullptr, 0};
  Matrix col_, y_, dcol_, dx_, dy_contig_, dwt_;
  Gemm gemm_y_, gemm_dw_, gemm_dcol_;
};

// Element-wise max(x, 0); Backward masks by the kept output.
class ReLU : public Layer {
 public:
  explicit ReLU(int size) : size_(size) {}
  // The output of the last Forward.
  const MatrixMap& output() const { return y_; }
  std::string Describe() const override { return "relu"; }
  int input_rows() const override { return size_; }
  int output_rows() const override { return size_; }
  ConstView Forward(ConstView in) override;
  ConstView Backward(ConstView grad_out, bool want_input_grad) override;
  double ForwardFlops(int batch) const override { return double(size_) * batch; }
  double BackwardFlops(int batch, bool input_grad) const override { return input_grad ? double(size_) * batch : 0.0; }

 private:
  int size_;
  Buffer y_, dx_;
};

// Element-wise tanh; Backward uses 1 - y^2 of the kept output.
class Tanh : public Layer {
 public:
  explicit Tanh(int size) : size_(size) {}
  std::string Describe() const override { return "tanh"; }
  int input_rows() const override { return size_; }
  int output_rows() const override { return size_; }
  ConstView Forward(ConstView in) override;
  ConstView Backward(ConstView grad_out, bool want_input_grad) override;
  double ForwardFlops(int batch) const override { return double(size_) * batch; }
  double BackwardFlops(int batch, bool input_grad) const override { return input_grad ? 3.0 * size_ * batch : 0.0; }

 private:
  int size_;
  Buffer y_, dx_;
};

// Marks an image becoming a feature vector. A column already is the flat image, so
// Forward and Backward pass their argument through (no copy); it names the shape.
class Flatten : public Layer {
 public:
  // from: the image shape, e.g. "64x7x7"; size: its number of floats.
  Flatten(std::string from, int size) : from_(std::move(from)), size_(size) {}
  std::string Describe() const override;
  int input_rows() const override { return size_; }
  int output_rows() const override { return size_; }
  ConstView Forward(ConstView in) override { return in; }
  ConstView Backward(ConstView grad_out, bool want_input_grad) override { return want_input_grad ? grad_out : Empty(); }
  double ForwardFlops(int) const override { return 0.0; }
  double BackwardFlops(int, bool) const override { return 0.0; }

 private:
  std::string from_;
  int size_;
};

// LSTM cell (Hochreiter & Schmidhuber 1997, with forget gate) over a sequence: the
// columns of the input are consecutive time steps of one sequence.
//   z_t = Wx x_t + Wh h_{t-1} + b,  gate rows [i; f; g; o] (H each)
//   i, f, o = sigmoid, g = tanh;  c_t = f * c_{t-1} + i * g;  h_t = o * tanh(c_t)
// Backward is backpropagation through time over all columns; the gradient does not flow
// into the state before column 0 (truncated BPTT), nor across an episode start, where the
// state was zeroed. Params: Wx (4H x in), Wh (4H x H), both column-major, then b (4H).
// Init: Wx and Wh orthogonal (per the model's InitKind) with gain 1, b = 0 except the
// forget-gate bias = 1 (Jozefowicz et al. 2015), so early gradients flow through c.
class LSTMCell : public Layer {
 public:
  LSTMCell(int in, int hidden, InitKind init = InitKind::kOrthogonal);

  std::string Describe() const override;
  int input_rows() const override { return in_; }
  int output_rows() const override { return hidden_; }
  int hidden() const { return hidden_; }
  size_t num_params() const override;
  void Bind(float* params, float* grads) override;
  void Init(uint64_t seed) override;
  // From the zero state, no resets.
  ConstView Forward(ConstView in) override { return Forward(in, nullptr, nullptr); }
  // state: the state before column 0 (nullptr: zeros), updated to the state after the
  // last column. episode_start[t] != 0 zeroes the state before step t.
  ConstView Forward(const ConstView& in, RecurrentState* state, const uint8_t* episode_start);
  ConstView Backward(ConstView grad_out, bool want_input_grad) override;
  bool KeepsInputView() const override { return true; }
  double ForwardFlops(int batch) const override;
  double BackwardFlops(int batch, bool input_grad) const override;

 private:
  int in_, hidden_;
  InitKind init_;
  MatrixMap wx_{nullptr, 0, 0}, wh_{nullptr, 0, 0}, dwx_{nullptr, 0, 0}, dwh_{nullptr, 0, 0};
  VectorMap b_{nullptr, 0}, db_{nullptr, 0};
  ConstView x_ = Empty();
  Matrix gates_;            // 4H x T: activated gates [i; f; g; o]
  Matrix h_prev_, c_prev_;  // H x T: state entering step t (after a reset)
  Matrix tanh_c_;           // H x T
  Matrix h_;                // H x T: the output
  Matrix dgates_, dx_;
  Vector h_cur_, c_cur_, dh_next_, dc_next_;
  std::vector<uint8_t> reset_;  // T: state zeroed before step t
  Gemm gemm_gates_, gemm_dwx_, gemm_dwh_, gemm_dx_;
};

}  // namespace asyncrl::nn
