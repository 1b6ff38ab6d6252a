// Counts malloc calls by interposing glibc's malloc (every operator new and every Eigen
// allocation ends up there): for the steady-state "allocates nothing" tests. Sanitizers bring
// their own malloc, so there ASYNCRL_TEST_COUNTS_MALLOC stays undefined and those tests skip.
// Include it in ONE source file per test binary: it defines the process's malloc.
#pragma once

#if defined(__GLIBC__) && !defined(ASYNCRL_SANITIZE_address) && !defined(ASYNCRL_SANITIZE_thread) && \
    !defined(ASYNCRL_SANITIZE_undefined)
#define ASYNCRL_TEST_COUNTS_MALLOC 1
#include <atomic>
#include <cstddef>
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_mallocs{0};
}  // namespace
extern "C" void* __libc_malloc(size_t size) noexcept;  // NOLINT: glibc's own malloc
extern "C" void* malloc(size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif
