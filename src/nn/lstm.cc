#include "asyncrl/nn/init.h"
#include "asyncrl/nn/layers.h"
#include "asyncrl/util/error.h"

namespace asyncrl::nn {

LSTMCell::LSTMCell(int in, int hidden, InitKind init) : in_(in), hidden_(hidden), init_(init) {
  ASYNCRL_CHECK(in > 0 && hidden > 0, "LSTMCell ", in, "->", hidden);
}

std::string LSTMCell::Describe() const { return Format("lstm ", in_, "->", hidden_); }

size_t LSTMCell::num_params() const {
  const size_t g = 4 * static_cast<size_t>(hidden_);
  return g * in_ + g * hidden_ + g;
}

void LSTMCell::Bind(float* params, float* grads) {
  const Eigen::Index g = 4 * static_cast<Eigen::Index>(hidden_);
  const size_t nx = static_cast<size_t>(g) * in_, nh = static_cast<size_t>(g) * hidden_;
  Rebind(wx_, params, g, in_);
  Rebind(wh_, params + nx, g, hidden_);
  Rebind(b_, params + nx + nh, g);
  Rebind(dwx_, grads, g, in_);
  Rebind(dwh_, grads + nx, g, hidden_);
  Rebind(db_, grads + nx + nh, g);
}

void LSTMCell::Init(uint64_t seed) {
  Rng rng(seed);
  // each gate's block on its own, so that every gate starts well conditioned
  const Eigen::Index h = hidden_;
  for (int gate = 0; gate < 4; ++gate) {
    InitWeight(init_, wx_.middleRows(gate * h, h), 1.0f, in_, hidden_, rng);
    InitWeight(init_, wh_.middleRows(gate * h, h), 1.0f, hidden_, hidden_, rng);
  }
  b_.setZero();
  b_.segment(h, h).setOnes();  // forget gate
}

ConstView LSTMCell::Forward(const ConstView& in, RecurrentState* state, const uint8_t* episode_start) {
  ASYNCRL_DCHECK(in.rows() == in_);
  const Eigen::Index h = hidden_;
  const Eigen::Index steps = in.cols();
  Rebind(x_, in);
  gates_.resize(4 * h, steps);
  h_prev_.resize(h, steps);
  c_prev_.resize(h, steps);
  tanh_c_.resize(h, steps);
  h_.resize(h, steps);
  reset_.assign(static_cast<size_t>(steps), 0);

  // the input part of every step at once: one GEMM
  gates_.colwise() = b_;
  gemm_gates_.AddProduct(wx_, false, in, false, gates_);

  if (state != nullptr && state->h.size() == h) {
    ASYNCRL_CHECK_EQ(state->c.size(), h);
    h_cur_ = state->h;
    c_cur_ = state->c;
  } else {
    h_cur_.setZero(h);
    c_cur_.setZero(h);
  }
  for (Eigen::Index t = 0; t < steps; ++t) {
    if (episode_start != nullptr && episode_start[t] != 0) {
      h_cur_.setZero();
      c_cur_.setZero();
      reset_[t] = 1;
    }
    h_prev_.col(t) = h_cur_;
    c_prev_.col(t) = c_cur_;
    auto z = gates_.col(t);
    z.noalias() += wh_ * h_cur_;
    z.head(2 * h).array() = z.head(2 * h).array().logistic();
    z.segment(2 * h, h).array() = z.segment(2 * h, h).array().tanh();
    z.tail(h).array() = z.tail(h).array().logistic();
    c_cur_.array() = z.segment(h, h).array() * c_cur_.array() + z.head(h).array() * z.segment(2 * h, h).array();
    tanh_c_.col(t).array() = c_cur_.array().tanh();
    h_cur_.array() = z.tail(h).array() * tanh_c_.col(t).array();
    h_.col(t) = h_cur_;
  }
  if (state != nullptr) {
    state->h = h_cur_;
    state->c = c_cur_;
  }
  return View(h_);
}

ConstView LSTMCell::Backward(ConstView grad_out, bool want_input_grad) {
  const Eigen::Index h = hidden_;
  const Eigen::Index steps = grad_out.cols();
  ASYNCRL_DCHECK(grad_out.rows() == h && steps == h_.cols());
  dgates_.resize(4 * h, steps);
  dh_next_.setZero(h);
  dc_next_.setZero(h);
  for (Eigen::Index t = steps - 1; t >= 0; --t) {
    const auto z = gates_.col(t);
    const auto i = z.head(h).array();
    const auto f = z.segment(h, h).array();
    const auto g = z.segment(2 * h, h).array();
    const auto o = z.tail(h).array();
    const auto tc = tanh_c_.col(t).array();
    auto dz = dgates_.col(t);
    // dh = dL/dh_t (output and the step after); dc = dL/dc_t
    dh_next_.array() += grad_out.col(t).array();
    dc_next_.array() += dh_next_.array() * o * (1.0f - tc.square());
    dz.head(h).array() = dc_next_.array() * g * i * (1.0f - i);
    dz.segment(h, h).array() = dc_next_.array() * c_prev_.col(t).array() * f * (1.0f - f);
    dz.segment(2 * h, h).array() = dc_next_.array() * i * (1.0f - g.square());
    dz.tail(h).array() = dh_next_.array() * tc * o * (1.0f - o);
    if (reset_[t] != 0 || t == 0) {
      // the state entering step t was zero (or outside the sequence): no gradient flows back
      dh_next_.setZero();
      dc_next_.setZero();
    } else {
      dh_next_.noalias() = wh_.transpose() * dz;
      dc_next_.array() *= f;
    }
  }
  gemm_dwx_.AddProduct(dgates_, false, x_, true, dwx_);
  gemm_dwh_.AddProduct(dgates_, false, h_prev_, true, dwh_);
  db_.noalias() += dgates_.rowwise().sum();
  if (!want_input_grad) return Empty();
  dx_.setZero(in_, steps);
  gemm_dx_.AddProduct(wx_, true, dgates_, false, dx_);
  return View(dx_);
}

double LSTMCell::ForwardFlops(int batch) const {
  const double g = 4.0 * hidden_;
  // GEMMs, bias, then ~12 element-wise ops per cell and step (activations, c, tanh c, h)
  return (2.0 * g * in_ + g + 2.0 * g * hidden_ + 12.0 * hidden_) * batch;
}

double LSTMCell::BackwardFlops(int batch, bool input_grad) const {
  const double g = 4.0 * hidden_;
  // ~20 element-wise ops per cell and step, Wh^steps dz per step, dWx, dWh, db, dx
  return (20.0 * hidden_ + 2.0 * g * hidden_ + 2.0 * g * in_ + 2.0 * g * hidden_ + g +
          (input_grad ? 2.0 * g * in_ : 0.0)) *
         batch;
}

}  // namespace asyncrl::nn
