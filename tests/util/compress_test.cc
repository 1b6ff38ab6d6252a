#include "asyncrl/util/compress.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl {
namespace {

// bytes like a replay's frames: long runs of a few values, some noise
std::vector<uint8_t> FrameLike(size_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<uint8_t> b(n);
  for (size_t i = 0; i < n; ++i)
    b[i] = rng.Below(16) == 0 ? static_cast<uint8_t>(rng.Below(256)) : static_cast<uint8_t>((i / 97) % 5 * 40);
  return b;
}

std::string ErrorOf(Codec codec, std::span<const uint8_t> stored, uint64_t raw) {
  try {
    Decompress(codec, stored, raw, "sec");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class CompressCodec : public ::testing::TestWithParam<Codec> {};

TEST_P(CompressCodec, RoundTripsEmptySmallLargeAndIncompressible) {
  const Codec codec = GetParam();
  Rng rng(3);
  std::vector<uint8_t> noise(100000);
  for (auto& b : noise) b = static_cast<uint8_t>(rng.Below(256));
  for (const std::vector<uint8_t>& data : {std::vector<uint8_t>{}, std::vector<uint8_t>{7}, FrameLike(3 << 20, 1),
                                           noise, std::vector<uint8_t>(1 << 20, 0)}) {
    for (int threads : {1, 2}) {
      const std::vector<uint8_t> packed = Compress(codec, data, DefaultLevel(codec), threads);
      EXPECT_EQ(Decompress(codec, packed, data.size(), "x"), data) << CodecName(codec) << " " << data.size();
    }
  }
  if (codec != Codec::kRaw) {
    const std::vector<uint8_t> frames = FrameLike(3 << 20, 1);
    EXPECT_LT(Compress(codec, frames, 1).size() * 3, frames.size());  // frames shrink
  }
}

TEST_P(CompressCodec, RefusesEveryOtherLengthAndDamage) {
  const Codec codec = GetParam();
  if (codec == Codec::kRaw) GTEST_SKIP();
  const std::vector<uint8_t> data = FrameLike(200000, 2);
  const std::vector<uint8_t> packed = Compress(codec, data, 1);
  EXPECT_NE(ErrorOf(codec, packed, data.size() + 1), "");
  EXPECT_NE(ErrorOf(codec, packed, data.size() - 1), "");
  EXPECT_NE(ErrorOf(codec, packed, 0), "");
  // a length the codec cannot reach from these bytes is refused before allocating
  const std::string huge = ErrorOf(codec, packed, uint64_t{1} << 62);
  EXPECT_NE(huge.find("cannot hold"), std::string::npos) << huge;
  EXPECT_NE(ErrorOf(codec, std::span(packed).first(packed.size() - 1), data.size()), "");  // truncated
  std::vector<uint8_t> longer = packed;
  longer.push_back(0);
  EXPECT_NE(ErrorOf(codec, longer, data.size()), "");  // trailing bytes
  // a flipped bit in the middle: the stream's own checksum (or structure) catches it
  std::vector<uint8_t> flipped = packed;
  flipped[flipped.size() / 2] ^= 0x10;
  EXPECT_NE(ErrorOf(codec, flipped, data.size()), "");
  EXPECT_NE(ErrorOf(codec, std::vector<uint8_t>{}, 5), "");
}

INSTANTIATE_TEST_SUITE_P(All, CompressCodec, ::testing::Values(Codec::kRaw, Codec::kZstd, Codec::kZlib),
                         [](const auto& info) { return std::string(CodecName(info.param)); });

TEST(Compress, TheExpansionBoundAdmitsTheMostCompressibleInput) {
  // zeros are the best case of both codecs: their raw size must stay within the bound
  const std::vector<uint8_t> zeros(16 << 20, 0);
  for (Codec codec : {Codec::kZstd, Codec::kZlib}) {
    const std::vector<uint8_t> packed = Compress(codec, zeros, codec == Codec::kZlib ? 9 : 3);
    EXPECT_LE(zeros.size(), MaxDecompressedSize(codec, packed.size())) << CodecName(codec) << " " << packed.size();
    EXPECT_EQ(Decompress(codec, packed, zeros.size(), "zeros"), zeros);
  }
  EXPECT_EQ(MaxDecompressedSize(Codec::kRaw, 10), 10u);
}

}  // namespace
}  // namespace asyncrl
