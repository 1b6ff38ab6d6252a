// The Huber and MSE losses, each with its gradient. (The policies' softmax lives with the
// algorithms that use it: algo/categorical.h, and inline in the A3C and ACER losses.)
#pragma once

#include "asyncrl/nn/model.h"

namespace asyncrl::nn {

// Huber loss summed over all elements of x (x = prediction - target), with
// quadratic zone |x| <= delta: 0.5 x^2, else delta (|x| - 0.5 delta).
// When grad is non-null it receives d loss / d x (same shape as x).
float Huber(const Eigen::Ref<const Matrix>& x, float delta, Matrix* grad);
// 0.5 * sum x^2; grad = x.
float Mse(const Eigen::Ref<const Matrix>& x, Matrix* grad);

}  // namespace asyncrl::nn
