// SHA-256 (FIPS 180-4), for run fingerprints such as summary.json's params_sha256.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace asyncrl {

class Sha256 {
 public:
  Sha256();
  void Update(const void* data, size_t size);
  std::array<uint8_t, 32> Finish();
  // Lower-case hex of the digest of data.
  static std::string Hex(const void* data, size_t size);

 private:
  void Block(const uint8_t* block);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffered_ = 0;
  uint64_t length_ = 0;
};

}  // namespace asyncrl
