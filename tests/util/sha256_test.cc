#include "asyncrl/util/sha256.h"

#include <gtest/gtest.h>

#include <string>

namespace asyncrl {
namespace {

// test vectors of FIPS 180-4 / NIST CAVP
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(Sha256::Hex("", 0), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256::Hex("abc", 3), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two_blocks = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(Sha256::Hex(two_blocks.data(), two_blocks.size()),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  const std::string million(1'000'000, 'a');
  EXPECT_EQ(Sha256::Hex(million.data(), million.size()),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalEqualsOneShot) {
  const std::string text = "the quick brown fox jumps over the lazy dog, many times over and over";
  Sha256 sha;
  for (char c : text) sha.Update(&c, 1);
  const auto digest = sha.Finish();
  Sha256 one;
  one.Update(text.data(), text.size());
  EXPECT_EQ(digest, one.Finish());
}

}  // namespace
}  // namespace asyncrl
