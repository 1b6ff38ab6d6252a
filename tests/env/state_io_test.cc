#include "asyncrl/env/state_io.h"

#include <gtest/gtest.h>

#include "asyncrl/util/error.h"

namespace asyncrl::env {
namespace {

std::vector<uint8_t> Sample(std::string_view name = "Demo-v0", uint32_t version = 3) {
  StateWriter w(name, version);
  w.payload().WriteF64(1.25);
  w.payload().WriteBool(true);
  return w.Finish();
}

std::string MessageOf(std::span<const uint8_t> bytes, std::string_view name = "Demo-v0", uint32_t version = 3) {
  try {
    OpenState(bytes, name, version);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StateIo, RoundTrip) {
  const std::vector<uint8_t> bytes = Sample();
  // magic 4 + name 8+7 + version 4 + size 8 + payload 9
  EXPECT_EQ(bytes.size(), 4u + 15u + 4u + 8u + 9u);
  EXPECT_EQ(bytes[0], 'A');
  EXPECT_EQ(bytes[3], 'S');
  ByteReader r = OpenState(bytes, "Demo-v0", 3);
  EXPECT_EQ(r.ReadF64(), 1.25);
  EXPECT_TRUE(r.ReadBool());
  EXPECT_NO_THROW(r.ExpectEnd());
}

TEST(StateIo, MismatchesAreNamed) {
  const std::vector<uint8_t> bytes = Sample();
  EXPECT_NE(MessageOf(bytes, "Other-v1").find("a state of 'Demo-v0', this env is 'Other-v1'"), std::string::npos);
  EXPECT_NE(MessageOf(bytes, "Demo-v0", 4).find("format version 3, this build reads version 4"), std::string::npos);
  std::vector<uint8_t> shorter(bytes.begin(), bytes.end() - 1);
  EXPECT_NE(MessageOf(shorter).find("header says 9 payload bytes, 8 present"), std::string::npos);
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_NE(MessageOf(longer).find("header says 9 payload bytes, 10 present"), std::string::npos);
  std::vector<uint8_t> bad_magic = bytes;
  bad_magic[0] = 'X';
  EXPECT_NE(MessageOf(bad_magic).find("not an asyncrl env state"), std::string::npos);
  EXPECT_NE(MessageOf({}).find("too short"), std::string::npos);
  const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + 10);
  EXPECT_NE(MessageOf(cut).find("Demo-v0 state"), std::string::npos);
}

TEST(StateIo, RngRoundTripAndZeroRejected) {
  Rng rng(42);
  rng.NextU64();
  ByteWriter w;
  WriteRng(w, rng);
  ByteReader r(w.bytes(), "rng");
  EXPECT_EQ(ReadRng(r), rng.state());
  ByteWriter zero;
  for (int i = 0; i < 4; ++i) zero.WriteU64(0);
  ByteReader rz(zero.bytes(), "rng");
  EXPECT_THROW(ReadRng(rz), InputError);
}

}  // namespace
}  // namespace asyncrl::env
