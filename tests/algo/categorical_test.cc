#include "asyncrl/algo/categorical.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "asyncrl/util/rng.h"

namespace asyncrl::algo {
namespace {

// Shifted by the maximum: huge logits neither overflow nor lose the distribution.
TEST(SoftmaxWeights, ShiftedByTheMaximumStaysFiniteForHugeLogits) {
  const float z[3] = {1000.0f, 999.0f, -1000.0f};
  float wf[3];
  double wd[3];
  const float tf = SoftmaxWeights(z, 3, wf);
  const double td = SoftmaxWeights(z, 3, wd);
  EXPECT_EQ(wf[0], 1.0f);
  EXPECT_FLOAT_EQ(wf[1], std::exp(-1.0f));
  EXPECT_EQ(wf[2], 0.0f);
  EXPECT_FLOAT_EQ(tf, 1.0f + std::exp(-1.0f));
  EXPECT_DOUBLE_EQ(wd[1], std::exp(-1.0));
  EXPECT_DOUBLE_EQ(td, 1.0 + std::exp(-1.0) + std::exp(-2000.0));
}

// The draw walks the cumulative weights: u below w_0 is action 0, in [w_0, w_0 + w_1)
// action 1, and anything past is the last action.
TEST(SampleCategorical, InverseCdfOverTheWeights) {
  const double w[3] = {0.5, 1.5, 2.0};
  EXPECT_EQ(SampleCategorical(w, 3, 0.0), 0);
  EXPECT_EQ(SampleCategorical(w, 3, 0.49), 0);
  EXPECT_EQ(SampleCategorical(w, 3, 0.5), 1);
  EXPECT_EQ(SampleCategorical(w, 3, 1.99), 1);
  EXPECT_EQ(SampleCategorical(w, 3, 2.0), 2);
  EXPECT_EQ(SampleCategorical(w, 3, 100.0), 2);
  const float one[1] = {1.0f};
  EXPECT_EQ(SampleCategorical(one, 1, 0.7f), 0);
}

// Drawn with a uniform times the weights' sum, the frequencies are the softmax.
TEST(SampleCategorical, FrequenciesFollowTheSoftmax) {
  const uint64_t seed = 31;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  const float z[4] = {0.3f, -1.0f, 1.2f, 0.0f};
  float w[4];
  const float total = SoftmaxWeights(z, 4, w);
  Rng rng(seed);
  const int n = 200000;
  std::vector<int> counts(4, 0);
  for (int k = 0; k < n; ++k) ++counts[SampleCategorical(w, 4, static_cast<float>(rng.Uniform()) * total)];
  for (int i = 0; i < 4; ++i) {
    const double p = w[i] / total;
    EXPECT_NEAR(counts[i] / static_cast<double>(n), p, 4.0 * std::sqrt(p * (1 - p) / n)) << "action " << i;
  }
}

}  // namespace
}  // namespace asyncrl::algo
