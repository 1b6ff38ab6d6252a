#include "asyncrl/util/crc32.h"

#include <gtest/gtest.h>

#include <string>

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

TEST(Crc32, DetectsOneFlippedBit) {
  std::string s(1000, 'x');
  const uint32_t before = Crc32(s.data(), s.size());
  s[500] ^= 0x04;
  EXPECT_NE(Crc32(s.data(), s.size()), before);
}

}  // namespace
}  // namespace asyncrl
