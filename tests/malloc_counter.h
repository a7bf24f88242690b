// Counts calls to malloc and its relatives in a test executable: Eigen allocates through
// malloc, not operator new, so defining malloc in the program (glibc resolves the
// program's malloc first; libstdc++'s operator new calls it too) and forwarding to
// glibc's __libc_malloc sees every heap allocation. AddressSanitizer owns malloc, so under
// it KINEFIT_COUNT_MALLOC is 0 and tests skip. Include from exactly one file per test binary.
#pragma once

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || !defined(__GLIBC__)
#define KINEFIT_COUNT_MALLOC 0
#else
#define KINEFIT_COUNT_MALLOC 1
#endif

#if KINEFIT_COUNT_MALLOC
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
}
#endif


// Heap allocations made by fn() (0 when they cannot be counted).
template <typename F>
long CountAllocations(F&& fn) {
#if KINEFIT_COUNT_MALLOC
  g_allocations = 0;
  g_counting = true;
  fn();
  g_counting = false;
  return g_allocations.load();
#else
  fn();
  return 0;
#endif
}
