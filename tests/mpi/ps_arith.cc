// The parameter-server arithmetic of a multi-rank job against a single-process reference
// (issue 21): run under `mpirun -np R` (R >= 2). Every rank applies a fixed sequence of
// gradients to its own ParamServer with the shared-RMSProp kernel; after each round the
// followers exchange with rank 0 in rank order through runtime::Comm's deterministic test
// mode (the real messages, deltas, rebase and counters). Rank 0 then replays the whole job
// in one process with plain loops: the global parameters, each follower's local
// parameters and the global counters must be bit-for-bit the same. Exit 0: equal; 1: not.
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/optim/param_server.h"
#include "asyncrl/runtime/distributed.h"
#include "asyncrl/runtime/run_state.h"

namespace {

constexpr size_t kParams = 1000;
constexpr int kRounds = 12;
constexpr int kStepsPerUpdate = 5;
constexpr float kLr = 1e-2f;

// gradient j of round k on rank r: a fixed pseudo-random vector, different per (r, k, j)
void Gradient(int r, int k, int j, std::vector<float>& g) {
  for (size_t i = 0; i < g.size(); ++i) {
    g[i] = static_cast<float>(std::sin(0.37 * static_cast<double>(i) + 1.3 * r + 0.71 * k + 0.19 * j));
  }
}
int UpdatesOf(int r, int k) { return 1 + (r + k) % 3; }  // ranks apply different numbers of updates

}  // namespace

int main(int argc, char** argv) {
  using namespace asyncrl;
  runtime::InitWorld(&argc, &argv);
  const runtime::World& world = runtime::TheWorld();
  if (world.size < 2) {
    std::fprintf(stderr, "ps_arith: run me under mpirun -np R with R >= 2\n");
    return 2;
  }
  io::Config config;
  config.runtime.threads = 1;
  config.mpi.peer_timeout_s = 30;
  runtime::RunState state(config, kParams, 0.0);
  std::vector<float> theta0(kParams);
  for (size_t i = 0; i < kParams; ++i) theta0[i] = 0.01f * static_cast<float>(i % 97) - 0.3f;
  state.server.Initialise(theta0.data());
  runtime::Comm comm(
      config, state, world, [](bool, int64_t, runtime::Sections*) {}, [] { return runtime::IntervalStats{}; });
  bool ok = true;
  auto serve_all = [&] {
    for (int r = 1; r < world.size; ++r) ok = comm.ServeOne(r, 30.0) && ok;
  };
  if (world.rank == 0) serve_all();
  comm.StartManual();
  std::vector<float> g(kParams);
  for (int k = 0; k < kRounds; ++k) {
    for (int j = 0; j < UpdatesOf(world.rank, k); ++j) {
      Gradient(world.rank, k, j, g);
      state.server.AddUpdate(kStepsPerUpdate);
      state.server.Apply(g.data(), kLr);
    }
    if (world.rank == 0) {
      serve_all();
    } else {
      ok = comm.ExchangeNow() && ok;
    }
  }
  // every follower's local parameters to rank 0
  std::vector<float> mine(state.server.params(), state.server.params() + kParams);
  std::vector<float> all(world.rank == 0 ? kParams * static_cast<size_t>(world.size) : 0);
  MPI_Gather(mine.data(), static_cast<int>(kParams), MPI_FLOAT, all.data(), static_cast<int>(kParams), MPI_FLOAT, 0,
             MPI_COMM_WORLD);
  int failed = ok ? 0 : 1;
  if (world.rank == 0) {
    // the reference: R parameter vectors and RMSProp statistics in one process, plain loops
    const int R = world.size;
    std::vector<std::vector<float>> local(R, theta0), sq(R, std::vector<float>(kParams, 0.0f)), base(R, theta0);
    std::vector<float>& global = local[0];
    int64_t steps = 0, updates = 0;
    const float decay = config.optim.rms_decay, eps = config.optim.rms_eps;
    for (int k = 0; k < kRounds; ++k) {
      for (int r = 0; r < R; ++r) {
        for (int j = 0; j < UpdatesOf(r, k); ++j) {
          Gradient(r, k, j, g);
          for (size_t i = 0; i < kParams; ++i) {
            const float gi = decay * sq[r][i] + (1.0f - decay) * g[i] * g[i];
            sq[r][i] = gi;
            local[r][i] -= kLr * g[i] / std::sqrt(gi + eps);
          }
          steps += kStepsPerUpdate;
          ++updates;
        }
      }
      for (int r = 1; r < R; ++r) {
        std::vector<float> snap = local[r];
        for (size_t i = 0; i < kParams; ++i) global[i] += snap[i] - base[r][i];
        for (size_t i = 0; i < kParams; ++i) local[r][i] = global[i] + (local[r][i] - snap[i]);
        base[r] = global;
      }
    }
    size_t differ = 0;
    for (size_t i = 0; i < kParams; ++i) differ += std::memcmp(&global[i], &state.server.params()[i], 4) != 0;
    std::printf("ps_arith: %d ranks, %d rounds: global parameters %s the reference (%zu of %zu differ)\n", R, kRounds,
                differ == 0 ? "equal" : "DIFFER from", differ, kParams);
    failed |= differ != 0;
    for (int r = 1; r < R; ++r) {
      size_t d = 0;
      for (size_t i = 0; i < kParams; ++i) d += std::memcmp(&local[r][i], &all[r * kParams + i], 4) != 0;
      std::printf("ps_arith: rank %d's local parameters %s the reference (%zu differ)\n", r,
                  d == 0 ? "equal" : "DIFFER from", d);
      failed |= d != 0;
    }
    std::printf("ps_arith: global steps %lld (reference %lld), updates %lld (reference %lld)\n",
                static_cast<long long>(state.server.global_steps()), static_cast<long long>(steps),
                static_cast<long long>(state.server.updates()), static_cast<long long>(updates));
    failed |= state.server.global_steps() != steps || state.server.updates() != updates;
  }
  MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
  runtime::MarkSessionEnded();
  runtime::FinalizeWorld(failed);
  return failed;
}
