#include "asyncrl/nn/gemm.h"

#include <gtest/gtest.h>

#include "asyncrl/nn/model.h"
#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

using testing::RandomNormal;
using testing::TestSeed;

// c += op(a) op(b) against Eigen's product, for every transpose combination and shapes
// from vectors to blocked sizes.
TEST(Gemm, MatchesEigenProduct) {
  Rng rng(TestSeed(801));
  const int shapes[][3] = {{1, 1, 1}, {5, 1, 7}, {1, 6, 4}, {7, 3, 1}, {33, 17, 9}, {64, 300, 129}, {300, 40, 700}};
  for (const auto& mnk : shapes) {
    const int m = mnk[0], n = mnk[1], k = mnk[2];
    for (bool ta : {false, true}) {
      for (bool tb : {false, true}) {
        const Matrix a = ta ? RandomNormal(k, m, rng) : RandomNormal(m, k, rng);
        const Matrix b = tb ? RandomNormal(n, k, rng) : RandomNormal(k, n, rng);
        const Matrix c0 = RandomNormal(m, n, rng);
        const Matrix opa = ta ? Matrix(a.transpose()) : a;
        const Matrix opb = tb ? Matrix(b.transpose()) : b;
        const Matrix expected = c0 + opa * opb;
        Matrix c = c0;
        Gemm gemm;
        gemm.AddProduct(a, ta, b, tb, c);
        EXPECT_LE((c - expected).cwiseAbs().maxCoeff(), 1e-4f * (1.0f + std::sqrt(float(k))))
            << m << "x" << n << "x" << k << " ta=" << ta << " tb=" << tb;
        // the same object again (reused packing buffers) gives the same result
        Matrix c2 = c0;
        gemm.AddProduct(a, ta, b, tb, c2);
        EXPECT_EQ(c, c2);
      }
    }
  }
}

// Operands and result that are blocks of larger matrices (outer stride > rows).
TEST(Gemm, StridedOperands) {
  Rng rng(TestSeed(802));
  const Matrix big_a = RandomNormal(50, 40, rng), big_b = RandomNormal(60, 45, rng);
  Matrix big_c = RandomNormal(70, 30, rng);
  const Eigen::Ref<const Matrix> a = big_a.block(3, 2, 20, 35);  // 20 x 35
  const Eigen::Ref<const Matrix> b = big_b.block(5, 1, 35, 25);  // 35 x 25
  const Matrix expected_c = big_c;
  Matrix expected = expected_c;
  expected.block(4, 3, 20, 25) += Matrix(a) * Matrix(b);
  Gemm gemm;
  gemm.AddProduct(a, false, b, false, big_c.data() + 4 + 3 * big_c.rows(), big_c.rows());
  EXPECT_LE((big_c - expected).cwiseAbs().maxCoeff(), 1e-4f);
}

// A product of a new size after another works (the packing buffers are re-sized).
TEST(Gemm, SizeChanges) {
  Rng rng(TestSeed(803));
  Gemm gemm;
  for (int n : {40, 200, 10, 200}) {
    const Matrix a = RandomNormal(30, 50, rng), b = RandomNormal(50, n, rng);
    Matrix c = Matrix::Zero(30, n);
    gemm.AddProduct(a, false, b, false, c);
    EXPECT_LE((c - a * b).cwiseAbs().maxCoeff(), 1e-4f) << n;
  }
}

}  // namespace
}  // namespace asyncrl::nn
