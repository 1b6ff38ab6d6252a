// Softmax weights and the categorical draw of a discrete policy, shared by the workers that
// sample from pi (A3C, ACER) and by evaluation. Templates on the precision the caller keeps
// its weights in, so that each caller's arithmetic (and so a seeded run's actions) stays
// what it is: A3C and ACER work in float, evaluation in double.
#pragma once

#include <cmath>

namespace asyncrl::algo {

// w_i = exp(z_i - max_j z_j) for the n logits z (n >= 1), the shift taken in float as the
// logits are and the exponential in Real; returns sum_i w_i. The largest weight is 1, so
// the sum is finite and at least 1 for finite logits, however large.
template <typename Real>
Real SoftmaxWeights(const float* z, int n, Real* w) {
  float m = z[0];
  for (int i = 1; i < n; ++i) m = m < z[i] ? z[i] : m;
  Real total = 0;
  for (int i = 0; i < n; ++i) {
    w[i] = std::exp(static_cast<Real>(z[i] - m));
    total += w[i];
  }
  return total;
}

// The inverse-CDF draw from weights w (n >= 1): the first i with u < w_0 + ... + w_i,
// found by stepping u down by each weight in turn; n - 1 when u is past all but the last.
// u is one uniform draw in [0, 1) times the weights' sum (times 1 for probabilities).
template <typename Real>
int SampleCategorical(const Real* w, int n, Real u) {
  for (int i = 0; i < n - 1; ++i) {
    if (u < w[i]) return i;
    u -= w[i];
  }
  return n - 1;
}

}  // namespace asyncrl::algo
