#include "asyncrl/replay/sum_tree.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "asyncrl/util/rng.h"

namespace asyncrl::replay {
namespace {

TEST(SumTree, TotalsFollowSetsAndUpdates) {
  SumTree tree(5);  // not a power of two: 8 leaves inside
  EXPECT_EQ(tree.capacity(), 5u);
  EXPECT_EQ(tree.Total(), 0.0);
  tree.Set(0, 1.0);
  tree.Set(2, 3.0);
  tree.Set(4, 0.5);
  EXPECT_EQ(tree.Total(), 4.5);
  EXPECT_EQ(tree.Get(2), 3.0);
  tree.Set(2, 1.0);  // an update replaces, it does not add
  EXPECT_EQ(tree.Total(), 2.5);
  tree.Set(0, 0.0);
  EXPECT_EQ(tree.Total(), 1.5);
  tree.Clear();
  EXPECT_EQ(tree.Total(), 0.0);
  EXPECT_EQ(tree.Get(4), 0.0);
}

TEST(SumTree, FindWalksThePrefixSums) {
  // priorities 1, 0, 3, 2: [0, 1) -> 0, [1, 4) -> 2, [4, 6) -> 3; the empty leaf 1 never
  SumTree tree(4);
  const std::vector<double> p = {1.0, 0.0, 3.0, 2.0};
  for (size_t i = 0; i < p.size(); ++i) tree.Set(i, p[i]);
  EXPECT_EQ(tree.Find(0.0), 0u);
  EXPECT_EQ(tree.Find(0.999), 0u);
  EXPECT_EQ(tree.Find(1.0), 2u);
  EXPECT_EQ(tree.Find(3.999), 2u);
  EXPECT_EQ(tree.Find(4.0), 3u);
  EXPECT_EQ(tree.Find(5.999), 3u);
  // at or past the total (a caller's rounding): the last leaf with a positive priority
  EXPECT_EQ(tree.Find(6.0), 3u);
  EXPECT_EQ(tree.Find(7.5), 3u);
  tree.Set(3, 0.0);
  EXPECT_EQ(tree.Find(4.0), 2u);
}

TEST(SumTree, SamplingProportionsMatchThePriorities) {
  const uint64_t seed = 12345;
  std::printf("[   seed   ] SumTree.SamplingProportionsMatchThePriorities seed=%llu\n",
              static_cast<unsigned long long>(seed));
  const std::vector<double> p = {1.0, 2.0, 0.0, 4.0, 3.0, 0.5};
  SumTree tree(p.size());
  for (size_t i = 0; i < p.size(); ++i) tree.Set(i, p[i]);
  const double total = 10.5;
  ASSERT_DOUBLE_EQ(tree.Total(), total);
  Rng rng(seed);
  const int n = 200000;
  std::vector<int> counts(p.size(), 0);
  for (int k = 0; k < n; ++k) ++counts[tree.Find(rng.Uniform() * tree.Total())];
  EXPECT_EQ(counts[2], 0);
  for (size_t i = 0; i < p.size(); ++i) {
    const double expected = p[i] / total;
    const double sigma = std::sqrt(expected * (1.0 - expected) / n);
    const double got = static_cast<double>(counts[i]) / n;
    // five standard errors: a false failure about once in 1.7 million runs per leaf
    EXPECT_NEAR(got, expected, 5.0 * sigma + 1e-12) << "leaf " << i;
  }
  // after an update the proportions follow the new priorities
  tree.Set(0, 9.0);  // total 18.5
  std::vector<int> after(p.size(), 0);
  for (int k = 0; k < n; ++k) ++after[tree.Find(rng.Uniform() * tree.Total())];
  const double e0 = 9.0 / 18.5;
  EXPECT_NEAR(static_cast<double>(after[0]) / n, e0, 5.0 * std::sqrt(e0 * (1 - e0) / n));
}

TEST(SumTree, AssignRebuildsTheSameTree) {
  Rng rng(3);
  SumTree a(37), b(37);
  std::vector<double> leaves(37);
  for (int round = 0; round < 500; ++round) {
    const size_t i = rng.Below(37);
    const double v = rng.Uniform() * 10.0;
    a.Set(i, v);
    leaves[i] = v;
  }
  b.Assign(leaves);
  EXPECT_EQ(a.Total(), b.Total());  // bit for bit: every node is left + right
  for (int k = 0; k < 1000; ++k) {
    const double u = rng.Uniform() * a.Total();
    EXPECT_EQ(a.Find(u), b.Find(u));
  }
}

}  // namespace
}  // namespace asyncrl::replay
