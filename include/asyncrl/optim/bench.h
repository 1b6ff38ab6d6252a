// `asyncrl bench apply`: parameters applied per second by the shared-RMSProp kernels for
// 1, 2 and 16 concurrent threads on a nature_cnn-sized vector, against memcpy bandwidth
// measured in the same run; and ns per apply on a CartPole-sized vector for 1 and 2
// threads, with and without the kernel's write prefetches.
#pragma once

#include <ostream>

namespace asyncrl::optim {

// nature_cnn (4x84x84 input, 6 actions, policy + value head): 1,687,719 parameters.
constexpr size_t kNatureCnnParams = 1687719;
// configs/cartpole_a3c.yaml's MLP (4 -> 128 relu -> 2 policy + 1 value): 1,027 parameters.
constexpr size_t kCartPoleMlpParams = 1027;

void RunApplyBenchmark(std::ostream& out, double seconds_per_case = 0.5);

}  // namespace asyncrl::optim
