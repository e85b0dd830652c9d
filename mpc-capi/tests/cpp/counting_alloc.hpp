// The heap counter of the C++ test programs: it interposes malloc/calloc/realloc/free/
// posix_memalign/aligned_alloc/memalign, so every heap operation of the process — the Rust
// library's included, since Rust's system allocator calls these — is counted while `counting`
// is on. Include it in exactly one translation unit of a program (it defines the functions).
#ifndef MPC_CAPI_TESTS_COUNTING_ALLOC_HPP_
#define MPC_CAPI_TESTS_COUNTING_ALLOC_HPP_

#include <atomic>
#include <cstddef>
#include <cstdlib>  // declares what is defined below, so later includes agree with it

extern "C" {
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void *__libc_memalign(size_t, size_t);
void __libc_free(void *);
}

namespace counting_alloc {
inline std::atomic<bool> counting{false};
inline std::atomic<long> allocs{0};
inline std::atomic<long> frees{0};

inline void count_alloc() {
  if (counting.load(std::memory_order_relaxed)) allocs.fetch_add(1, std::memory_order_relaxed);
}
inline void count_free(void *p) {
  if (p != nullptr && counting.load(std::memory_order_relaxed)) frees.fetch_add(1, std::memory_order_relaxed);
}

// Heap operations made by `f()`.
struct Counted {
  long allocs = 0, frees = 0;
};
template <class F>
Counted count(F &&f) {
  const long a0 = allocs.load(), f0 = frees.load();
  counting.store(true);
  f();
  counting.store(false);
  return Counted{allocs.load() - a0, frees.load() - f0};
}
}  // namespace counting_alloc

extern "C" {
void *malloc(size_t n) {
  counting_alloc::count_alloc();
  return __libc_malloc(n);
}
void *calloc(size_t k, size_t n) {
  counting_alloc::count_alloc();
  return __libc_calloc(k, n);
}
void *realloc(void *p, size_t n) {
  counting_alloc::count_alloc();
  return __libc_realloc(p, n);
}
void free(void *p) {
  counting_alloc::count_free(p);
  __libc_free(p);
}
void *memalign(size_t align, size_t n) {
  counting_alloc::count_alloc();
  return __libc_memalign(align, n);
}
void *aligned_alloc(size_t align, size_t n) {
  counting_alloc::count_alloc();
  return __libc_memalign(align, n);
}
int posix_memalign(void **out, size_t align, size_t n) {
  counting_alloc::count_alloc();
  void *p = __libc_memalign(align, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}

#endif  // MPC_CAPI_TESTS_COUNTING_ALLOC_HPP_
