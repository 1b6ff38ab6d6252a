#include "asyncrl/nn/bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "asyncrl/util/rng.h"

namespace asyncrl::nn {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

Matrix Random(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(-1, 1));
  return m;
}

// Calls per timed slice of about slice_seconds, from one timed call (after a warm-up
// call that sizes the scratch buffers).
template <typename F>
long CallsPerSlice(F& f, double slice_seconds) {
  f();
  const auto t0 = Clock::now();
  f();
  const double once = std::max(Seconds(Clock::now() - t0), 1e-9);
  return std::max(1L, static_cast<long>(slice_seconds / once));
}

template <typename F>
double TimeSlice(F& f, long calls) {
  const auto start = Clock::now();
  for (long i = 0; i < calls; ++i) f();
  return Seconds(Clock::now() - start) / static_cast<double>(calls);
}

constexpr int kSlices = 10;

// Seconds per call of f: f runs for about min_seconds in kSlices timed slices, and the
// fastest slice counts, since load from other processes only ever adds time.
template <typename F>
double TimeLoop(F&& f, double min_seconds) {
  const long calls = CallsPerSlice(f, min_seconds / kSlices);
  double best = 1e300;
  for (int i = 0; i < kSlices; ++i) best = std::min(best, TimeSlice(f, calls));
  return best;
}

}  // namespace

std::vector<NnBenchCase> NnBenchCases() {
  ModelSpec nature;
  nature.torso = "nature_cnn";
  ModelSpec a3c;
  a3c.torso = "a3c_cnn";
  ModelSpec mlp;
  mlp.hidden = {128, 128};
  const Shape atari{{4, 84, 84}};
  std::vector<NnBenchCase> cases;
  for (int b : {5, 20, 32}) cases.push_back({"nature_cnn", nature, atari, 6, b});
  for (int b : {5, 20}) cases.push_back({"a3c_cnn", a3c, atari, 6, b});
  for (int b : {1, 5}) cases.push_back({"mlp", mlp, Shape{{4}}, 2, b});
  return cases;
}

NnCaseTimings TimeNnCase(const NnBenchCase& c, double min_seconds) {
  Model model(c.spec, c.obs_shape, c.num_actions);
  model.Init(1);
  Rng rng(2);
  const Matrix obs = Random(c.obs_shape.Size(), c.batch, rng);
  const Matrix grad = Random(model.output_rows(), c.batch, rng);
  NnCaseTimings t;
  t.forward.flops_per_iter = model.ForwardFlops(c.batch);
  t.forward.seconds_per_iter = TimeLoop([&] { model.Forward(obs); }, min_seconds);
  t.forward_backward.flops_per_iter = model.ForwardFlops(c.batch) + model.BackwardFlops(c.batch);
  t.forward_backward.seconds_per_iter = TimeLoop(
      [&] {
        model.Forward(obs);
        model.Backward(grad);
      },
      min_seconds);
  return t;
}

std::string RatioLine(double nature_gflops, double sgemm_gflops) {
  char line[128];
  std::snprintf(line, sizeof line, "nature_cnn fwd+bwd batch 32: %.1f GFLOP/s = %.2f of SGEMM", nature_gflops,
                nature_gflops / sgemm_gflops);
  return line;
}

void RunNnBenchmark(std::ostream& out, double min_seconds_per_case) {
  char line[160];
  out << "nn benchmark: single thread, Eigen " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
      << EIGEN_MINOR_VERSION << " (" << Eigen::SimdInstructionSetsInUse() << "); ms/iter: fastest of " << kSlices
      << " slices; GFLOP/s: counted flops (Model::ForwardFlops, BackwardFlops)\n";
  std::snprintf(line, sizeof line, "%-12s %5s %12s %12s %16s %16s\n", "case", "batch", "fwd ms/iter", "fwd GFLOP/s",
                "fwd+bwd ms/iter", "fwd+bwd GFLOP/s");
  out << line;
  for (const NnBenchCase& c : NnBenchCases()) {
    const NnCaseTimings t = TimeNnCase(c, min_seconds_per_case);
    const NnTiming& f = t.forward;
    const NnTiming& fb = t.forward_backward;
    std::snprintf(line, sizeof line, "%-12s %5d %12.3f %12.1f %16.3f %16.1f\n", c.name.c_str(), c.batch,
                  f.seconds_per_iter * 1e3, f.gflops(), fb.seconds_per_iter * 1e3, fb.gflops());
    out << line << std::flush;
  }

  // the ratio: nature_cnn fwd+bwd at batch 32 and a 512^3 SGEMM in alternating slices,
  // so that both see the same load on a shared machine
  NnBenchCase nature;
  for (const NnBenchCase& c : NnBenchCases())
    if (c.name == "nature_cnn" && c.batch == 32) nature = c;
  Model model(nature.spec, nature.obs_shape, nature.num_actions);
  model.Init(1);
  Rng rng(2);
  const Matrix obs = Random(nature.obs_shape.Size(), nature.batch, rng);
  const Matrix grad = Random(model.output_rows(), nature.batch, rng);
  auto step = [&] {
    model.Forward(obs);
    model.Backward(grad);
  };
  const int n = 512;
  const Matrix a = Random(n, n, rng), b = Random(n, n, rng);
  Matrix c(n, n);
  auto gemm = [&] { c.noalias() = a * b; };
  const long step_calls = CallsPerSlice(step, min_seconds_per_case / kSlices);
  const long gemm_calls = CallsPerSlice(gemm, min_seconds_per_case / kSlices);
  double best_step = 1e300, best_gemm = 1e300;
  for (int i = 0; i < kSlices; ++i) {
    best_step = std::min(best_step, TimeSlice(step, step_calls));
    best_gemm = std::min(best_gemm, TimeSlice(gemm, gemm_calls));
  }
  const double nature_gflops =
      (model.ForwardFlops(nature.batch) + model.BackwardFlops(nature.batch)) / best_step * 1e-9;
  const double sgemm_gflops = 2.0 * n * n * static_cast<double>(n) / best_gemm * 1e-9;
  std::snprintf(line, sizeof line,
                "sgemm 512x512x512 (Eigen, float): %.1f GFLOP/s; nature_cnn batch 32 in the "
                "same slices: %.3f ms/iter\n",
                sgemm_gflops, best_step * 1e3);
  out << line;
  out << RatioLine(nature_gflops, sgemm_gflops) << "\n" << std::flush;
}

}  // namespace asyncrl::nn
