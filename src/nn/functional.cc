#include "asyncrl/nn/functional.h"

#include <cmath>

namespace asyncrl::nn {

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
