#pragma once
// counting_new.h, and glibc's malloc, calloc and realloc counted too: glibc exports its allocator
// under __libc_* names as well, so the executable's malloc interposes the library's for every
// shared object (Qt's, libstdc++'s, Eigen's inline code) and forwards there. Sanitizers bring
// their own malloc and keep it (CTR_COUNT_MALLOC is then not defined: only operator new counts).
// Include it in exactly one translation unit of a test executable; read ctr::test::g_allocations.
#include <cstddef>

#include "counting_new.h"

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define CTR_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) noexcept {
    ctr::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
    ctr::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
    ctr::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    return __libc_realloc(p, size);
}
}
#endif
