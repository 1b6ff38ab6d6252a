// Gradient checks of every layer, head, loss and model (small sizes), and two checks that
// the tolerance is tight enough to catch a broken gradient. gradcheck.h states the policy.
#include "gradcheck.h"

#include <gtest/gtest.h>

#include "asyncrl/nn/functional.h"
#include "asyncrl/nn/head.h"
#include "asyncrl/nn/layers.h"
#include "asyncrl/nn/model.h"

namespace asyncrl::nn {
namespace {

using testing::CheckGradient;
using testing::CheckLayer;
using testing::GradCheckOptions;
using testing::GradCheckResult;
using testing::LayerCheck;
using testing::Project;
using testing::RandomNormal;
using testing::RandomUniform;
using testing::TestSeed;

void ExpectPasses(const GradCheckResult& r) {
  EXPECT_TRUE(r.ok) << r.Summary();
  EXPECT_GT(r.checked, 0u) << r.Summary();
  std::printf("  %s\n", r.Summary().c_str());
}

void ExpectLayerPasses(const LayerCheck& c, bool has_params = true) {
  if (has_params) ExpectPasses(c.params);
  ExpectPasses(c.input);
}

// ---- layers ----

TEST(GradCheck, Linear) {
  const uint64_t seed = TestSeed(101);
  Rng rng(seed);
  Linear layer(6, 5);
  ExpectLayerPasses(CheckLayer(layer, RandomNormal(6, 4, rng), seed));
}

Conv2dShape ConvShape(int c, int h, int w, int oc, int kh, int kw, int sh, int sw, int ph, int pw) {
  Conv2dShape s;
  s.in_c = c;
  s.in_h = h;
  s.in_w = w;
  s.out_c = oc;
  s.kernel_h = kh;
  s.kernel_w = kw;
  s.stride_h = sh;
  s.stride_w = sw;
  s.pad_h = ph;
  s.pad_w = pw;
  return s;
}

void CheckConv(const Conv2dShape& s, ImageLayout layout, uint64_t seed) {
  Rng rng(seed);
  Conv2d layer(s, layout);
  ExpectLayerPasses(CheckLayer(layer, RandomNormal(layer.input_rows(), 3, rng), seed));
}

TEST(GradCheck, Conv2dChw) { CheckConv(ConvShape(3, 7, 6, 4, 3, 3, 1, 1, 0, 0), ImageLayout::kCHW, TestSeed(102)); }

TEST(GradCheck, Conv2dStride2Pad1) {
  CheckConv(ConvShape(2, 7, 7, 3, 3, 3, 2, 2, 1, 1), ImageLayout::kCHW, TestSeed(103));
}

TEST(GradCheck, Conv2dKernel8Stride4) {
  CheckConv(ConvShape(2, 20, 20, 3, 8, 8, 4, 4, 0, 0), ImageLayout::kCHW, TestSeed(104));
}

TEST(GradCheck, Conv2dHwcRectStride2x1Pad1) {
  CheckConv(ConvShape(3, 6, 7, 4, 3, 2, 2, 1, 1, 1), ImageLayout::kHWC, TestSeed(105));
}

TEST(GradCheck, Conv2dHwcStride2Pad2) {
  CheckConv(ConvShape(4, 5, 5, 2, 4, 4, 2, 2, 2, 2), ImageLayout::kHWC, TestSeed(106));
}

TEST(GradCheck, Relu) {
  const uint64_t seed = TestSeed(107);
  Rng rng(seed);
  // |x| >= 0.1 > h: no step crosses the kink at 0
  Matrix x = RandomUniform(7, 4, rng, 0.1f, 1.0f);
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (rng.Uniform() < 0.5) x.data()[i] = -x.data()[i];
  ReLU layer(7);
  ExpectLayerPasses(CheckLayer(layer, x, seed), false);
}

TEST(GradCheck, Tanh) {
  const uint64_t seed = TestSeed(108);
  Rng rng(seed);
  Tanh layer(7);
  ExpectLayerPasses(CheckLayer(layer, RandomNormal(7, 4, rng), seed), false);
}

TEST(GradCheck, Flatten) {
  const uint64_t seed = TestSeed(109);
  Rng rng(seed);
  Flatten layer("2x2x3", 12);
  ExpectLayerPasses(CheckLayer(layer, RandomNormal(12, 3, rng), seed), false);
}

// BPTT over T steps from a random initial state, with resets at the given steps; both the
// parameter and the input gradients.
void CheckLstm(const std::vector<uint8_t>& episode_start, uint64_t seed) {
  const int in = 3, hidden = 4;
  const int steps = static_cast<int>(episode_start.size());
  Rng rng(seed);
  LSTMCell layer(in, hidden);
  testing::BoundLayer buf = testing::BindAndInit(layer, DeriveSeed(seed, 1));
  // larger weights than the init so that the gates are not all near their midpoints
  for (float& p : buf.params) p *= 1.5f;
  Matrix x = RandomNormal(in, steps, rng);
  const Matrix r = RandomNormal(hidden, steps, rng);
  RecurrentState start;
  start.h = RandomNormal(hidden, 1, rng, 0.5f);
  start.c = RandomNormal(hidden, 1, rng, 0.5f);
  const auto loss = [&] {
    RecurrentState s2 = start;
    return Project(layer.Forward(View(x), &s2, episode_start.data()), r);
  };
  RecurrentState s = start;
  layer.Forward(View(x), &s, episode_start.data());
  const Matrix dx = layer.Backward(View(r), true);
  GradCheckOptions opt;
  opt.seed = DeriveSeed(seed, 3);
  ExpectPasses(CheckGradient("lstm params", buf.params.data(), buf.params.size(), buf.grads.data(), loss, opt));
  ExpectPasses(CheckGradient("lstm input", x.data(), x.size(), dx.data(), loss, opt));
}

TEST(GradCheck, LstmCellBptt) { CheckLstm({0, 0, 0, 0, 0, 0}, TestSeed(110)); }

TEST(GradCheck, LstmCellEpisodeReset) { CheckLstm({0, 0, 1, 0, 0, 1, 0}, TestSeed(111)); }

// ---- heads ----

void CheckHead(HeadKind kind, uint64_t seed) {
  Rng rng(seed);
  // gains of 1 so that every block's gradients are of a similar size
  Head head(kind, 5, 3, InitKind::kOrthogonal, 1.0f, 1.0f, 0.3f);
  ExpectLayerPasses(CheckLayer(head, RandomNormal(5, 4, rng), seed));
}

TEST(GradCheck, HeadPolicyValue) { CheckHead(HeadKind::kPolicyValue, TestSeed(120)); }
TEST(GradCheck, HeadQ) { CheckHead(HeadKind::kQ, TestSeed(121)); }
TEST(GradCheck, HeadDuelingQ) { CheckHead(HeadKind::kDuelingQ, TestSeed(122)); }
TEST(GradCheck, HeadPolicyQ) { CheckHead(HeadKind::kPolicyQ, TestSeed(123)); }
TEST(GradCheck, HeadGaussianValue) { CheckHead(HeadKind::kGaussianValue, TestSeed(124)); }

// ---- losses ----

void CheckHuber(float lo, float hi, uint64_t seed) {
  Rng rng(seed);
  const float delta = 1.0f;
  Matrix x = RandomUniform(4, 3, rng, lo, hi);
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (rng.Uniform() < 0.5) x.data()[i] = -x.data()[i];
  Matrix grad;
  Huber(x, delta, &grad);
  const auto loss = [&] { return static_cast<double>(Huber(x, delta, nullptr)); };
  ExpectPasses(CheckGradient("huber", x.data(), x.size(), grad.data(), loss));
}

// |x| within the quadratic zone (and a step away from delta)
TEST(GradCheck, LossHuberQuadratic) { CheckHuber(0.05f, 0.95f, TestSeed(132)); }
// |x| within the linear zone
TEST(GradCheck, LossHuberLinear) { CheckHuber(1.05f, 4.0f, TestSeed(133)); }

TEST(GradCheck, LossMse) {
  const uint64_t seed = TestSeed(134);
  Rng rng(seed);
  Matrix x = RandomNormal(4, 3, rng);
  Matrix grad;
  Mse(x, &grad);
  const auto loss = [&] { return static_cast<double>(Mse(x, nullptr)); };
  ExpectPasses(CheckGradient("mse", x.data(), x.size(), grad.data(), loss));
}

// ---- models ----

// Whole-model check of d loss / d params through Model::Forward/Backward: a random
// projection of the output; recurrent models from a random state with resets.
void CheckModel(const ModelSpec& spec, const Shape& shape, int actions, int batch, uint64_t seed, bool relu,
                const std::vector<uint8_t>& episode_start = {}) {
  Rng rng(seed);
  Model model(spec, shape, actions);
  model.Init(DeriveSeed(seed, 1));
  const Matrix obs = RandomNormal(shape.Size(), batch, rng);
  const Matrix r = RandomNormal(model.output_rows(), batch, rng);
  RecurrentState start;
  if (model.recurrent()) {
    start.h = RandomNormal(spec.lstm, 1, rng, 0.5f);
    start.c = RandomNormal(spec.lstm, 1, rng, 0.5f);
  }
  const uint8_t* resets = episode_start.empty() ? nullptr : episode_start.data();
  const auto loss = [&] {
    RecurrentState s = start;
    return Project(model.Forward(obs, model.recurrent() ? &s : nullptr, resets), r);
  };
  model.ZeroGrads();
  loss();
  model.Backward(r);
  GradCheckOptions opt;
  opt.seed = DeriveSeed(seed, 3);
  if (relu) opt.region = [&] { return testing::ReluPattern(model); };
  std::printf("  %s\n", model.Signature().c_str());
  ExpectPasses(CheckGradient("model params", model.params(), model.num_params(), model.grads(), loss, opt));
}

TEST(GradCheck, ModelMlpTanh) {
  ModelSpec spec;
  spec.hidden = {8, 7};
  spec.activation = "tanh";
  spec.policy_gain = 1.0f;
  CheckModel(spec, Shape{{4}}, 3, 5, TestSeed(140), false);
}

TEST(GradCheck, ModelMlpRelu) {
  ModelSpec spec;
  spec.hidden = {8, 7};
  spec.head = HeadKind::kDuelingQ;
  spec.policy_gain = 1.0f;
  CheckModel(spec, Shape{{4}}, 3, 5, TestSeed(141), true);
}

TEST(GradCheck, ModelNatureCnnSmall) {
  ModelSpec spec;
  spec.torso = "nature_cnn";
  spec.head = HeadKind::kPolicyQ;
  spec.policy_gain = 1.0f;
  // 36x36 is the smallest image nature_cnn takes: 8x8, 3x3 and 1x1 feature maps
  CheckModel(spec, Shape{{2, 36, 36}}, 3, 1, TestSeed(142), true);
}

TEST(GradCheck, ModelA3cCnnSmall) {
  ModelSpec spec;
  spec.torso = "a3c_cnn";
  spec.policy_gain = 1.0f;
  CheckModel(spec, Shape{{2, 28, 28}}, 4, 3, TestSeed(143), true);
}

TEST(GradCheck, ModelMinAtarCnn) {
  ModelSpec spec;
  spec.torso = "minatar_cnn";
  spec.policy_gain = 1.0f;
  // a 10x10 grid of 4 channels, as MinAtar's Breakout: an 8x8x16 map, then 128 units
  CheckModel(spec, Shape{{4, 10, 10}}, 3, 3, TestSeed(146), true);
}

TEST(GradCheck, ModelMlpLstm) {
  ModelSpec spec;
  spec.hidden = {8};
  spec.activation = "tanh";
  spec.lstm = 6;
  spec.policy_gain = 1.0f;
  CheckModel(spec, Shape{{4}}, 3, 7, TestSeed(144), false, {0, 0, 0, 1, 0, 0, 0});
}

TEST(GradCheck, ModelA3cCnnLstmGaussian) {
  ModelSpec spec;
  spec.torso = "a3c_cnn";
  spec.lstm = 5;
  spec.head = HeadKind::kGaussianValue;
  spec.policy_gain = 1.0f;
  spec.log_std_init = -0.5f;
  CheckModel(spec, Shape{{1, 20, 20}}, 2, 4, TestSeed(145), true, {0, 1, 0, 0});
}

// ---- the check catches broken gradients ----

// A Linear whose Backward forgets the bias gradient.
class DroppedBiasLinear : public Linear {
 public:
  using Linear::Linear;
  ConstView Backward(ConstView grad_out, bool want_input_grad) override {
    const Vector saved = bias_grad();
    const ConstView dx = Linear::Backward(grad_out, want_input_grad);
    bias_grad() = saved;
    return dx;
  }
};

TEST(GradCheck, DetectsDroppedLinearBiasGrad) {
  const uint64_t seed = TestSeed(150);
  Rng rng(seed);
  DroppedBiasLinear layer(6, 5);
  const LayerCheck c = CheckLayer(layer, RandomNormal(6, 4, rng), seed);
  EXPECT_FALSE(c.params.ok) << c.params.Summary();
  EXPECT_TRUE(c.input.ok) << c.input.Summary();
  std::printf("  %s\n", c.params.Summary().c_str());
}

// A Conv2d whose im2col reads one kernel offset from the neighbouring pixel, while its
// col2im (the input gradient) is the correct adjoint.
class WrongOffsetConv2d : public Conv2d {
 public:
  using Conv2d::Conv2d;

 protected:
  void Im2col(const float* in, Eigen::Index in_stride, int batch, float* col) const override {
    Conv2d::Im2col(in, in_stride, batch, col);
    // patch entry (c=0, ky=1, kx=1) takes the value of (c=0, ky=1, kx=2)
    const int k = PatchIndex(0, 1, 1), k_wrong = PatchIndex(0, 1, 2);
    const Eigen::Index n = static_cast<Eigen::Index>(batch) * shape().out_h() * shape().out_w();
    const int rows = shape().patch_size();
    for (Eigen::Index j = 0; j < n; ++j) col[j * rows + k] = col[j * rows + k_wrong];
  }
};

TEST(GradCheck, DetectsWrongIm2colOffset) {
  const uint64_t seed = TestSeed(151);
  Rng rng(seed);
  for (ImageLayout layout : {ImageLayout::kCHW, ImageLayout::kHWC}) {
    WrongOffsetConv2d layer(ConvShape(2, 6, 6, 3, 3, 3, 1, 1, 1, 1), layout);
    const LayerCheck c = CheckLayer(layer, RandomNormal(layer.input_rows(), 2, rng), seed);
    EXPECT_FALSE(c.input.ok) << c.input.Summary();
    std::printf("  %s\n", c.input.Summary().c_str());
  }
}

}  // namespace
}  // namespace asyncrl::nn
