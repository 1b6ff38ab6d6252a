#include "asyncrl/nn/init.h"

#include <gtest/gtest.h>

#include <cstring>

#include "asyncrl/nn/head.h"
#include "asyncrl/nn/layers.h"
#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

using testing::TestSeed;

ModelSpec CnnLstmSpec(InitKind init) {
  ModelSpec spec;
  spec.torso = "a3c_cnn";
  spec.lstm = 8;
  spec.init = init;
  return spec;
}

TEST(Init, DeterministicPerSeed) {
  const uint64_t seed = TestSeed(401);
  for (InitKind kind : {InitKind::kOrthogonal, InitKind::kXavier, InitKind::kHe}) {
    Model a(CnnLstmSpec(kind), Shape{{2, 24, 24}}, 3);
    Model b(CnnLstmSpec(kind), Shape{{2, 24, 24}}, 3);
    a.Init(seed);
    b.Init(seed);
    EXPECT_EQ(std::memcmp(a.params(), b.params(), a.num_params() * sizeof(float)), 0) << InitName(kind);
    // re-initialising overwrites everything the same way
    a.Init(seed + 1);
    a.Init(seed);
    EXPECT_EQ(std::memcmp(a.params(), b.params(), a.num_params() * sizeof(float)), 0) << InitName(kind);
  }
}

TEST(Init, DifferentSeedsDiffer) {
  const uint64_t seed = TestSeed(402);
  for (InitKind kind : {InitKind::kOrthogonal, InitKind::kXavier, InitKind::kHe}) {
    Model a(CnnLstmSpec(kind), Shape{{2, 24, 24}}, 3);
    Model b(CnnLstmSpec(kind), Shape{{2, 24, 24}}, 3);
    a.Init(seed);
    b.Init(seed + 1);
    size_t same = 0;
    for (size_t i = 0; i < a.num_params(); ++i) same += a.params()[i] == b.params()[i];
    // only the zero biases (and the forget-gate ones) agree
    EXPECT_LT(same, a.num_params() / 50) << InitName(kind);
  }
}

// Two layers of the same shape get different weights (derived per-layer seeds).
TEST(Init, LayersGetTheirOwnStreams) {
  ModelSpec spec;
  spec.hidden = {16, 16, 16};
  Model m(spec, Shape{{16}}, 2);
  m.Init(TestSeed(403));
  const size_t layer = size_t{16} * 16 + 16;
  const float* w1 = m.params() + layer;
  const float* w2 = m.params() + 2 * layer;
  EXPECT_NE(std::memcmp(w1, w2, sizeof(float) * 16 * 16), 0);  // NOLINT(bugprone-suspicious-memory-comparison)
}

TEST(Init, OrthogonalWithGain) {
  Rng rng(TestSeed(404));
  Matrix wide(6, 10), tall(10, 6);
  InitOrthogonal(wide, 2.0f, rng);
  InitOrthogonal(tall, 0.5f, rng);
  EXPECT_LE((wide * wide.transpose() - 4.0f * Matrix::Identity(6, 6)).cwiseAbs().maxCoeff(), 1e-5f);
  EXPECT_LE((tall.transpose() * tall - 0.25f * Matrix::Identity(6, 6)).cwiseAbs().maxCoeff(), 1e-6f);
  Matrix square(7, 7);
  InitOrthogonal(square, 1.0f, rng);
  EXPECT_LE((square * square.transpose() - Matrix::Identity(7, 7)).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(Init, XavierUniformBound) {
  Rng rng(TestSeed(405));
  Matrix w(64, 32);
  InitXavierUniform(w, 1.5f, 32, 64, rng);
  const float a = 1.5f * std::sqrt(6.0f / 96.0f);
  EXPECT_LE(w.cwiseAbs().maxCoeff(), a);
  EXPECT_GT(w.cwiseAbs().maxCoeff(), 0.95f * a);
  // variance of U(-a, a) is a^2 / 3; its estimate's standard error is about 0.9 var / sqrt(N)
  const double n = static_cast<double>(w.size());
  const double var = w.squaredNorm() / n;
  EXPECT_NEAR(var, a * a / 3.0, 5.0 * 0.9 * (a * a / 3.0) / std::sqrt(n));
}

TEST(Init, HeNormalStd) {
  Rng rng(TestSeed(406));
  Matrix w(128, 200);
  InitHeNormal(w, std::sqrt(2.0f), 200, rng);
  const double std = std::sqrt(w.squaredNorm() / static_cast<double>(w.size()));
  // within 5 standard errors: std / sqrt(2N) for the sample std, std / sqrt(N) for the mean
  const double n = static_cast<double>(w.size()), expected = std::sqrt(2.0 / 200.0);
  EXPECT_NEAR(std, expected, 5.0 * expected / std::sqrt(2.0 * n));
  EXPECT_NEAR(w.mean(), 0.0, 5.0 * expected / std::sqrt(n));
}

// Biases start at zero, except the LSTM forget gate at 1.
TEST(Init, BiasesZeroForgetGateOne) {
  LSTMCell lstm(3, 4);
  testing::BoundLayer lb = testing::BindAndInit(lstm, TestSeed(407));
  const float* b = lb.params.data() + size_t{16} * 3 + size_t{16} * 4;
  for (int i = 0; i < 16; ++i) EXPECT_EQ(b[i], (i >= 4 && i < 8) ? 1.0f : 0.0f) << i;

  Linear lin(5, 3);
  testing::BoundLayer linb = testing::BindAndInit(lin, 7);
  EXPECT_EQ(lin.bias().cwiseAbs().maxCoeff(), 0.0f);
  Conv2dShape s;
  s.in_c = 2;
  s.in_h = s.in_w = 5;
  s.out_c = 3;
  s.kernel_h = s.kernel_w = 3;
  Conv2d conv(s, ImageLayout::kCHW);
  testing::BoundLayer cb = testing::BindAndInit(conv, 7);
  EXPECT_EQ(conv.bias().cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_GT(conv.weight().cwiseAbs().maxCoeff(), 0.0f);
}

}  // namespace
}  // namespace asyncrl::nn
