#include "asyncrl/util/crc32.h"

#include <zlib.h>

namespace asyncrl {

// zlib's crc32 is this CRC (same polynomial, reflection, initial value and final xor), with
// a faster table-driven kernel; tests/util/crc32_test.cc checks it against the bitwise
// definition and a checkpoint written before the switch
uint32_t Crc32(const void* data, size_t size, uint32_t crc) {
  return static_cast<uint32_t>(crc32_z(crc, static_cast<const Bytef*>(data), size));
}

}  // namespace asyncrl
