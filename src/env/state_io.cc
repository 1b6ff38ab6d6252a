#include "asyncrl/env/state_io.h"

#include <string>

#include "asyncrl/util/error.h"

namespace asyncrl::env {

StateWriter::StateWriter(std::string_view name, uint32_t version) : writer_(128) {
  writer_.WriteU32(kStateMagic);
  writer_.WriteString(name);
  writer_.WriteU32(version);
  size_offset_ = writer_.size();
  writer_.WriteU64(0);
}

std::vector<uint8_t> StateWriter::Finish() {
  writer_.PatchU64(size_offset_, writer_.size() - size_offset_ - 8);
  return writer_.Take();
}

ByteReader OpenState(std::span<const uint8_t> bytes, std::string_view name, uint32_t version) {
  ByteReader r(bytes, Format(name, " state"));
  if (bytes.size() < 4) r.Fail(Format("only ", bytes.size(), " bytes, too short for an env state"));
  const uint32_t magic = r.ReadU32();
  if (magic != kStateMagic) r.Fail("not an asyncrl env state (bad magic)");
  const std::string found = r.ReadString();
  if (found != name) {
    throw InputError(
        Format("cannot restore env state: the bytes are a state of '", found, "', this env is '", name, "'"));
  }
  const uint32_t found_version = r.ReadU32();
  if (found_version != version) {
    r.Fail(Format("format version ", found_version, ", this build reads version ", version));
  }
  const uint64_t size = r.ReadU64();
  if (size != r.remaining()) {
    r.Fail(Format("header says ", size, " payload bytes, ", r.remaining(), " present"));
  }
  return r;
}

void WriteRng(ByteWriter& w, const Rng& rng) { WriteRngState(w, rng.state()); }

void WriteRngState(ByteWriter& w, const Rng::State& state) {
  for (uint64_t word : state) w.WriteU64(word);
}

Rng::State ReadRng(ByteReader& r) {
  Rng::State s{};
  for (uint64_t& word : s) word = r.ReadU64();
  if (s[0] == 0 && s[1] == 0 && s[2] == 0 && s[3] == 0) r.Fail("RNG state is all zero");
  return s;
}

}  // namespace asyncrl::env
