#include "asyncrl/nn/layers.h"

#include "asyncrl/nn/init.h"
#include "asyncrl/util/error.h"

namespace asyncrl::nn {

// ---- Linear ----

Linear::Linear(int in, int out, InitKind init, float gain) : in_(in), out_(out), init_(init), gain_(gain) {
  ASYNCRL_CHECK(in > 0 && out > 0, "Linear ", in, "->", out);
}

std::string Linear::Describe() const { return Format("linear ", in_, "->", out_); }

void Linear::Bind(float* params, float* grads) {
  Rebind(w_, params, out_, in_);
  Rebind(b_, params + static_cast<size_t>(out_) * in_, out_);
  Rebind(dw_, grads, out_, in_);
  Rebind(db_, grads + static_cast<size_t>(out_) * in_, out_);
}

void Linear::Init(uint64_t seed) {
  Rng rng(seed);
  InitWeight(init_, w_, gain_, in_, out_, rng);
  b_.setZero();
}

ConstView Linear::Forward(ConstView in) {
  ASYNCRL_DCHECK(in.rows() == in_);
  Rebind(x_, in);
  y_.resize(out_, in.cols());
  y_.colwise() = b_;
  gemm_y_.AddProduct(w_, false, in, false, y_);
  return View(y_);
}

ConstView Linear::Backward(ConstView grad_out, bool want_input_grad) {
  ASYNCRL_DCHECK(grad_out.rows() == out_ && grad_out.cols() == x_.cols());
  gemm_dw_.AddProduct(grad_out, false, x_, true, dw_);
  db_.noalias() += grad_out.rowwise().sum();
  if (!want_input_grad) return Empty();
  dx_.setZero(in_, grad_out.cols());
  gemm_dx_.AddProduct(w_, true, grad_out, false, dx_);
  return View(dx_);
}

double Linear::ForwardFlops(int batch) const { return (2.0 * in_ * out_ + out_) * batch; }

double Linear::BackwardFlops(int batch, bool input_grad) const {
  return (2.0 * in_ * out_ + out_ + (input_grad ? 2.0 * in_ * out_ : 0.0)) * batch;
}

// ---- ReLU, Tanh, Flatten ----

ConstView ReLU::Forward(ConstView in) {
  y_.resize(in.rows(), in.cols());
  y_ = in.cwiseMax(0.0f);
  return View(y_);
}

ConstView ReLU::Backward(ConstView grad_out, bool want_input_grad) {
  if (!want_input_grad) return Empty();
  dx_.resize(grad_out.rows(), grad_out.cols());
  dx_.array() = (y_.array() > 0.0f).select(grad_out.array(), 0.0f);
  return View(dx_);
}

ConstView Tanh::Forward(ConstView in) {
  y_.resize(in.rows(), in.cols());
  y_.array() = in.array().tanh();
  return View(y_);
}

ConstView Tanh::Backward(ConstView grad_out, bool want_input_grad) {
  if (!want_input_grad) return Empty();
  dx_.resize(grad_out.rows(), grad_out.cols());
  dx_.array() = grad_out.array() * (1.0f - y_.array().square());
  return View(dx_);
}

std::string Flatten::Describe() const { return Format("flatten ", from_, "->", size_); }

}  // namespace asyncrl::nn
