#include "asyncrl/nn/model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "asyncrl/util/error.h"
#include "gradcheck.h"

namespace asyncrl::nn {
namespace {

using testing::RandomNormal;
using testing::TestSeed;

ModelSpec Mlp(std::vector<int> hidden) {
  ModelSpec spec;
  spec.hidden = std::move(hidden);
  return spec;
}

ModelSpec Cnn(const char* torso) {
  ModelSpec spec;
  spec.torso = torso;
  return spec;
}

// The message of the InputError that f throws ("" if none).
template <typename F>
std::string InputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Model, FlatBuffersAligned64) {
  for (const ModelSpec& spec : {Mlp({5}), Mlp({128, 128})}) {
    Model m(spec, Shape{{3}}, 2);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(m.params()) % 64, 0u);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(m.grads()) % 64, 0u);
  }
  Model cnn(Cnn("nature_cnn"), Shape{{4, 84, 84}}, 6);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(cnn.params()) % 64, 0u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(cnn.grads()) % 64, 0u);
}

TEST(Model, SignatureMlp) {
  Model m(Mlp({128, 128}), Shape{{4}}, 2);
  EXPECT_EQ(m.Signature(), "mlp[linear 4->128, relu, linear 128->128, relu] policy_value(2) params=17539");
  EXPECT_EQ(m.num_params(), 17539u);
}

TEST(Model, SignatureNatureCnn) {
  Model m(Cnn("nature_cnn"), Shape{{4, 84, 84}}, 6);
  EXPECT_EQ(m.Signature(),
            "nature_cnn[conv 4x84x84->32x20x20 k8 s4 p0, relu, conv(hwc) 32x20x20->64x9x9 k4 s2 "
            "p0, relu, conv(hwc) 64x9x9->64x7x7 k3 s1 p0, relu, flatten 64x7x7(hwc)->3136, linear "
            "3136->512, relu] policy_value(6) params=1687719");
  // 8224 + 32832 + 36928 + 1606144 + 3591
  EXPECT_EQ(m.num_params(), 1687719u);
}

TEST(Model, SignatureMinAtarCnn) {
  Model m(Cnn("minatar_cnn"), Shape{{4, 10, 10}}, 6);
  EXPECT_EQ(m.Signature(),
            "minatar_cnn[conv 4x10x10->16x8x8 k3 s1 p0, relu, flatten 16x8x8(hwc)->1024, linear 1024->128, relu] "
            "policy_value(6) params=132695");
  // 592 + 131200 + 903
  EXPECT_EQ(m.num_params(), 132695u);
  EXPECT_THROW(Model(Cnn("minatar_cnn"), Shape{{4, 2, 2}}, 6), InputError);
}

TEST(Model, SignatureA3cCnnLstmAndHeads) {
  ModelSpec spec = Cnn("a3c_cnn");
  spec.lstm = 256;
  spec.head = HeadKind::kPolicyQ;
  Model m(spec, Shape{{4, 84, 84}}, 6);
  EXPECT_EQ(m.Signature(),
            "a3c_cnn[conv 4x84x84->16x20x20 k8 s4 p0, relu, conv(hwc) 16x20x20->32x9x9 k4 s2 "
            "p0, relu, flatten 32x9x9(hwc)->2592, linear 2592->256, relu] lstm 256->256 "
            "policy_q(6) params=1204540");
  // 4112 + 8224 + 663808 + lstm 525312 + head 3084
  EXPECT_EQ(m.num_params(), 1204540u);
  // different heads, activations or sizes give different signatures
  ModelSpec tanh_spec = Mlp({64});
  tanh_spec.activation = "tanh";
  ModelSpec q_spec = Mlp({64});
  q_spec.head = HeadKind::kQ;
  const std::string base = Model(Mlp({64}), Shape{{4}}, 2).Signature();
  EXPECT_NE(base, Model(tanh_spec, Shape{{4}}, 2).Signature());
  EXPECT_NE(base, Model(q_spec, Shape{{4}}, 2).Signature());
  EXPECT_NE(base, Model(Mlp({64}), Shape{{4}}, 3).Signature());
  EXPECT_NE(base, Model(Mlp({64}), Shape{{5}}, 2).Signature());
}

TEST(Model, OutputRowsPerHead) {
  for (HeadKind k :
       {HeadKind::kPolicyValue, HeadKind::kQ, HeadKind::kDuelingQ, HeadKind::kPolicyQ, HeadKind::kGaussianValue}) {
    ModelSpec spec = Mlp({8});
    spec.head = k;
    Model m(spec, Shape{{3}}, 4);
    m.Init(1);
    const Matrix obs = Matrix::Ones(3, 2);
    const Matrix& out = m.Forward(obs);
    EXPECT_EQ(out.rows(), OutputRows(k, 4)) << HeadName(k);
    EXPECT_EQ(out.cols(), 2);
  }
}

TEST(Model, ForwardWrongRowsNamesBothShapes) {
  Model m(Mlp({8}), Shape{{4}}, 2);
  const Matrix obs = Matrix::Zero(5, 3);
  EXPECT_EQ(InputErrorOf([&] { m.Forward(obs); }),
            "Model::Forward: observation has 5 rows, model expects 4 (obs shape 4)");
  Model cnn(Cnn("a3c_cnn"), Shape{{1, 20, 20}}, 2);
  const Matrix small = Matrix::Zero(100, 1);
  EXPECT_EQ(InputErrorOf([&] { cnn.Forward(small); }),
            "Model::Forward: observation has 100 rows, model expects 400 (obs shape 1x20x20)");
}

TEST(Model, BackwardWrongShapeThrows) {
  Model m(Mlp({8}), Shape{{4}}, 2);
  m.Init(1);
  m.Forward(Matrix::Zero(4, 3));
  const std::string msg = InputErrorOf([&] { m.Backward(Matrix::Zero(3, 2)); });
  EXPECT_NE(msg.find("grad_output is 3x2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("3x3"), std::string::npos) << msg;
}

TEST(Model, RecurrentStateWrongSizeThrows) {
  ModelSpec spec = Mlp({8});
  spec.lstm = 4;
  Model m(spec, Shape{{3}}, 2);
  RecurrentState s;
  s.Reset(5);
  const std::string msg = InputErrorOf([&] { m.Forward(Matrix::Zero(3, 2), &s); });
  EXPECT_NE(msg.find("h of size 5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("lstm 4"), std::string::npos) << msg;
  // an empty state is the zero state
  RecurrentState empty;
  m.Forward(Matrix::Zero(3, 2), &empty);
  EXPECT_EQ(empty.h.size(), 4);
}

TEST(Model, SpecErrorsNameTheField) {
  const auto error = [](const ModelSpec& spec, const Shape& shape, int actions = 2) {
    return InputErrorOf([&] { Model m(spec, shape, actions); });
  };
  const auto contains = [](const std::string& s, const char* part) { return s.find(part) != std::string::npos; };
  const Shape vec{{4}}, image{{4, 84, 84}};
  std::string msg = error(Cnn("resnet"), vec);
  EXPECT_TRUE(contains(msg, "ModelSpec.torso") && contains(msg, "'resnet'")) << msg;
  ModelSpec act = Mlp({8});
  act.activation = "gelu";
  msg = error(act, vec);
  EXPECT_TRUE(contains(msg, "ModelSpec.activation") && contains(msg, "'gelu'")) << msg;
  msg = error(Mlp({64, 0}), vec);
  EXPECT_TRUE(contains(msg, "ModelSpec.hidden[1] = 0")) << msg;
  ModelSpec lstm = Mlp({8});
  lstm.lstm = -1;
  EXPECT_TRUE(contains(error(lstm, vec), "ModelSpec.lstm = -1"));
  msg = error(Cnn("nature_cnn"), vec);
  EXPECT_TRUE(contains(msg, "ModelSpec.torso") && contains(msg, "image") && contains(msg, "4")) << msg;
  msg = error(Cnn("nature_cnn"), Shape{{4, 30, 30}});
  EXPECT_TRUE(contains(msg, "too small") && contains(msg, "4x30x30") && contains(msg, "conv3")) << msg;
  EXPECT_TRUE(contains(error(Mlp({8}), vec, 0), "num_actions = 0"));
  EXPECT_TRUE(contains(error(Mlp({8}), Shape{{4, 0}}), "4x0"));
  ModelSpec gain = Mlp({8});
  gain.policy_gain = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(contains(error(gain, vec), "ModelSpec.policy_gain"));
  // valid: the smallest images, and an mlp on an image (flattened)
  EXPECT_EQ(error(Cnn("nature_cnn"), Shape{{1, 36, 36}}), "");
  EXPECT_EQ(error(Cnn("a3c_cnn"), Shape{{1, 20, 20}}), "");
  EXPECT_EQ(error(Mlp({8}), image), "");
}

TEST(Model, ForwardDeterministicAndColumnsIndependent) {
  const uint64_t seed = TestSeed(501);
  Rng rng(seed);
  Model m(Cnn("a3c_cnn"), Shape{{2, 28, 28}}, 3);
  m.Init(seed);
  const Matrix obs = RandomNormal(Eigen::Index{2} * 28 * 28, 5, rng);
  const Matrix a = m.Forward(obs);
  const Matrix b = m.Forward(obs);
  EXPECT_EQ(a, b);
  for (Eigen::Index j = 0; j < 5; ++j) {
    const Matrix one = m.Forward(obs.col(j));
    EXPECT_LE((one - a.col(j)).cwiseAbs().maxCoeff(), 1e-5f) << j;
  }
}

// T steps in one Forward equal the same steps in two Forwards with the state carried.
TEST(Model, RecurrentChunksEqualWhole) {
  const uint64_t seed = TestSeed(502);
  Rng rng(seed);
  ModelSpec spec = Mlp({16});
  spec.lstm = 8;
  Model m(spec, Shape{{4}}, 3);
  m.Init(seed);
  const Matrix obs = RandomNormal(4, 10, rng);
  const std::vector<uint8_t> starts = {1, 0, 0, 0, 0, 0, 1, 0, 0, 0};
  RecurrentState whole;
  const Matrix all = m.Forward(obs, &whole, starts.data());
  RecurrentState s;
  const Matrix first = m.Forward(obs.leftCols(4), &s, starts.data());
  const Matrix second = m.Forward(obs.rightCols(6), &s, starts.data() + 4);
  EXPECT_LE((first - all.leftCols(4)).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LE((second - all.rightCols(6)).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LE((s.h - whole.h).cwiseAbs().maxCoeff(), 1e-6f);
  // from step 6 on, the sequence equals a fresh one
  const Matrix fresh = m.Forward(obs.rightCols(4));
  EXPECT_LE((fresh - all.rightCols(4)).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(Model, BackwardAccumulatesAndZeroGrads) {
  const uint64_t seed = TestSeed(503);
  Rng rng(seed);
  Model m(Mlp({8}), Shape{{4}}, 2);
  m.Init(seed);
  const Matrix obs = RandomNormal(4, 3, rng);
  const Matrix g = RandomNormal(3, 3, rng);
  m.ZeroGrads();
  m.Forward(obs);
  m.Backward(g);
  const std::vector<float> once(m.grads(), m.grads() + m.num_params());
  m.Backward(g);
  for (size_t i = 0; i < once.size(); ++i) EXPECT_FLOAT_EQ(m.grads()[i], 2 * once[i]);
  m.ZeroGrads();
  for (size_t i = 0; i < once.size(); ++i) EXPECT_EQ(m.grads()[i], 0.0f);
}

// The first layer keeps a view of its input: the model must not depend on obs surviving.
TEST(Model, BackwardAfterObsIsGone) {
  const uint64_t seed = TestSeed(504);
  Rng rng(seed);
  Model m(Mlp({8}), Shape{{4}}, 2);
  m.Init(seed);
  const Matrix obs = RandomNormal(4, 3, rng);
  const Matrix g = RandomNormal(3, 3, rng);
  m.ZeroGrads();
  m.Forward(obs);
  m.Backward(g);
  const std::vector<float> expected(m.grads(), m.grads() + m.num_params());
  m.ZeroGrads();
  {
    Matrix temp = obs;
    m.Forward(temp);
    temp.setConstant(1e6f);
  }
  m.Backward(g);
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(m.grads()[i], expected[i]);
}

TEST(Model, FlopCounts) {
  Model m(Mlp({128, 128}), Shape{{4}}, 2);
  // linear, relu, linear, relu, head (3 rows); multiply-add = 2
  const double fwd = (2.0 * 4 * 128 + 128) + 128 + (2.0 * 128 * 128 + 128) + 128 + (2.0 * 128 * 3 + 3);
  EXPECT_DOUBLE_EQ(m.ForwardFlops(5), 5 * fwd);
  // backward: no input gradient for the first linear
  const double bwd = (2.0 * 4 * 128 + 128) + 128 + (4.0 * 128 * 128 + 128) + 128 + (4.0 * 128 * 3 + 3);
  EXPECT_DOUBLE_EQ(m.BackwardFlops(5), 5 * bwd);
}

}  // namespace
}  // namespace asyncrl::nn
