// The byte layout of Env::SaveState, shared by every env and wrapper.
//
//   u32  magic "ARLS"
//   str  layer name (u64 length + bytes): the env id, or e.g. "TimeLimit(CartPole-v1)"
//   u32  format version of that layer
//   u64  payload size
//   ...  payload (the layer's own fields; a wrapper nests its inner env's state as a blob)
//
// OpenState checks all four header fields against what the restoring env expects, so
// restoring another env's bytes, an older format or a cut-off buffer throws InputError
// naming the mismatch.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {

inline constexpr uint32_t kStateMagic = 0x534c5241;  // "ARLS" in little-endian bytes

// Writes a state header and keeps the writer for the payload; Finish patches the
// payload size and returns the bytes.
class StateWriter {
 public:
  StateWriter(std::string_view name, uint32_t version);
  ByteWriter& payload() { return writer_; }
  std::vector<uint8_t> Finish();

 private:
  ByteWriter writer_;
  std::size_t size_offset_ = 0;
};

// Reads and checks the header of `bytes` (name, version, payload size = the rest) and
// returns a reader positioned at the payload. Throws InputError on any mismatch.
ByteReader OpenState(std::span<const uint8_t> bytes, std::string_view name, uint32_t version);

// The four state words of an Rng; ReadRng rejects the all-zero state xoshiro cannot leave.
void WriteRng(ByteWriter& w, const Rng& rng);
void WriteRngState(ByteWriter& w, const Rng::State& state);
Rng::State ReadRng(ByteReader& r);

// A state restored by replaying its episode (the Box2D envs: a world cannot be serialised,
// its episode can). An action is N floats (continuous) or an index kept in its first float
// (discrete). Written and read in this order: whether an episode was started, the RNG at
// its start, u64 n and the n actions (N f32 each, or one u8 index), the current RNG,
// needs_reset.
template <std::size_t N>
struct EpisodeLog {
  bool started = false;
  Rng::State start{};
  std::vector<std::array<float, N>> actions;
  Rng::State current{};
  bool needs_reset = true;
};

template <std::size_t N>
void WriteEpisodeLog(ByteWriter& w, bool continuous, bool started, const Rng::State& start,
                     const std::vector<std::array<float, N>>& actions, const Rng::State& current, bool needs_reset) {
  w.WriteBool(started);
  WriteRngState(w, start);
  w.WriteU64(actions.size());
  for (const std::array<float, N>& a : actions) {
    if (continuous) {
      for (float v : a) w.WriteF32(v);
    } else {
      w.WriteU8(static_cast<uint8_t>(a[0]));
    }
  }
  WriteRngState(w, current);
  w.WriteBool(needs_reset);
}

// Reads what WriteEpisodeLog wrote; fails (InputError) on a count the bytes cannot hold,
// actions logged without a started episode, a non-finite action or an index outside
// 0..num_actions-1.
template <std::size_t N>
EpisodeLog<N> ReadEpisodeLog(ByteReader& r, bool continuous, int num_actions) {
  EpisodeLog<N> log;
  log.started = r.ReadBool();
  log.start = ReadRng(r);
  const uint64_t n = r.ReadU64();
  const std::size_t action_bytes = continuous ? 4 * N : 1;
  if (n > r.remaining() / action_bytes) r.Fail(Format("action count ", n, " exceeds the bytes left"));
  if (!log.started && n != 0) r.Fail(Format("no episode was started but ", n, " actions are logged"));
  log.actions.resize(static_cast<std::size_t>(n));
  for (uint64_t i = 0; i < n; ++i) {
    std::array<float, N>& a = log.actions[i];
    a.fill(0.0f);
    if (continuous) {
      for (float& v : a) {
        v = r.ReadF32();
        if (!std::isfinite(v)) r.Fail(Format("action ", i, " is not finite"));
      }
    } else {
      const uint8_t index = r.ReadU8();
      if (index >= num_actions) r.Fail(Format("action ", i, " is ", int{index}, ", outside 0..", num_actions - 1));
      a[0] = index;
    }
  }
  log.current = ReadRng(r);
  log.needs_reset = r.ReadBool();
  return log;
}

}  // namespace asyncrl::env
