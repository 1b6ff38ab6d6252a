#include "asyncrl/util/crc32.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "asyncrl/util/rng.h"

namespace asyncrl {
namespace {

TEST(Crc32, KnownValues) {
  // the standard check value of CRC-32/ISO-HDLC
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
  const std::string fox = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32(fox.data(), fox.size()), 0x414FA339u);
}

TEST(Crc32, ContinuesAcrossPieces) {
  const std::string s = "checkpoint sections are checked piece by piece";
  const uint32_t whole = Crc32(s.data(), s.size());
  const uint32_t first = Crc32(s.data(), 10);
  EXPECT_EQ(Crc32(s.data() + 10, s.size() - 10, first), whole);
}

// The CRC the checkpoint format specifies, bit by bit, as asyncrl computed it before it
// used zlib's: every checkpoint written then must still verify.
uint32_t BitwiseCrc32(const uint8_t* p, size_t n, uint32_t crc) {
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  return ~crc;
}

TEST(Crc32, EqualsTheBitwiseDefinitionOnEveryLengthAndAlignment) {
  Rng rng(17);
  std::vector<uint8_t> data(70000);
  for (auto& b : data) b = static_cast<uint8_t>(rng.Below(256));
  // short lengths and odd offsets (zlib's kernel works in words), then long runs
  for (size_t offset = 0; offset < 9; ++offset) {
    for (size_t n = 0; n < 300; ++n) {
      ASSERT_EQ(Crc32(data.data() + offset, n), BitwiseCrc32(data.data() + offset, n, 0)) << offset << " " << n;
    }
  }
  for (size_t n : {4095, 4096, 65536, 69991}) {
    const uint32_t seed = static_cast<uint32_t>(rng.Below(1u << 31));
    EXPECT_EQ(Crc32(data.data() + 3, n, seed), BitwiseCrc32(data.data() + 3, n, seed)) << n;
  }
}

TEST(Crc32, DetectsOneFlippedBit) {
  std::string s(1000, 'x');
  const uint32_t before = Crc32(s.data(), s.size());
  s[500] ^= 0x04;
  EXPECT_NE(Crc32(s.data(), s.size()), before);
}

}  // namespace
}  // namespace asyncrl
