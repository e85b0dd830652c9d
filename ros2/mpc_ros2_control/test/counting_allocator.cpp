// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// The interposed allocation functions (see counting_allocator.hpp); glibc's own are called
// underneath, as in mpc-capi's C++ test.

#include "counting_allocator.hpp"

#include <cstddef>

extern "C" {
void * __libc_malloc(std::size_t);
void * __libc_calloc(std::size_t, std::size_t);
void * __libc_realloc(void *, std::size_t);
void * __libc_memalign(std::size_t, std::size_t);
void __libc_free(void *);
}

namespace
{
// Initial-exec thread locals of the executable: reading them allocates nothing.
thread_local bool t_counting = false;
thread_local long t_allocations = 0;
thread_local long t_frees = 0;

inline void count_allocation()
{
  if (t_counting) {
    ++t_allocations;
  }
}
inline void count_free(void * p)
{
  if (p != nullptr && t_counting) {
    ++t_frees;
  }
}
}  // namespace

namespace mpc_test
{
void start_counting()
{
  t_allocations = 0;
  t_frees = 0;
  t_counting = true;
}

HeapCounts stop_counting()
{
  t_counting = false;
  return HeapCounts{t_allocations, t_frees};
}
}  // namespace mpc_test

extern "C" {
void * malloc(std::size_t n)
{
  count_allocation();
  return __libc_malloc(n);
}
void * calloc(std::size_t k, std::size_t n)
{
  count_allocation();
  return __libc_calloc(k, n);
}
void * realloc(void * p, std::size_t n)
{
  count_allocation();
  return __libc_realloc(p, n);
}
void free(void * p)
{
  count_free(p);
  __libc_free(p);
}
void * memalign(std::size_t align, std::size_t n)
{
  count_allocation();
  return __libc_memalign(align, n);
}
void * aligned_alloc(std::size_t align, std::size_t n)
{
  count_allocation();
  return __libc_memalign(align, n);
}
int posix_memalign(void ** out, std::size_t align, std::size_t n)
{
  count_allocation();
  void * p = __libc_memalign(align, n);
  if (p == nullptr) {
    return 12;  // ENOMEM
  }
  *out = p;
  return 0;
}
}
