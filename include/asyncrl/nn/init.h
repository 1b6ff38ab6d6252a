// Weight initialisers. Each fills a (rows x cols) weight block from an Rng, so a layer
// seeded with DeriveSeed(model seed, layer index) is deterministic bit for bit.
//   orthogonal  (Saxe et al. 2014): gain * Q, Q from the QR decomposition of a Gaussian
//               matrix, signs fixed by diag(R) so that Q is uniformly distributed;
//               rows <= cols gives orthonormal rows, else orthonormal columns
//   xavier      (Glorot & Bengio 2010): U(-a, a), a = gain * sqrt(6 / (fan_in + fan_out))
//   he          (He et al. 2015): N(0, (gain / sqrt(fan_in))^2); gain sqrt(2) is the
//               classic ReLU setting
// Biases are zero in every layer (they are not touched here).
#pragma once

#include "asyncrl/nn/eigen.h"  // Eigen, minus GCC 12 false warnings (see there)
#include "asyncrl/nn/model.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::nn {

void InitOrthogonal(Eigen::Ref<Matrix> w, float gain, Rng& rng);
void InitXavierUniform(Eigen::Ref<Matrix> w, float gain, int fan_in, int fan_out, Rng& rng);
void InitHeNormal(Eigen::Ref<Matrix> w, float gain, int fan_in, Rng& rng);
void InitWeight(InitKind kind, Eigen::Ref<Matrix> w, float gain, int fan_in, int fan_out, Rng& rng);

const char* InitName(InitKind kind);

}  // namespace asyncrl::nn
