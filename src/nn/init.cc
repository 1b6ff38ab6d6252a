#include "asyncrl/nn/init.h"

#include <Eigen/QR>
#include <cmath>

#include "asyncrl/util/error.h"

namespace asyncrl::nn {

void InitOrthogonal(Eigen::Ref<Matrix> w, float gain, Rng& rng) {
  const Eigen::Index rows = w.rows(), cols = w.cols();
  if (rows == 0 || cols == 0) return;
  // QR of a tall Gaussian matrix (double for accuracy): its thin Q has orthonormal columns.
  const Eigen::Index m = std::max(rows, cols), n = std::min(rows, cols);
  Eigen::MatrixXd a(m, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < m; ++i) a(i, j) = rng.Normal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
  const auto& r = qr.matrixQR();
  for (Eigen::Index j = 0; j < n; ++j)
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  if (rows >= cols) {
    w = (gain * q).cast<float>();
  } else {
    w = (gain * q.transpose()).cast<float>();
  }
}

void InitXavierUniform(Eigen::Ref<Matrix> w, float gain, int fan_in, int fan_out, Rng& rng) {
  ASYNCRL_CHECK(fan_in + fan_out > 0);
  const double a = gain * std::sqrt(6.0 / (fan_in + fan_out));
  for (Eigen::Index j = 0; j < w.cols(); ++j)
    for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = static_cast<float>(rng.Uniform(-a, a));
}

void InitHeNormal(Eigen::Ref<Matrix> w, float gain, int fan_in, Rng& rng) {
  ASYNCRL_CHECK(fan_in > 0);
  const double std = gain / std::sqrt(static_cast<double>(fan_in));
  for (Eigen::Index j = 0; j < w.cols(); ++j)
    for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = static_cast<float>(std * rng.Normal());
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): a writable Ref goes by value (Eigen's idiom)
void InitWeight(InitKind kind, Eigen::Ref<Matrix> w, float gain, int fan_in, int fan_out, Rng& rng) {
  switch (kind) {
    case InitKind::kOrthogonal:
      InitOrthogonal(w, gain, rng);
      return;
    case InitKind::kXavier:
      InitXavierUniform(w, gain, fan_in, fan_out, rng);
      return;
    case InitKind::kHe:
      InitHeNormal(w, gain, fan_in, rng);
      return;
  }
  throw InternalError("InitWeight: unknown InitKind");
}

const char* InitName(InitKind kind) {
  switch (kind) {
    case InitKind::kOrthogonal:
      return "orthogonal";
    case InitKind::kXavier:
      return "xavier";
    case InitKind::kHe:
      return "he";
  }
  return "?";
}

}  // namespace asyncrl::nn
