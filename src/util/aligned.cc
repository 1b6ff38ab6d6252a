#include "asyncrl/util/aligned.h"

#include <cstdlib>
#include <cstring>
#include <new>

namespace asyncrl {

void AlignedFree::operator()(float* p) const { std::free(p); }

AlignedFloats MakeAlignedFloats(size_t n) {
  const size_t bytes = ((n * sizeof(float) + kBufferAlignment - 1) / kBufferAlignment) * kBufferAlignment;
  void* p = std::aligned_alloc(kBufferAlignment, bytes == 0 ? kBufferAlignment : bytes);
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, bytes == 0 ? kBufferAlignment : bytes);
  return AlignedFloats(static_cast<float*>(p));
}

}  // namespace asyncrl
