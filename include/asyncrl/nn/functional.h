// Numerically stable softmax, log-softmax and entropy (log-sum-exp) over the columns of
// a logits matrix (A x B), and the Huber and MSE losses, each with its gradient.
#pragma once

#include "asyncrl/nn/model.h"

namespace asyncrl::nn {

// out(:, j) = log softmax(logits(:, j)); never produces -inf for finite logits.
void LogSoftmax(const Eigen::Ref<const Matrix>& logits, Matrix& out);
// out(:, j) = softmax(logits(:, j)).
void Softmax(const Eigen::Ref<const Matrix>& logits, Matrix& out);
// The backward of LogSoftmax: given d loss / d log p (A x B), writes d loss / d logits
// = g - softmax(logits) * sum_i g_i per column into grad_logits (A x B).
void LogSoftmaxBackward(const Eigen::Ref<const Matrix>& logits, const Eigen::Ref<const Matrix>& grad_log_probs,
                        Matrix& grad_logits);
// Entropy of each column's softmax distribution: H_j = -sum_i p_ij log p_ij (1 x B).
Eigen::RowVectorXf Entropy(const Eigen::Ref<const Matrix>& logits);
// d H_j / d logits(:, j) = -p (log p + H_j), written into grad (A x B).
void EntropyGrad(const Eigen::Ref<const Matrix>& logits, Matrix& grad);

// Huber loss summed over all elements of x (x = prediction - target), with
// quadratic zone |x| <= delta: 0.5 x^2, else delta (|x| - 0.5 delta).
// When grad is non-null it receives d loss / d x (same shape as x).
float Huber(const Eigen::Ref<const Matrix>& x, float delta, Matrix* grad);
// 0.5 * sum x^2; grad = x.
float Mse(const Eigen::Ref<const Matrix>& x, Matrix* grad);

}  // namespace asyncrl::nn
