#pragma once
// Counts every heap allocation made through operator new in the process: replaces the global
// allocation functions ([new.delete], which may not be inline). Include it in exactly one
// translation unit of a test executable; read ctr::test::g_allocations.
#include <atomic>
#include <cstdlib>
#include <new>

namespace ctr::test {
inline std::atomic<long> g_allocations{0};
}  // namespace ctr::test

void* operator new(std::size_t size) {
    ctr::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(size ? size : 1)) return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
