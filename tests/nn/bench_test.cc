#include "asyncrl/nn/bench.h"

#include <gtest/gtest.h>

namespace asyncrl::nn {
namespace {

TEST(NnBench, CasesAreTheSpecifiedOnes) {
  std::vector<std::string> got;
  for (const NnBenchCase& c : NnBenchCases()) {
    Model m(c.spec, c.obs_shape, c.num_actions);
    got.push_back(c.name + " " + std::to_string(c.batch) + " " + m.Signature());
  }
  ASSERT_EQ(got.size(), 7u);
  EXPECT_EQ(got[0].rfind("nature_cnn 5 nature_cnn[conv 4x84x84->32x20x20", 0), 0u) << got[0];
  EXPECT_EQ(got[1].rfind("nature_cnn 20 ", 0), 0u);
  EXPECT_EQ(got[2].rfind("nature_cnn 32 ", 0), 0u);
  EXPECT_NE(got[2].find("policy_value(6)"), std::string::npos) << got[2];
  EXPECT_EQ(got[3].rfind("a3c_cnn 5 a3c_cnn[conv 4x84x84->16x20x20", 0), 0u) << got[3];
  EXPECT_EQ(got[4].rfind("a3c_cnn 20 ", 0), 0u);
  EXPECT_EQ(got[5],
            "mlp 1 mlp[linear 4->128, relu, linear 128->128, relu] policy_value(2) "
            "params=17539");
  EXPECT_EQ(got[6].rfind("mlp 5 ", 0), 0u);
}

TEST(NnBench, RatioLineFormat) {
  EXPECT_EQ(RatioLine(91.04, 145.5), "nature_cnn fwd+bwd batch 32: 91.0 GFLOP/s = 0.63 of SGEMM");
}

TEST(NnBench, TimesACase) {
  const NnCaseTimings t = TimeNnCase(NnBenchCases().back(), 0.01);
  EXPECT_GT(t.forward.seconds_per_iter, 0.0);
  EXPECT_GT(t.forward_backward.seconds_per_iter, t.forward.seconds_per_iter * 0.5);
  EXPECT_GT(t.forward_backward.flops_per_iter, 2.5 * t.forward.flops_per_iter);
}

}  // namespace
}  // namespace asyncrl::nn
