#include "asyncrl/nn/functional.h"

#include <gtest/gtest.h>

#include <cmath>

#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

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
