#include "asyncrl/util/byte_io.h"

#include "asyncrl/util/error.h"

namespace asyncrl {

void ByteWriter::PatchU64(std::size_t offset, uint64_t v) {
  ASYNCRL_CHECK(offset + 8 <= bytes_.size(), "patch at ", offset, " of ", bytes_.size(), " bytes");
  for (int i = 0; i < 8; ++i) bytes_[offset + i] = static_cast<uint8_t>(v >> (8 * i));
}

bool ByteReader::ReadBool() {
  const uint8_t b = ReadU8();
  if (b > 1) {
    offset_ -= 1;
    Fail(Format("expected a bool (0 or 1), found ", static_cast<int>(b)));
  }
  return b == 1;
}

std::string ByteReader::ReadString() {
  const std::span<const uint8_t> b = ReadBlob();
  return std::string(b.begin(), b.end());
}

std::span<const uint8_t> ByteReader::ReadBlob() {
  const uint64_t n = ReadU64();
  if (n > remaining()) {
    offset_ -= 8;
    Fail(Format("length field says ", n, " bytes follow, only ", remaining() - 8, " left"));
  }
  return ReadRaw(static_cast<std::size_t>(n));
}

std::span<const uint8_t> ByteReader::ReadRaw(std::size_t n) {
  Need(n);
  const std::span<const uint8_t> out = bytes_.subspan(offset_, n);
  offset_ += n;
  return out;
}

void ByteReader::ExpectEnd() const {
  if (remaining() != 0) Fail(Format(remaining(), " unexpected trailing bytes"));
}

void ByteReader::Fail(const std::string& problem) const {
  throw InputError(Format(what_, ": ", problem, " (at byte ", offset_, " of ", bytes_.size(), ")"));
}

void ByteReader::FailTruncated(std::size_t n) const {
  Fail(Format("truncated: need ", n, " more bytes, ", remaining(), " left"));
}

}  // namespace asyncrl
