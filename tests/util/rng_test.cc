#include "asyncrl/util/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace asyncrl {
namespace {

TEST(Rng, SameSeedSameStreamAndStateRoundTrip) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
  EXPECT_NE(a.NextU64(), c.NextU64());
  const auto saved = a.state();
  const uint64_t next = a.NextU64();
  a.set_state(saved);
  EXPECT_EQ(a.NextU64(), next);
}

TEST(Rng, UniformAndNormalMoments) {
  const uint64_t seed = 1234;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  Rng rng(seed);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = rng.Normal();
    sn += z;
    sn2 += z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.02);
  for (int i = 0; i < 1000; ++i) ASSERT_LT(rng.Below(3), 3u);
}

TEST(Rng, DerivedSeedsDiffer) {
  EXPECT_NE(DeriveSeed(0, 0), DeriveSeed(0, 1));
  EXPECT_NE(DeriveSeed(0, 0), DeriveSeed(1, 0));
  EXPECT_EQ(DeriveSeed(5, 3), DeriveSeed(5, 3));
}

}  // namespace
}  // namespace asyncrl
