// Counts heap allocations, so that a test can show that a hot path makes none: it
// replaces the global operator new and delete, in its own translation unit so that the
// compiler does not inline the pairs into each other. Under clang's ThreadSanitizer,
// whose runtime is linked whole with its own operator new, a second one cannot be linked;
// there the sanitizer's allocation hook counts (every heap allocation, malloc's too).
#include <atomic>
#include <cstdlib>
#include <new>

#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define ARKIOSK_COUNT_BY_SANITIZER_HOOK 1
#include <sanitizer/allocator_interface.h>
#endif
#endif

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

long allocations() { return g_allocations.load(); }

#ifdef ARKIOSK_COUNT_BY_SANITIZER_HOOK
namespace {
void on_malloc(const volatile void*, std::size_t) { ++g_allocations; }
void on_free(const volatile void*) {}
// Before main, on the main thread, as the hook's interface asks.
const int g_hooks = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too: a library that allocates with them (LLVM, under llvmpipe) and
// frees with plain delete must get memory from the same malloc.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif
