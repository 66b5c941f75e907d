#pragma once
/// Counts every global operator new / delete of the test program that includes this header (in
/// exactly one of its translation units), for the "does not allocate" tests.

#include <atomic>
#include <cstdlib>
#include <new>

namespace dyntraj_test {
inline std::atomic<long> g_allocations{0};
inline std::atomic<long> g_deallocations{0};
}  // namespace dyntraj_test

void* operator new(std::size_t size) {
  dyntraj_test::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  if (p != nullptr) dyntraj_test::g_deallocations.fetch_add(1, std::memory_order_relaxed);
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
// Every other form routes through the two above: otherwise the standard library's own versions
// (which valgrind intercepts, e.g. the nothrow new of std::stable_sort's buffer) would pair with
// this delete and show as mismatched under memcheck.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return operator new(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { operator delete(p); }
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { operator delete(p); }
