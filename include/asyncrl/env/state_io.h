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

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "asyncrl/util/byte_io.h"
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
Rng::State ReadRng(ByteReader& r);

}  // namespace asyncrl::env
