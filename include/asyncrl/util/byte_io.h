// Little-endian binary encoding for saved state: env states, checkpoints.
//
// ByteWriter appends fixed-width little-endian values to a growing buffer; ByteReader
// reads them back in the same order and throws InputError, naming what is being read,
// the offset and the problem, when the bytes run out or do not decode. Floats are stored
// as their IEEE-754 bit patterns, so a round trip is bit-exact (NaN payloads included).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace asyncrl {

class ByteWriter {
 public:
  ByteWriter() = default;
  explicit ByteWriter(std::size_t reserve) { bytes_.reserve(reserve); }
  // Writes into reuse's memory (cleared, capacity kept): no allocation once it is big enough.
  explicit ByteWriter(std::vector<uint8_t>&& reuse) : bytes_(std::move(reuse)) { bytes_.clear(); }

  void WriteU8(uint8_t v) { bytes_.push_back(v); }
  void WriteU32(uint32_t v) { PutLe(v, 4); }
  void WriteU64(uint64_t v) { PutLe(v, 8); }
  void WriteI32(int32_t v) { WriteU32(static_cast<uint32_t>(v)); }
  void WriteI64(int64_t v) { WriteU64(static_cast<uint64_t>(v)); }
  void WriteF32(float v) { WriteU32(std::bit_cast<uint32_t>(v)); }
  void WriteF64(double v) { WriteU64(std::bit_cast<uint64_t>(v)); }
  void WriteBool(bool v) { WriteU8(v ? 1 : 0); }
  // u64 length, then the bytes.
  void WriteString(std::string_view s) {
    WriteU64(s.size());
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  // u64 length, then the bytes.
  void WriteBlob(std::span<const uint8_t> b) {
    WriteU64(b.size());
    WriteRaw(b);
  }
  // The bytes as they are, no length.
  void WriteRaw(std::span<const uint8_t> b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }

  // Overwrites the 8 bytes at offset (written earlier, e.g. by WriteU64(0)) with v: for a
  // size field known only after the data that follows it is written.
  void PatchU64(std::size_t offset, uint64_t v);

  std::size_t size() const { return bytes_.size(); }
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  // Moves the buffer out; the writer is empty afterwards.
  std::vector<uint8_t> Take() { return std::exchange(bytes_, {}); }

 private:
  void PutLe(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  std::vector<uint8_t> bytes_;
};

class ByteReader {
 public:
  // `what` names the bytes in error messages, e.g. "checkpoint runs/a/ckpt-100.bin".
  // The reader views `bytes`; they must outlive it.
  ByteReader(std::span<const uint8_t> bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {}

  uint8_t ReadU8() { return static_cast<uint8_t>(GetLe(1)); }
  uint32_t ReadU32() { return static_cast<uint32_t>(GetLe(4)); }
  uint64_t ReadU64() { return GetLe(8); }
  int32_t ReadI32() { return static_cast<int32_t>(ReadU32()); }
  int64_t ReadI64() { return static_cast<int64_t>(ReadU64()); }
  float ReadF32() { return std::bit_cast<float>(ReadU32()); }
  double ReadF64() { return std::bit_cast<double>(ReadU64()); }
  // Throws InputError unless the byte is 0 or 1.
  bool ReadBool();
  std::string ReadString();
  // A view into the underlying bytes.
  std::span<const uint8_t> ReadBlob();
  std::span<const uint8_t> ReadRaw(std::size_t n);

  std::size_t offset() const { return offset_; }
  std::size_t remaining() const { return bytes_.size() - offset_; }
  const std::string& what() const { return what_; }
  // Throws InputError when bytes are left over.
  void ExpectEnd() const;
  // Throws InputError "<what>: <problem> (at byte <offset>)".
  [[noreturn]] void Fail(const std::string& problem) const;

 private:
  void Need(std::size_t n) const {
    if (n > remaining()) [[unlikely]]
      FailTruncated(n);
  }
  [[noreturn]] void FailTruncated(std::size_t n) const;
  uint64_t GetLe(int n) {
    Need(static_cast<std::size_t>(n));
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(bytes_[offset_ + i]) << (8 * i);
    offset_ += static_cast<std::size_t>(n);
    return v;
  }

  std::span<const uint8_t> bytes_;
  std::size_t offset_ = 0;
  std::string what_;
};

}  // namespace asyncrl
