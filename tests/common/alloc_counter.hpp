#pragma once
// Counts heap allocations of a test binary, so a test can show that a step() does not allocate.
// Without AddressSanitizer it interposes glibc's malloc family: replacing operator new alone would
// miss Eigen, whose dynamic matrices allocate with std::malloc directly, and libstdc++'s operator
// new also ends in malloc, so this counts both. Under AddressSanitizer, which owns malloc itself,
// it counts through the sanitizer's allocation hook instead, so the no-allocation tests still
// hold in the sanitizer suite. Include it in exactly one translation unit per test binary (each
// test binary here is one file). DTEACH_COUNTS_ALLOCS says whether counting works here.
#include <atomic>
#include <cstddef>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DTEACH_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define DTEACH_ASAN 1
#endif

namespace dteach::test {
inline std::atomic<long> g_allocations{0};
inline void count_allocation() noexcept { g_allocations.fetch_add(1, std::memory_order_relaxed); }
/// Allocations made by this process so far (0 forever where DTEACH_COUNTS_ALLOCS is not defined).
inline long allocations() noexcept { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace dteach::test

#if defined(DTEACH_ASAN)
#define DTEACH_COUNTS_ALLOCS 1

// The sanitizer runtimes (GCC's libasan and clang's) export this; GCC ships no header for it.
// NOLINTBEGIN(bugprone-reserved-identifier, readability-identifier-naming)
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t), void (*free_hook)(const volatile void*));
// NOLINTEND(bugprone-reserved-identifier, readability-identifier-naming)

namespace dteach::test {
inline void on_malloc(const volatile void* /*p*/, std::size_t /*size*/) { count_allocation(); }
inline void on_free(const volatile void* /*p*/) {}
// Installed before main: the sanitizer runtime is up by the time C++ static initializers run.
inline const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace dteach::test

#elif defined(__GLIBC__)
#define DTEACH_COUNTS_ALLOCS 1

// glibc's own entry points: their names are reserved identifiers by design.
// NOLINTBEGIN(bugprone-reserved-identifier, readability-identifier-naming)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}
// NOLINTEND(bugprone-reserved-identifier, readability-identifier-naming)

extern "C" {
void* malloc(std::size_t size) noexcept {
  dteach::test::count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  dteach::test::count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  dteach::test::count_allocation();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  dteach::test::count_allocation();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  dteach::test::count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  dteach::test::count_allocation();
  *out = __libc_memalign(alignment, size);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
}
#endif
