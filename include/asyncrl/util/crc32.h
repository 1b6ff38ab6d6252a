// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), the checksum of every
// checkpoint section.
#pragma once

#include <cstddef>
#include <cstdint>

namespace asyncrl {

// CRC of data, continuing from a previous crc (0 to start).
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);

}  // namespace asyncrl
