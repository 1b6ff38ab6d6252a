#include "asyncrl/nn/functional.h"

#include <cmath>

namespace asyncrl::nn {

// Every column is shifted by its maximum before exp, so exp never overflows and the
// largest term is exp(0) = 1: log sum exp is finite and so is every log probability.

void LogSoftmax(const Eigen::Ref<const Matrix>& logits, Matrix& out) {
  out.resize(logits.rows(), logits.cols());
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    const auto x = logits.col(j);
    const float m = x.maxCoeff();
    const float lse = std::log((x.array() - m).exp().sum());
    out.col(j).array() = x.array() - m - lse;
  }
}

void Softmax(const Eigen::Ref<const Matrix>& logits, Matrix& out) {
  out.resize(logits.rows(), logits.cols());
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    const auto x = logits.col(j);
    const float m = x.maxCoeff();
    out.col(j).array() = (x.array() - m).exp();
    out.col(j) /= out.col(j).sum();
  }
}

void LogSoftmaxBackward(const Eigen::Ref<const Matrix>& logits, const Eigen::Ref<const Matrix>& grad_log_probs,
                        Matrix& grad_logits) {
  Softmax(logits, grad_logits);
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    const float total = grad_log_probs.col(j).sum();
    grad_logits.col(j) = grad_log_probs.col(j) - total * grad_logits.col(j);
  }
}

Eigen::RowVectorXf Entropy(const Eigen::Ref<const Matrix>& logits) {
  Eigen::RowVectorXf h(logits.cols());
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    // H = lse - sum_i p_i z_i with z = x - max (p_i log p_i = p_i (z_i - lse))
    const auto z = logits.col(j).array() - logits.col(j).maxCoeff();
    const float s = z.exp().sum();
    h(j) = std::log(s) - (z.exp() * z).sum() / s;
  }
  return h;
}

void EntropyGrad(const Eigen::Ref<const Matrix>& logits, Matrix& grad) {
  grad.resize(logits.rows(), logits.cols());
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    const auto x = logits.col(j).array();
    const float m = x.maxCoeff();
    const float lse = std::log((x - m).exp().sum());
    auto logp = grad.col(j).array();
    logp = x - m - lse;  // log p, then overwritten by the gradient
    const float h = -(logp.exp() * logp).sum();
    logp = -logp.exp() * (logp + h);
  }
}

float Huber(const Eigen::Ref<const Matrix>& x, float delta, Matrix* grad) {
  double loss = 0.0;
  if (grad != nullptr) grad->resize(x.rows(), x.cols());
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      const float v = x(i, j);
      const float a = std::abs(v);
      if (a <= delta) {
        loss += 0.5 * v * v;
        if (grad != nullptr) (*grad)(i, j) = v;
      } else {
        loss += delta * (a - 0.5 * delta);
        if (grad != nullptr) (*grad)(i, j) = v > 0 ? delta : -delta;
      }
    }
  }
  return static_cast<float>(loss);
}

float Mse(const Eigen::Ref<const Matrix>& x, Matrix* grad) {
  if (grad != nullptr) *grad = x;
  return static_cast<float>(0.5 * x.cast<double>().squaredNorm());
}

}  // namespace asyncrl::nn
