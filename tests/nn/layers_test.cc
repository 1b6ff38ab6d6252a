// Layer behaviour beyond gradients: Conv2d against a direct convolution, LSTM state.
#include "asyncrl/nn/layers.h"

#include <gtest/gtest.h>

#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

using testing::BindAndInit;
using testing::BoundLayer;
using testing::RandomNormal;
using testing::TestSeed;

// out[b] channels-last: out((oy * OW + ox) * OC + oc, b)
Matrix NaiveConv(const Conv2d& conv, const BoundLayer& buf, const Matrix& in) {
  const Conv2dShape& s = conv.shape();
  const int oh = s.out_h(), ow = s.out_w(), k = s.patch_size();
  Matrix out(conv.output_rows(), in.cols());
  for (Eigen::Index b = 0; b < in.cols(); ++b) {
    for (int oc = 0; oc < s.out_c; ++oc) {
      for (int oy = 0; oy < oh; ++oy) {
        for (int ox = 0; ox < ow; ++ox) {
          double acc = buf.params[static_cast<size_t>(s.out_c) * k + oc];  // bias
          for (int c = 0; c < s.in_c; ++c) {
            for (int ky = 0; ky < s.kernel_h; ++ky) {
              for (int kx = 0; kx < s.kernel_w; ++kx) {
                const int iy = oy * s.stride_h - s.pad_h + ky;
                const int ix = ox * s.stride_w - s.pad_w + kx;
                if (iy < 0 || iy >= s.in_h || ix < 0 || ix >= s.in_w) continue;
                const int idx = conv.input_layout() == ImageLayout::kCHW ? (c * s.in_h + iy) * s.in_w + ix
                                                                         : (iy * s.in_w + ix) * s.in_c + c;
                const float w = buf.params[static_cast<size_t>(conv.PatchIndex(c, ky, kx)) * s.out_c + oc];
                acc += static_cast<double>(w) * in(idx, b);
              }
            }
          }
          out((oy * ow + ox) * s.out_c + oc, b) = static_cast<float>(acc);
        }
      }
    }
  }
  return out;
}

struct ConvCase {
  int c, h, w, oc, kh, kw, sh, sw, ph, pw;
};

void ExpectMatchesNaive(ImageLayout layout, uint64_t seed) {
  const ConvCase cases[] = {
      {3, 7, 6, 4, 3, 3, 1, 1, 0, 0}, {2, 9, 9, 3, 3, 3, 2, 2, 1, 1}, {4, 20, 20, 5, 8, 8, 4, 4, 0, 0},
      {3, 6, 8, 2, 3, 2, 2, 1, 1, 1}, {2, 5, 5, 3, 5, 5, 1, 1, 2, 2}, {1, 4, 4, 2, 1, 1, 1, 1, 0, 0},
  };
  Rng rng(seed);
  for (const ConvCase& cc : cases) {
    Conv2dShape s;
    s.in_c = cc.c;
    s.in_h = cc.h;
    s.in_w = cc.w;
    s.out_c = cc.oc;
    s.kernel_h = cc.kh;
    s.kernel_w = cc.kw;
    s.stride_h = cc.sh;
    s.stride_w = cc.sw;
    s.pad_h = cc.ph;
    s.pad_w = cc.pw;
    Conv2d conv(s, layout);
    BoundLayer buf = BindAndInit(conv, rng());
    conv.bias() = RandomNormal(s.out_c, 1, rng);
    const Matrix in = RandomNormal(conv.input_rows(), 3, rng);
    const Matrix out = conv.Forward(View(in));
    const Matrix expected = NaiveConv(conv, buf, in);
    EXPECT_LE((out - expected).cwiseAbs().maxCoeff(), 1e-5f) << conv.Describe();
  }
}

TEST(Conv2d, MatchesNaiveConvolutionChw) { ExpectMatchesNaive(ImageLayout::kCHW, TestSeed(201)); }
TEST(Conv2d, MatchesNaiveConvolutionHwc) { ExpectMatchesNaive(ImageLayout::kHWC, TestSeed(202)); }

TEST(Conv2d, ShapesAndParamCount) {
  Conv2dShape s;
  s.in_c = 4;
  s.in_h = s.in_w = 84;
  s.out_c = 32;
  s.kernel_h = s.kernel_w = 8;
  s.stride_h = s.stride_w = 4;
  Conv2d conv(s, ImageLayout::kCHW);
  EXPECT_EQ(s.out_h(), 20);
  EXPECT_EQ(s.out_w(), 20);
  EXPECT_EQ(conv.input_rows(), 4 * 84 * 84);
  EXPECT_EQ(conv.output_rows(), 32 * 20 * 20);
  EXPECT_EQ(conv.num_params(), 32u * 256 + 32);
  EXPECT_EQ(conv.Describe(), "conv 4x84x84->32x20x20 k8 s4 p0");
  // GEMM multiply-adds count 2, the bias add 1, per output pixel
  EXPECT_DOUBLE_EQ(conv.ForwardFlops(2), (2.0 * 32 * 256 + 32) * 800);
}

// A batch that is a block of a wider matrix (outer stride > rows) gives the same output.
TEST(Conv2d, StridedInputView) {
  const uint64_t seed = TestSeed(203);
  Rng rng(seed);
  Conv2dShape s;
  s.in_c = 2;
  s.in_h = s.in_w = 6;
  s.out_c = 3;
  s.kernel_h = s.kernel_w = 3;
  s.pad_h = s.pad_w = 1;
  Conv2d conv(s, ImageLayout::kCHW);
  BoundLayer buf = BindAndInit(conv, seed);
  const Matrix big = RandomNormal(conv.input_rows() + 5, 4, rng);
  const Matrix part = big.topRows(conv.input_rows());
  const Matrix a = conv.Forward(View(part));
  const Eigen::Ref<const Matrix> block = big.topRows(conv.input_rows());
  const Matrix b = conv.Forward(View(block));
  EXPECT_EQ(a, b);
}

TEST(Linear, ForwardIsAffine) {
  const uint64_t seed = TestSeed(204);
  Rng rng(seed);
  Linear lin(3, 2);
  BoundLayer buf = BindAndInit(lin, seed);
  lin.bias() << 0.5f, -1.0f;
  const Matrix x = RandomNormal(3, 4, rng);
  const Matrix y = lin.Forward(View(x));
  const Matrix expected = (lin.weight() * x).colwise() + lin.bias();
  EXPECT_LE((y - expected).cwiseAbs().maxCoeff(), 1e-6f);
  // parameters are W column-major then b
  EXPECT_EQ(&lin.weight()(1, 2), buf.params.data() + ptrdiff_t{2} * 2 + 1);
  EXPECT_EQ(lin.bias().data(), buf.params.data() + 6);
}

// Backward adds into the gradients: twice the same Backward, twice the gradient.
TEST(Linear, BackwardAccumulates) {
  const uint64_t seed = TestSeed(205);
  Rng rng(seed);
  Linear lin(3, 2);
  BoundLayer buf = BindAndInit(lin, seed);
  const Matrix x = RandomNormal(3, 4, rng);
  const Matrix g = RandomNormal(2, 4, rng);
  lin.Forward(View(x));
  lin.Backward(View(g), false);
  const std::vector<float> once = buf.grads;
  lin.Backward(View(g), false);
  for (size_t i = 0; i < once.size(); ++i) EXPECT_FLOAT_EQ(buf.grads[i], 2 * once[i]);
}

TEST(Activation, ReluAndTanhValues) {
  Matrix x(3, 1);
  x << -2.0f, 0.0f, 1.5f;
  ReLU relu(3);
  Tanh tanh_layer(3);
  const Matrix r = relu.Forward(View(x));
  EXPECT_EQ(r(0), 0.0f);
  EXPECT_EQ(r(1), 0.0f);
  EXPECT_EQ(r(2), 1.5f);
  const Matrix t = tanh_layer.Forward(View(x));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(t(i), std::tanh(x(i)), 1e-6f);
}

// One call over T steps equals two calls over its halves with the state carried over.
TEST(LSTMCell, StateCarriesAcrossCalls) {
  const uint64_t seed = TestSeed(206);
  Rng rng(seed);
  LSTMCell lstm(3, 5);
  BoundLayer buf = BindAndInit(lstm, seed);
  const Matrix x = RandomNormal(3, 8, rng);
  RecurrentState whole;
  whole.Reset(5);
  const Matrix all = lstm.Forward(View(x), &whole, nullptr);
  RecurrentState part;
  part.Reset(5);
  const Matrix first = x.leftCols(3), second = x.rightCols(5);
  const Matrix a = lstm.Forward(View(first), &part, nullptr);
  const Matrix b = lstm.Forward(View(second), &part, nullptr);
  EXPECT_LE((a - all.leftCols(3)).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LE((b - all.rightCols(5)).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LE((part.h - whole.h).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LE((part.c - whole.c).cwiseAbs().maxCoeff(), 1e-6f);
}

// An episode start zeroes the state: the steps from there equal a fresh sequence.
TEST(LSTMCell, EpisodeStartZeroesState) {
  const uint64_t seed = TestSeed(207);
  Rng rng(seed);
  LSTMCell lstm(3, 4);
  BoundLayer buf = BindAndInit(lstm, seed);
  const Matrix x = RandomNormal(3, 6, rng);
  RecurrentState s;
  s.h = RandomNormal(4, 1, rng);
  s.c = RandomNormal(4, 1, rng);
  const std::vector<uint8_t> starts = {0, 0, 0, 1, 0, 0};
  const Matrix all = lstm.Forward(View(x), &s, starts.data());
  const Matrix tail = x.rightCols(3);
  const Matrix fresh = lstm.Forward(View(tail));
  EXPECT_LE((all.rightCols(3) - fresh).cwiseAbs().maxCoeff(), 1e-6f);
  // and the steps before it did depend on the initial state
  const Matrix head = x.leftCols(3);
  const Matrix head_fresh = lstm.Forward(View(head));
  EXPECT_GT((all.leftCols(3) - head_fresh).cwiseAbs().maxCoeff(), 1e-3f);
}

TEST(LSTMCell, ParamsLayout) {
  LSTMCell lstm(3, 4);
  EXPECT_EQ(lstm.num_params(), 16u * 3 + 16u * 4 + 16u);
  EXPECT_EQ(lstm.Describe(), "lstm 3->4");
}

}  // namespace
}  // namespace asyncrl::nn
