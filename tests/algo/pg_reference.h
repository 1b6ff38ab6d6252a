// The Gaussian policy-gradient loss in double, written out from its formulas, for the
// finite-difference checks of GaussianA3CLossAndGrad and GaussianReinforceLossAndGrad:
//   sum_t -log pi(a_t|s_t) w_t - beta H(pi(.|s_t)) + cv (R_t - V(s_t))^2
// with the weights w_t held constant (A3C: the advantage R_t - V(s_t); REINFORCE: psi_t).
#pragma once

#include <cmath>
#include <vector>

#include "asyncrl/nn/model.h"

namespace asyncrl::algo::test_util {

inline double ReferenceGaussianLoss(const nn::Matrix& out, int A, const nn::Matrix& actions,
                                    const std::vector<double>& weights, const std::vector<float>& returns, double beta,
                                    double cv) {
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  double loss = 0.0;
  for (size_t t = 0; t < weights.size(); ++t) {
    double logp = 0.0, h = 0.0;
    for (int i = 0; i < A; ++i) {
      const double mu = out(i, t), ls = out(A + i, t), sigma = std::exp(ls);
      const double z = (actions(i, t) - mu) / sigma;
      logp += -0.5 * z * z - ls - half_log_2pi;
      h += ls + half_log_2pi + 0.5;
    }
    const double v = out(2 * A, t);
    loss += -logp * weights[t] - beta * h + cv * (returns[t] - v) * (returns[t] - v);
  }
  return loss;
}

}  // namespace asyncrl::algo::test_util
