// The part of a worker's checkpoint state that every algorithm has, written and read in
// one place: a version word, the worker's RNG, its env's state, the current observation
// and the running episode (return, length). Each algorithm appends its own fields after
// it (A3C: the LSTM state, ACER: its replay, DQN: exploration and its replay).
//
// Layout: u32 version, 4 u64 RNG state, blob env state (Env::SaveState),
// u64 n + n f32 observation, f64 episode return, i64 episode length.
#pragma once

#include <cstdint>
#include <span>

#include "asyncrl/env/env.h"
#include "asyncrl/nn/model.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::algo {

// u64 n + n f32.
void WriteVector(ByteWriter& w, const nn::Vector& v);
// Reads what WriteVector wrote into v, which must already have the size; a different
// size fails the reader naming `what`.
void ReadVectorInto(ByteReader& r, nn::Vector& v, const char* what);

struct EpisodeState {
  uint32_t version = 0;  // the state's format version, as read
  Rng::State rng{};
  std::span<const uint8_t> env_state;  // views the reader's bytes
  nn::Vector obs;
  double episode_return = 0.0;
  int64_t episode_length = 0;
};

void WriteEpisodeState(ByteWriter& w, uint32_t version, const Rng& rng, const env::Env& env, const nn::Vector& obs,
                       double episode_return, int64_t episode_length);

// Reads and checks (version, observation size, a non-negative length) without changing
// anything: the caller decodes its own fields, then changes the worker. `algo` names the
// worker in error messages ("a3c", "acer", "dqn"). Versions from oldest to version are
// accepted (oldest 0: only version); the caller reads the fields of the one it got.
EpisodeState ReadEpisodeState(ByteReader& r, const char* algo, uint32_t version, int obs_size, uint32_t oldest = 0);

}  // namespace asyncrl::algo
