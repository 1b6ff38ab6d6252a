// The steady state allocates nothing: after the first Forward/Backward of a batch size,
// further ones at that size call malloc zero times. malloc is counted by interposing it
// (glibc, no sanitizer: sanitizers bring their own malloc).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "asyncrl/nn/functional.h"
#include "asyncrl/nn/model.h"
#include "gradcheck.h"

#include "malloc_counter.h"

namespace asyncrl::nn {
namespace {

using testing::RandomNormal;
using testing::TestSeed;

#ifdef ASYNCRL_TEST_COUNTS_MALLOC
// malloc calls of one Forward + Backward after two warm-up rounds.
long SteadyStateMallocs(Model& m, int batch, uint64_t seed) {
  Rng rng(seed);
  const Matrix obs = RandomNormal(m.obs_shape().Size(), batch, rng);
  const Matrix g = RandomNormal(m.output_rows(), batch, rng);
  std::vector<uint8_t> starts(batch, 0);
  starts[batch / 2] = 1;
  RecurrentState state;
  state.Reset(m.spec().lstm);
  const auto step = [&] {
    m.Forward(obs, m.recurrent() ? &state : nullptr, starts.data());
    m.Backward(g);
  };
  step();
  step();
  g_mallocs = 0;
  g_counting = true;
  step();
  g_counting = false;
  return g_mallocs.load();
}
#endif

TEST(Model, NoAllocationInSteadyState) {
#ifndef ASYNCRL_TEST_COUNTS_MALLOC
  GTEST_SKIP() << "malloc is not counted in this build (sanitizer or not glibc)";
#else
  const uint64_t seed = TestSeed(701);
  struct Case {
    const char* torso;
    Shape shape;
    int lstm;
    HeadKind head;
    int batch;
  };
  const Case cases[] = {
      {"mlp", Shape{{4}}, 0, HeadKind::kPolicyValue, 1},
      {"mlp", Shape{{4}}, 0, HeadKind::kDuelingQ, 5},
      {"mlp", Shape{{8}}, 16, HeadKind::kGaussianValue, 20},
      {"a3c_cnn", Shape{{2, 28, 28}}, 0, HeadKind::kPolicyQ, 5},
      {"nature_cnn", Shape{{2, 36, 36}}, 8, HeadKind::kPolicyValue, 5},
  };
  for (const Case& c : cases) {
    ModelSpec spec;
    spec.torso = c.torso;
    spec.hidden = {64, 64};
    spec.lstm = c.lstm;
    spec.head = c.head;
    Model m(spec, c.shape, 3);
    m.Init(seed);
    EXPECT_EQ(SteadyStateMallocs(m, c.batch, seed), 0) << m.Signature() << " batch " << c.batch;
  }
#endif
}

// The workers alternate batch sizes: 1 to act, the rollout (t_max + 1, shorter at an
// episode's end) to learn. Once the largest size has been seen, any mix of sizes up to it
// allocates nothing either (the activations keep their storage, the GEMM
// packing buffers only grow).
TEST(Model, NoAllocationWhenTheBatchSizeAlternates) {
#ifndef ASYNCRL_TEST_COUNTS_MALLOC
  GTEST_SKIP() << "malloc is not counted in this build (sanitizer or not glibc)";
#else
  const uint64_t seed = TestSeed(702);
  struct Case {
    const char* activation;
    HeadKind head;
  };
  const Case cases[] = {
      {"relu", HeadKind::kPolicyValue},
      {"tanh", HeadKind::kDuelingQ},
      {"relu", HeadKind::kGaussianValue},
      {"tanh", HeadKind::kPolicyQ},
  };
  for (const Case& c : cases) {
    ModelSpec spec;
    spec.torso = "mlp";
    spec.hidden = {64, 64};
    spec.activation = c.activation;
    spec.head = c.head;
    Model m(spec, Shape{{4}}, 3);
    m.Init(seed);
    Rng rng(seed);
    const Matrix obs = RandomNormal(4, 6, rng);
    const Matrix g = RandomNormal(m.output_rows(), 6, rng);
    const auto step = [&](int batch) {
      m.Forward(obs.leftCols(batch));
      m.Backward(g.leftCols(batch));
    };
    step(6);  // the largest batch: every buffer has its capacity now
    g_mallocs = 0;
    g_counting = true;
    for (int b : {1, 6, 1, 3, 6, 1, 2}) step(b);
    g_counting = false;
    EXPECT_EQ(g_mallocs.load(), 0) << m.Signature();
  }
#endif
}

}  // namespace
}  // namespace asyncrl::nn
