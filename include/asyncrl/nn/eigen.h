// Eigen, included through this header by every nn file (include it first).
// GCC 12 reports a false -Wmaybe-uninitialized (-Wuninitialized in some builds) inside
// its own AVX-512 intrinsics when Eigen inlines them (GCC bug 105593). The diagnostic is
// issued at the intrinsics' header lines, so ignoring it around their first inclusion
// silences exactly those and nothing in our code.
#pragma once

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif
#include <Eigen/Core>
