// Random steps per second of the MinAtar games through the Game interface alone (no env
// wrapper): the sticky rule of spec 1.4 emulated (one U per step), a uniform full-set
// action, Act, and the observation zeroed and written (C x 10 x 10 floats); a Reset at each
// episode end is part of the count.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "asyncrl/env/minatar/game.h"

namespace {

using asyncrl::env::minatar::Game;
using asyncrl::env::minatar::Stream;

void RandomSteps(benchmark::State& state, std::unique_ptr<Game> (*make)()) {
  const std::unique_ptr<Game> game = make();
  Stream rng(1);
  std::mt19937 policy(2);
  std::vector<float> obs(static_cast<std::size_t>(game->channels()) * 100);
  int last = 0;
  game->Reset(rng);
  for (auto _ : state) {
    if (game->terminal()) game->Reset(rng);
    int a = static_cast<int>(policy() % 6);
    if (rng.Uniform() < 0.1) a = last;
    last = a;
    benchmark::DoNotOptimize(game->Act(a, rng));
    std::fill(obs.begin(), obs.end(), 0.0f);
    game->Observe(obs);
    benchmark::DoNotOptimize(obs.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(game->name());
}

BENCHMARK_CAPTURE(RandomSteps, Seaquest, asyncrl::env::minatar::MakeSeaquest);
BENCHMARK_CAPTURE(RandomSteps, SpaceInvaders, asyncrl::env::minatar::MakeSpaceInvaders);

}  // namespace

BENCHMARK_MAIN();
