#include "asyncrl/nn/head.h"

#include <gtest/gtest.h>

#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

using testing::BindAndInit;
using testing::BoundLayer;
using testing::RandomNormal;
using testing::TestSeed;

TEST(Head, OutputRowsPerKind) {
  EXPECT_EQ(OutputRows(HeadKind::kPolicyValue, 4), 5);
  EXPECT_EQ(OutputRows(HeadKind::kQ, 4), 4);
  EXPECT_EQ(OutputRows(HeadKind::kDuelingQ, 4), 4);
  EXPECT_EQ(OutputRows(HeadKind::kPolicyQ, 4), 8);
  EXPECT_EQ(OutputRows(HeadKind::kGaussianValue, 4), 9);
  for (HeadKind k :
       {HeadKind::kPolicyValue, HeadKind::kQ, HeadKind::kDuelingQ, HeadKind::kPolicyQ, HeadKind::kGaussianValue}) {
    Head head(k, 6, 4);
    EXPECT_EQ(head.output_rows(), OutputRows(k, 4)) << HeadName(k);
  }
}

// q = v + (adv - mean adv): the mean of q over actions is v, and q - mean q = adv - mean adv.
TEST(Head, DuelingMeanSubtraction) {
  const uint64_t seed = TestSeed(301);
  Rng rng(seed);
  Head head(HeadKind::kDuelingQ, 5, 4, InitKind::kOrthogonal, 1.0f, 1.0f);
  BoundLayer buf = BindAndInit(head, seed);
  head.bias() = RandomNormal(5, 1, rng);
  const Matrix x = RandomNormal(5, 3, rng);
  const Matrix q = head.Forward(View(x));
  ASSERT_EQ(q.rows(), 4);
  const Matrix z = (head.weight() * x).colwise() + head.bias();  // [adv(4); v]
  for (Eigen::Index j = 0; j < 3; ++j) {
    const float mean_adv = z.col(j).head(4).mean();
    EXPECT_NEAR(q.col(j).mean(), z(4, j), 1e-5f);
    for (int a = 0; a < 4; ++a) EXPECT_NEAR(q(a, j), z(4, j) + z(a, j) - mean_adv, 1e-5f);
  }
  // adding a constant to every advantage changes nothing
  head.bias().head(4).array() += 3.0f;
  const Matrix q2 = head.Forward(View(x));
  EXPECT_LE((q2 - q).cwiseAbs().maxCoeff(), 1e-5f);
}

// log_std is a learned vector, the same in every column whatever the input.
TEST(Head, GaussianLogStdIsStateIndependent) {
  const uint64_t seed = TestSeed(302);
  Rng rng(seed);
  Head head(HeadKind::kGaussianValue, 5, 2, InitKind::kOrthogonal, 0.01f, 1.0f, -0.7f);
  BoundLayer buf = BindAndInit(head, seed);
  ASSERT_EQ(head.log_std().size(), 2);
  EXPECT_EQ(head.log_std()(0), -0.7f);
  EXPECT_EQ(head.log_std()(1), -0.7f);
  head.log_std() << 0.25f, -1.5f;
  const Matrix x = RandomNormal(5, 4, rng);
  const Matrix y = head.Forward(View(x));
  ASSERT_EQ(y.rows(), 5);
  const Matrix z = (head.weight() * x).colwise() + head.bias();  // [mean(2); value]
  for (Eigen::Index j = 0; j < 4; ++j) {
    EXPECT_NEAR(y(0, j), z(0, j), 1e-6f);
    EXPECT_NEAR(y(1, j), z(1, j), 1e-6f);
    EXPECT_EQ(y(2, j), 0.25f);
    EXPECT_EQ(y(3, j), -1.5f);
    EXPECT_NEAR(y(4, j), z(2, j), 1e-6f);
  }
  // params: W, b, then log_std last
  EXPECT_EQ(head.log_std().data(), buf.params.data() + buf.params.size() - 2);
}

// Orthogonal head init: policy rows get policy_gain, the value row value_gain.
TEST(Head, InitGainsPerBlock) {
  Head head(HeadKind::kPolicyValue, 16, 3, InitKind::kOrthogonal, 0.01f, 1.0f);
  BoundLayer buf = BindAndInit(head, TestSeed(303));
  const Matrix policy = head.weight().topRows(3);
  const Matrix gram = policy * policy.transpose();
  EXPECT_LE((gram - 1e-4f * Matrix::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-8f);
  EXPECT_NEAR(head.weight().row(3).norm(), 1.0f, 1e-5f);
  EXPECT_EQ(head.bias().cwiseAbs().maxCoeff(), 0.0f);
}

// ACER's head: the logits get policy_gain (a near-uniform first policy), the Q rows
// value_gain (they estimate returns, like the value row).
TEST(Head, PolicyQInitGains) {
  Head head(HeadKind::kPolicyQ, 16, 3, InitKind::kOrthogonal, 0.01f, 1.0f);
  BoundLayer buf = BindAndInit(head, TestSeed(304));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(head.weight().row(i).norm(), 0.01f, 1e-6f) << "logit row " << i;
    EXPECT_NEAR(head.weight().row(3 + i).norm(), 1.0f, 1e-5f) << "q row " << i;
  }
}

TEST(Head, Describe) {
  EXPECT_EQ(Head(HeadKind::kPolicyValue, 8, 2).Describe(), "policy_value(2)");
  EXPECT_EQ(Head(HeadKind::kDuelingQ, 8, 3).Describe(), "dueling_q(3)");
  EXPECT_EQ(Head(HeadKind::kGaussianValue, 8, 1).num_params(), 2u * 8 + 2 + 1);
}

}  // namespace
}  // namespace asyncrl::nn
