// The nn benchmark of `asyncrl bench nn`: single-threaded forward and forward+backward
// timings of the standard models, against the speed of a plain Eigen SGEMM.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "asyncrl/nn/model.h"

namespace asyncrl::nn {

struct NnBenchCase {
  std::string name;  // "nature_cnn", "a3c_cnn", "mlp"
  ModelSpec spec;
  Shape obs_shape;
  int num_actions = 0;
  int batch = 0;
};

// nature_cnn (4x84x84, 6 actions, policy_value) at batch 5, 20, 32; a3c_cnn at 5, 20;
// mlp 4-128-128-2 at 1, 5.
std::vector<NnBenchCase> NnBenchCases();

struct NnTiming {
  double seconds_per_iter = 0.0;
  double flops_per_iter = 0.0;  // counted: Model::ForwardFlops (+ BackwardFlops)
  double gflops() const { return flops_per_iter / seconds_per_iter * 1e-9; }
};

struct NnCaseTimings {
  NnTiming forward, forward_backward;
};

// Times Forward and Forward + Backward of one case: about min_seconds of calls each, in
// 10 slices after a warm-up; the fastest slice counts (load from other processes only
// ever adds time).
NnCaseTimings TimeNnCase(const NnBenchCase& c, double min_seconds);

// The last line of RunNnBenchmark, without the newline:
//   "nature_cnn fwd+bwd batch 32: <X> GFLOP/s = <R> of SGEMM" (X %.1f, R %.2f)
std::string RatioLine(double nature_gflops, double sgemm_gflops);

// Prints the table (case, batch, ms/iter and GFLOP/s of fwd and fwd+bwd), the SGEMM
// speed, and as its last line
//   nature_cnn fwd+bwd batch 32: <X> GFLOP/s = <R> of SGEMM
void RunNnBenchmark(std::ostream& out, double min_seconds_per_case = 0.5);

}  // namespace asyncrl::nn
