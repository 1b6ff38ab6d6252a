#include "asyncrl/nn/functional.h"

#include <gtest/gtest.h>

#include <cmath>

#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

TEST(Functional, SoftmaxStableWithHugeLogits) {
  Matrix logits(3, 3);
  logits << 1e4f, 1e4f, -1e4f,  //
      0.0f, 1e4f, -1e4f,        //
      -1e4f, -1e4f, -1e4f;
  Matrix p;
  Softmax(logits, p);
  ASSERT_TRUE(p.allFinite());
  EXPECT_FLOAT_EQ(p(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(p(1, 0), 0.0f);
  EXPECT_FLOAT_EQ(p(0, 1), 0.5f);
  EXPECT_FLOAT_EQ(p(1, 1), 0.5f);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(p(j, 2), 1.0f / 3.0f, 1e-6f);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.col(j).sum(), 1.0f, 1e-6f);
}

TEST(Functional, LogSoftmaxNeverMinusInf) {
  Matrix logits(2, 1);
  logits << 1e4f, -1e4f;
  Matrix lp;
  LogSoftmax(logits, lp);
  ASSERT_TRUE(lp.allFinite());
  EXPECT_FLOAT_EQ(lp(0), 0.0f);
  EXPECT_FLOAT_EQ(lp(1), -2e4f);
}

TEST(Functional, LogSoftmaxMatchesSoftmax) {
  Rng rng(testing::TestSeed(601));
  const Matrix logits = testing::RandomNormal(6, 4, rng, 3.0f);
  Matrix lp, p;
  LogSoftmax(logits, lp);
  Softmax(logits, p);
  EXPECT_LE((lp.array().exp().matrix() - p).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(Functional, EntropyValues) {
  Matrix logits(4, 3);
  logits << 0, 1e4f, 1e4f,  //
      0, 1e4f, 0,           //
      0, -1e4f, 0,          //
      0, -1e4f, 0;
  const Eigen::RowVectorXf h = Entropy(logits);
  ASSERT_TRUE(h.allFinite());
  EXPECT_NEAR(h(0), std::log(4.0f), 1e-6f);  // uniform
  EXPECT_NEAR(h(1), std::log(2.0f), 1e-6f);  // two huge ties
  EXPECT_NEAR(h(2), 0.0f, 1e-6f);            // one-hot
  Matrix g;
  EntropyGrad(logits, g);
  ASSERT_TRUE(g.allFinite());
  EXPECT_LE(g.col(0).cwiseAbs().maxCoeff(), 1e-6f);  // maximum of H
}

TEST(Functional, HuberBothZones) {
  Matrix x(4, 1);
  x << 0.5f, -3.0f, 1.0f, 2.0f;
  Matrix g;
  const float delta = 1.0f;
  EXPECT_FLOAT_EQ(Huber(x, delta, &g), 0.125f + 2.5f + 0.5f + 1.5f);
  EXPECT_FLOAT_EQ(g(0), 0.5f);
  EXPECT_FLOAT_EQ(g(1), -1.0f);
  EXPECT_FLOAT_EQ(g(2), 1.0f);
  EXPECT_FLOAT_EQ(g(3), 1.0f);
  // delta scales the linear zone
  EXPECT_FLOAT_EQ(Huber(x, 2.0f, nullptr), 0.125f + 2.0f * (3.0f - 1.0f) + 0.5f + 2.0f);
}

TEST(Functional, MseValue) {
  Matrix x(2, 2);
  x << 1, -2, 3, 0.5f;
  Matrix g;
  EXPECT_FLOAT_EQ(Mse(x, &g), 0.5f * (1 + 4 + 9 + 0.25f));
  EXPECT_EQ(g, x);
}

}  // namespace
}  // namespace asyncrl::nn
