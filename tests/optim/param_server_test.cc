#include "asyncrl/optim/param_server.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::optim {
namespace {

// reference RMSProp step in double, written from the formula
void ReferenceStep(std::vector<double>& p, std::vector<double>& g, const std::vector<float>& d, double lr,
                   double a, double eps) {
  for (size_t i = 0; i < p.size(); ++i) {
    g[i] = a * g[i] + (1 - a) * double(d[i]) * d[i];
    p[i] -= lr * d[i] / std::sqrt(g[i] + eps);
  }
}

class KernelTest : public ::testing::TestWithParam<ApplyKernel> {};

TEST_P(KernelTest, MatchesRmsPropFormulaOverSeveralSteps) {
  const size_t n = 1003;  // not a multiple of the vector width: exercises the tail
  const uint64_t seed = 7;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  Rng rng(seed);
  std::vector<float> init(n);
  for (auto& x : init) x = static_cast<float>(rng.Normal());
  ParamServer server(n, {0.99f, 0.1f}, GetParam());
  server.Initialise(init.data());
  std::vector<double> p(init.begin(), init.end()), g(n, 0.0);
  std::vector<float> d(n);
  for (int step = 0; step < 5; ++step) {
    for (auto& x : d) x = static_cast<float>(rng.Normal());
    server.Apply(d.data(), 1e-2f);
    ReferenceStep(p, g, d, 1e-2, 0.99, 0.1);
  }
  for (size_t i = 0; i < n; ++i) {
    ASSERT_NEAR(server.params()[i], p[i], 1e-5) << "i=" << i;
    ASSERT_NEAR(server.square_avg()[i], g[i], 1e-5) << "i=" << i;
  }
  std::vector<float> copy(n);
  server.Sync(copy.data());
  for (size_t i = 0; i < n; ++i) ASSERT_EQ(copy[i], server.params()[i]);
}

INSTANTIATE_TEST_SUITE_P(Kernels, KernelTest, ::testing::Values(ApplyKernel::kVectorised, ApplyKernel::kAtomicRef),
                         [](const auto& info) {
                           return info.param == ApplyKernel::kVectorised ? std::string("Vectorised")
                                                                         : std::string("AtomicRef");
                         });

// The blocked, prefetching kernel against the formula for sizes around its 16-float block
// and its 128-float prefetch distance (tails, sizes smaller than one block or than the
// prefetch distance), and against the unblocked kernel, which must agree bit for bit.
TEST(ApplyRacy, EverySizeMatchesTheFormulaAndTheKernelWithoutPrefetch) {
  Rng rng(11);
  for (const size_t n : {size_t{1}, size_t{15}, size_t{16}, size_t{17}, size_t{127}, size_t{128}, size_t{129},
                         size_t{1027}, size_t{5000}}) {
    SCOPED_TRACE(::testing::Message() << "n " << n);
    std::vector<float> p1(n), g1(n, 0.0f), d(n);
    for (auto& x : p1) x = static_cast<float>(rng.Normal());
    std::vector<float> p2 = p1, g2 = g1;
    std::vector<double> pr(p1.begin(), p1.end()), gr(n, 0.0);
    for (int step = 0; step < 3; ++step) {
      for (auto& x : d) x = static_cast<float>(rng.Normal());
      ApplyRacy(p1.data(), g1.data(), d.data(), n, 1e-2f, 0.99f, 0.1f);
      ApplyRacyNoPrefetch(p2.data(), g2.data(), d.data(), n, 1e-2f, 0.99f, 0.1f);
      ReferenceStep(pr, gr, d, 1e-2, 0.99, 0.1);
    }
    for (size_t i = 0; i < n; ++i) {
      ASSERT_NEAR(p1[i], pr[i], 1e-5) << "i=" << i;
      ASSERT_NEAR(g1[i], gr[i], 1e-5) << "i=" << i;
      ASSERT_EQ(p1[i], p2[i]) << "i=" << i;
      ASSERT_EQ(g1[i], g2[i]) << "i=" << i;
    }
  }
}

// 16 threads sync and apply at once (run under ThreadSanitizer by scripts/test.sh: the
// only races are in the kernels excluded by design; counters and everything else must be
// race-free). With equal gradients from every thread, every parameter must move in the
// same direction and the counters must be exact.
TEST(ParamServerConcurrency, SixteenThreadsApplyAndSync) {
  const size_t n = 4096;
  const int threads = 16, updates_per_thread = 200;
  std::vector<float> init(n, 1.0f);
  ParamServer server(n, {0.99f, 0.1f});
  server.Initialise(init.data());
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&server, n] {
      std::vector<float> local(n), grad(n, 0.5f);
      for (int u = 0; u < updates_per_thread; ++u) {
        server.Sync(local.data());
        server.Apply(grad.data(), 1e-3f);
        server.AddUpdate(5);
      }
    });
  }
  for (auto& th : pool) th.join();
  EXPECT_EQ(server.updates(), threads * updates_per_thread);
  EXPECT_EQ(server.global_steps(), int64_t{5} * threads * updates_per_thread);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_LT(server.params()[i], 1.0f) << i;
    ASSERT_TRUE(std::isfinite(server.params()[i])) << i;
  }
}

// 16 threads apply, sync and keep an average network at once (ACER's average policy
// network): also under ThreadSanitizer, also exact counters.
TEST(ParamServerConcurrency, SixteenThreadsWithAuxAverage) {
  const size_t n = 1024;
  const int threads = 16, updates_per_thread = 100;
  std::vector<float> init(n, 1.0f);
  ParamServer server(n, {0.99f, 0.1f});
  server.EnableAux({AuxOptions::Kind::kAverage, 0.9, 0, "average"});
  server.Initialise(init.data());
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&server, n] {
      std::vector<float> local(n), avg(n), grad(n, 0.5f);
      for (int u = 0; u < updates_per_thread; ++u) {
        server.Sync(local.data());
        server.SyncAux(avg.data());
        server.Apply(grad.data(), 1e-3f);
        const int64_t t = server.AddUpdate(5);
        server.UpdateAux(t - 5, t);
      }
    });
  }
  for (auto& th : pool) th.join();
  EXPECT_EQ(server.updates(), threads * updates_per_thread);
  for (size_t i = 0; i < n; ++i) {
    // the parameters only go down, so the average lags above them but stays below 1
    ASSERT_LT(server.params()[i], server.aux()[i]) << i;
    ASSERT_LT(server.aux()[i], 1.0f) << i;
  }
}

TEST(ParamServerAux, AverageFollowsFormula) {
  const size_t n = 37;
  std::vector<float> init(n);
  for (size_t i = 0; i < n; ++i) init[i] = 0.1f * static_cast<float>(i);
  ParamServer server(n, {0.99f, 0.1f});
  EXPECT_FALSE(server.has_aux());
  server.EnableAux({AuxOptions::Kind::kAverage, 0.75, 0, "average"});
  server.Initialise(init.data());
  std::vector<double> avg(init.begin(), init.end());
  std::vector<float> d(n);
  Rng rng(3);
  for (int step = 0; step < 4; ++step) {
    for (auto& x : d) x = static_cast<float>(rng.Normal());
    server.Apply(d.data(), 1e-2f);
    server.UpdateAux(step * 5, step * 5 + 5);
    for (size_t i = 0; i < n; ++i) avg[i] = 0.75 * avg[i] + 0.25 * server.params()[i];
  }
  std::vector<float> out(n);
  server.SyncAux(out.data());
  for (size_t i = 0; i < n; ++i) ASSERT_NEAR(out[i], avg[i], 1e-6) << i;
}

// 8 parameters, all 1, and a target copied every 100 steps
std::unique_ptr<ParamServer> TargetServer() {
  auto server = std::make_unique<ParamServer>(8, RmsPropOptions{0.99f, 0.1f});
  server->EnableAux({AuxOptions::Kind::kPeriodicCopy, 0.0, 100, "target"});
  const std::vector<float> init(8, 1.0f);
  server->Initialise(init.data());
  return server;
}

TEST(ParamServerAux, PeriodicCopyOnlyWhenTPassesAMultiple) {
  const auto owned = TargetServer();
  ParamServer& server = *owned;
  std::vector<float> d(server.size(), 1.0f), out(server.size());
  server.Apply(d.data(), 1e-2f);
  server.UpdateAux(90, 99);  // T stays below 100: the target keeps the initial values
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], 1.0f);
  server.UpdateAux(99, 104);  // passes 100: copied
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], server.params()[0]);
  EXPECT_LT(out[0], 1.0f);
  const float copied = out[0];
  server.Apply(d.data(), 1e-2f);
  server.UpdateAux(104, 199);  // stays below 200: no copy
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], copied);
  server.UpdateAux(199, 230);
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], server.params()[0]);
}

// Two workers in the order the runtime calls the server: worker 0 applies updates, worker 1
// is still filling its replay and only adds steps (as does a skipped non-finite update).
// Worker 1's steps pass T = 100; the copy is due then, not a period later.
TEST(ParamServerAux, PeriodicCopyWhenStepsWithoutAnUpdatePassTheMultiple) {
  const auto owned = TargetServer();
  ParamServer& server = *owned;
  std::vector<float> d(server.size(), 1.0f), out(server.size());
  for (int k = 0; k < 9; ++k) {  // worker 0: T 0 -> 90, theta moves, no multiple passed
    const int64_t t = server.AddUpdate(10);
    server.Apply(d.data(), 1e-2f);
    server.UpdateAux(t - 10, t);
  }
  server.SyncAux(out.data());
  ASSERT_EQ(out[0], 1.0f);
  EXPECT_EQ(server.AddSteps(20), 110);  // worker 1's warm-up steps pass 100
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], server.params()[0]);
  EXPECT_LT(out[0], 1.0f);
  // the next update, at T 110 -> 120, passes no multiple: the target stays where it was
  const float copied = out[0];
  const int64_t t = server.AddUpdate(10);
  server.Apply(d.data(), 1e-2f);
  server.UpdateAux(t - 10, t);
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], copied);
  EXPECT_NE(server.params()[0], copied);
}

// AddSteps leaves an averaged auxiliary vector alone: it averages after applied updates only.
TEST(ParamServerAux, AddStepsDoesNotAverage) {
  const size_t n = 4;
  std::vector<float> init(n, 1.0f), out(n);
  ParamServer server(n, {0.99f, 0.1f});
  server.EnableAux({AuxOptions::Kind::kAverage, 0.5, 0, "average"});
  server.Initialise(init.data());
  server.params()[0] = 3.0f;
  server.AddSteps(1000);
  server.SyncAux(out.data());
  EXPECT_EQ(out[0], 1.0f);
}

TEST(LrSchedule, ConstantAndLinear) {
  LrSchedule c(LrSchedule::Kind::kConstant, 1e-3, 0);
  EXPECT_FLOAT_EQ(c.At(0), 1e-3f);
  EXPECT_FLOAT_EQ(c.At(1'000'000), 1e-3f);
  LrSchedule l(LrSchedule::Kind::kLinear, 1e-3, 1000);
  EXPECT_FLOAT_EQ(l.At(0), 1e-3f);
  EXPECT_FLOAT_EQ(l.At(250), 0.75e-3f);
  EXPECT_FLOAT_EQ(l.At(1000), 0.0f);
  EXPECT_FLOAT_EQ(l.At(5000), 0.0f);  // past the horizon: stays at 0, never negative
  EXPECT_THROW(LrSchedule(LrSchedule::Kind::kLinear, 1e-3, 0), InputError);
  EXPECT_THROW(LrSchedule::Parse("cosine"), InputError);
}

// optim.lr_warmup_steps: the rate rises linearly from 0, times the schedule's own value.
TEST(LrSchedule, WarmupRisesLinearlyThenFollowsTheSchedule) {
  LrSchedule c(LrSchedule::Kind::kConstant, 1e-3, 0, 100);
  EXPECT_FLOAT_EQ(c.At(0), 0.0f);
  EXPECT_FLOAT_EQ(c.At(25), 0.25e-3f);
  EXPECT_FLOAT_EQ(c.At(99), 0.99e-3f);
  EXPECT_FLOAT_EQ(c.At(100), 1e-3f);
  EXPECT_FLOAT_EQ(c.At(10'000), 1e-3f);
  LrSchedule l(LrSchedule::Kind::kLinear, 1e-3, 1000, 200);
  EXPECT_FLOAT_EQ(l.At(100), 1e-3f * 0.9f * 0.5f);  // annealed by 10%, half warmed up
  EXPECT_FLOAT_EQ(l.At(200), 0.8e-3f);
  EXPECT_FLOAT_EQ(l.At(500), 0.5e-3f);
  EXPECT_THROW(LrSchedule(LrSchedule::Kind::kConstant, 1e-3, 0, -1), InputError);
}

TEST(ClipByGlobalNorm, ScalesOnlyAboveThreshold) {
  std::vector<float> g = {3.0f, 4.0f};  // norm 5
  EXPECT_FLOAT_EQ(ClipByGlobalNorm(g.data(), 2, 10.0f), 5.0f);
  EXPECT_FLOAT_EQ(g[0], 3.0f);
  EXPECT_FLOAT_EQ(ClipByGlobalNorm(g.data(), 2, 1.0f), 5.0f);
  EXPECT_NEAR(g[0], 0.6f, 1e-6);
  EXPECT_NEAR(g[1], 0.8f, 1e-6);
  std::vector<float> bad = {1.0f, NAN};
  EXPECT_FALSE(std::isfinite(ClipByGlobalNorm(bad.data(), 2, 1.0f)));
}

}  // namespace
}  // namespace asyncrl::optim
