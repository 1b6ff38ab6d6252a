#include "asyncrl/optim/bench.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>
#include <utility>
#include <vector>

#include "asyncrl/optim/param_server.h"
#include "asyncrl/util/aligned.h"

namespace asyncrl::optim {
namespace {

using Clock = std::chrono::steady_clock;

// Runs body(thread_index) in `threads` threads until `seconds` pass; returns calls/s summed.
template <typename Body>
double Throughput(int threads, double seconds, Body body) {
  std::atomic<bool> go{false}, stop{false};
  std::atomic<int64_t> calls{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
      int64_t n = 0;
      while (!stop.load(std::memory_order_relaxed)) {
        body(t);
        ++n;
      }
      calls.fetch_add(n);
    });
  }
  const auto start = Clock::now();
  go.store(true, std::memory_order_release);
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop.store(true);
  for (auto& th : pool) th.join();
  const double dt = std::chrono::duration<double>(Clock::now() - start).count();
  return static_cast<double>(calls.load()) / dt;
}

}  // namespace

void RunApplyBenchmark(std::ostream& out, double seconds) {
  const size_t n = kNatureCnnParams;
  const unsigned cores = std::thread::hardware_concurrency();
  char line[256];
  std::snprintf(line, sizeof line, "shared RMSProp apply, %zu params (nature_cnn), %u hardware threads\n", n, cores);
  out << line;

  // memcpy bandwidth of one thread over the same size (read n floats + write n floats)
  auto src = MakeAlignedFloats(n);
  auto dst = MakeAlignedFloats(n);
  const double copies = Throughput(1, seconds, [&](int) { std::memcpy(dst.get(), src.get(), n * sizeof(float)); });
  const double memcpy_gbs = copies * 2.0 * n * sizeof(float) / 1e9;
  std::snprintf(line, sizeof line, "memcpy 1 thread: %.2f GB/s (%.1f M floats/s copied)\n", memcpy_gbs, copies * n / 1e6);
  out << line;

  out << "kernel                       threads  Mparams/s  GB/s(5 streams)  vs memcpy\n";
  for (ApplyKernel kernel : {ApplyKernel::kVectorised, ApplyKernel::kAtomicRef}) {
    for (int threads : {1, 2, 16}) {
      ParamServer server(n, {0.99f, 0.1f}, kernel);
      std::vector<AlignedFloats> grads;
      for (int t = 0; t < threads; ++t) {
        grads.push_back(MakeAlignedFloats(n));
        for (size_t i = 0; i < n; ++i) grads.back()[i] = 1e-3f * static_cast<float>((i * 7 + t) % 13);
      }
      const double applies = Throughput(threads, seconds, [&](int t) { server.Apply(grads[t].get(), 1e-4f); });
      const double params_per_s = applies * n;
      // an apply streams 5 floats per parameter: read p, g, d; write p, g
      const double gbs = params_per_s * 5.0 * sizeof(float) / 1e9;
      std::snprintf(line, sizeof line, "%-28s %7d  %9.1f  %15.2f  %8.2f\n", KernelName(kernel), threads,
                    params_per_s / 1e6, gbs, gbs / memcpy_gbs);
      out << line;
    }
  }
  out << "hot path: " << KernelName(ApplyKernel::kVectorised) << "\n";

  // A small vector, as A3C on CartPole updates it (the MLP of configs/cartpole_a3c.yaml):
  // each thread applies, then works on its own for ~10 us (a worker's rollout), so with 2
  // threads every apply finds the lines last written by the other core. The apply alone is
  // timed: moving the lines between the cores, with and without the kernel's write
  // prefetches.
  const size_t small = kCartPoleMlpParams;
  std::snprintf(line, sizeof line,
                "\nsmall vector, %zu params (cartpole_a3c's MLP), each apply after ~10 us of private work: "
                "ns per apply\n",
                small);
  out << line;
  out << "kernel                       threads  ns/apply\n";
  using Kernel = void (*)(float*, float*, const float*, size_t, float, float, float);
  const std::pair<const char*, Kernel> kernels[] = {{"vectorised, prefetch (hot)", &ApplyRacy},
                                                    {"vectorised, no prefetch", &ApplyRacyNoPrefetch}};
  for (int threads : {1, 2}) {
    for (const auto& [name, kernel] : kernels) {
      auto p = MakeAlignedFloats(small);
      auto g = MakeAlignedFloats(small);
      std::memset(p.get(), 0, small * sizeof(float));
      std::memset(g.get(), 0, small * sizeof(float));
      auto d = MakeAlignedFloats(small);
      for (size_t i = 0; i < small; ++i) d[i] = 1e-3f * static_cast<float>(i % 13);
      struct alignas(64) Tally {
        int64_t ns = 0, calls = 0;
      };
      std::vector<Tally> tally(static_cast<size_t>(threads));  // one line per thread: nothing shared
      Throughput(threads, seconds, [&](int t) {
        const auto t0 = Clock::now();
        kernel(p.get(), g.get(), d.get(), small, 1e-4f, 0.99f, 0.1f);
        const auto t1 = Clock::now();
        tally[static_cast<size_t>(t)].ns += std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
        ++tally[static_cast<size_t>(t)].calls;
        while (Clock::now() - t1 < std::chrono::microseconds(10)) {
        }
      });
      int64_t ns = 0, calls = 0;
      for (const Tally& x : tally) {
        ns += x.ns;
        calls += x.calls;
      }
      std::snprintf(line, sizeof line, "%-28s %7d  %8.1f\n", name, threads,
                    static_cast<double>(ns) / static_cast<double>(std::max<int64_t>(calls, 1)));
      out << line;
    }
  }
}

}  // namespace asyncrl::optim
