#include "asyncrl/util/byte_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "asyncrl/util/error.h"

namespace asyncrl {
namespace {

TEST(ByteIo, RoundTripsEveryType) {
  ByteWriter w;
  w.WriteU8(0xab);
  w.WriteU32(0xdeadbeefu);
  w.WriteU64(0x0123456789abcdefULL);
  w.WriteI32(-7);
  w.WriteI64(std::numeric_limits<int64_t>::min());
  w.WriteF32(-1.5f);
  w.WriteF64(0.1);
  w.WriteF64(-std::numeric_limits<double>::infinity());
  w.WriteBool(true);
  w.WriteBool(false);
  w.WriteString("CartPole-v1");
  const std::vector<uint8_t> blob = {1, 2, 3};
  w.WriteBlob(blob);
  const std::vector<uint8_t> bytes = w.Take();
  EXPECT_EQ(w.size(), 0u);

  ByteReader r(bytes, "test bytes");
  EXPECT_EQ(r.ReadU8(), 0xab);
  EXPECT_EQ(r.ReadU32(), 0xdeadbeefu);
  EXPECT_EQ(r.ReadU64(), 0x0123456789abcdefULL);
  EXPECT_EQ(r.ReadI32(), -7);
  EXPECT_EQ(r.ReadI64(), std::numeric_limits<int64_t>::min());
  EXPECT_EQ(r.ReadF32(), -1.5f);
  EXPECT_EQ(r.ReadF64(), 0.1);
  EXPECT_EQ(r.ReadF64(), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(r.ReadBool());
  EXPECT_FALSE(r.ReadBool());
  EXPECT_EQ(r.ReadString(), "CartPole-v1");
  const auto b = r.ReadBlob();
  EXPECT_EQ(std::vector<uint8_t>(b.begin(), b.end()), blob);
  EXPECT_EQ(r.remaining(), 0u);
  EXPECT_NO_THROW(r.ExpectEnd());
}

TEST(ByteIo, LittleEndianLayout) {
  ByteWriter w;
  w.WriteU32(0x04030201u);
  w.WriteF64(1.0);  // 0x3ff0000000000000
  const std::vector<uint8_t> expected = {1, 2, 3, 4, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f};
  EXPECT_EQ(w.bytes(), expected);
}

TEST(ByteIo, PatchU64) {
  ByteWriter w;
  w.WriteU8(9);
  w.WriteU64(0);
  w.WriteU8(9);
  w.PatchU64(1, 0x1122334455667788ULL);
  ByteReader r(w.bytes(), "patched");
  EXPECT_EQ(r.ReadU8(), 9);
  EXPECT_EQ(r.ReadU64(), 0x1122334455667788ULL);
  EXPECT_THROW(w.PatchU64(3, 0), InternalError);
}

TEST(ByteIo, TruncatedThrowsNamingWhatAndOffset) {
  const std::vector<uint8_t> bytes = {1, 2, 3};
  ByteReader r(bytes, "checkpoint x.bin");
  EXPECT_EQ(r.ReadU8(), 1);
  try {
    r.ReadU32();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("checkpoint x.bin"), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at byte 1"), std::string::npos) << msg;
  }
}

TEST(ByteIo, BadLengthBadBoolAndTrailingBytesThrow) {
  ByteWriter w;
  w.WriteU64(1000);  // a length with nothing behind it
  ByteReader r1(w.bytes(), "blob");
  EXPECT_THROW(r1.ReadBlob(), InputError);

  const std::vector<uint8_t> two = {2};
  ByteReader r2(two, "flag");
  EXPECT_THROW(r2.ReadBool(), InputError);

  const std::vector<uint8_t> extra = {0, 0};
  ByteReader r3(extra, "extra");
  r3.ReadU8();
  EXPECT_THROW(r3.ExpectEnd(), InputError);
}

}  // namespace
}  // namespace asyncrl
