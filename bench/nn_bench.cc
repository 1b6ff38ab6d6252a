// Google Benchmark version of `asyncrl bench nn`: the same cases (nn/bench.h), forward
// and forward+backward, with counted GFLOP/s, and the 512^3 SGEMM they are compared to.
#include <benchmark/benchmark.h>

#include "asyncrl/nn/bench.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/util/rng.h"

namespace {

using asyncrl::Rng;
using asyncrl::nn::Matrix;
using asyncrl::nn::Model;
using asyncrl::nn::NnBenchCase;
using asyncrl::nn::NnBenchCases;

Matrix Random(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(-1, 1));
  return m;
}

void Run(benchmark::State& state, bool backward) {
  const NnBenchCase c = NnBenchCases().at(static_cast<size_t>(state.range(0)));
  Model model(c.spec, c.obs_shape, c.num_actions);
  model.Init(1);
  Rng rng(2);
  const Matrix obs = Random(c.obs_shape.Size(), c.batch, rng);
  const Matrix grad = Random(model.output_rows(), c.batch, rng);
  // warm-up: the first pass sizes the scratch buffers and packing space
  model.Forward(obs);
  if (backward) model.Backward(grad);
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.Forward(obs).data());
    if (backward) model.Backward(grad);
    benchmark::ClobberMemory();
  }
  const double flops = model.ForwardFlops(c.batch) + (backward ? model.BackwardFlops(c.batch) : 0.0);
  state.counters["GFLOP"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(c.name + " batch " + std::to_string(c.batch));
}

void NnForward(benchmark::State& state) { Run(state, false); }
void NnForwardBackward(benchmark::State& state) { Run(state, true); }

void Sgemm(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Rng rng(3);
  const Matrix a = Random(n, n, rng), b = Random(n, n, rng);
  Matrix c(n, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOP"] =
      benchmark::Counter(2.0 * n * n * static_cast<double>(n) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

const int num_cases = static_cast<int>(NnBenchCases().size());

}  // namespace

BENCHMARK(NnForward)->DenseRange(0, num_cases - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(NnForwardBackward)->DenseRange(0, num_cases - 1)->Unit(benchmark::kMillisecond);
BENCHMARK(Sgemm)->Arg(512)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
