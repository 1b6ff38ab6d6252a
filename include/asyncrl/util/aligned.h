// 64-byte-aligned float buffers (one cache line, one AVX-512 vector).
#pragma once

#include <cstddef>
#include <memory>

namespace asyncrl {

constexpr size_t kBufferAlignment = 64;

struct AlignedFree {
  void operator()(float* p) const;
};
using AlignedFloats = std::unique_ptr<float[], AlignedFree>;

// n floats, zero-initialised, 64-byte aligned; the size is rounded up to a whole number of
// cache lines so vector kernels may read the tail.
AlignedFloats MakeAlignedFloats(size_t n);

}  // namespace asyncrl
