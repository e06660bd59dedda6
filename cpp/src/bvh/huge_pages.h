// Transparent huge pages for the BVH's large arrays (madvise(MADV_HUGEPAGE), Linux; a
// hint, ignored where unsupported or disabled; this machine's THP mode is "madvise", so
// without it nothing gets huge pages). Two uses: traversal reads the wide nodes and leaf
// triangles at random, and with 4 KiB pages most fetches also miss the TLB (one 2 MiB
// entry covers 512 of them; Embree advises its BVH memory the same way); the builders
// write tens of MB of fresh memory, faulted in one 4 KiB page at a time otherwise (S1: 34 K
// faults and about 40 ms of system time per build; 1.7 K and about 15 ms with the hint).
// Internal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace gfxcore::detail {

// The x86-64 huge page.
inline constexpr std::size_t kHugePage = std::size_t(2) << 20;

// Asks for huge pages on the whole 2 MiB pages inside [p, p + bytes), before the memory is
// first written.
inline void advise_huge_pages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const std::uintptr_t first = (reinterpret_cast<std::uintptr_t>(p) + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t last = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHugePage - 1);
  if (last > first) (void)madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)p, (void)bytes;
#endif
}

// Blocks of at least kHugePage bytes aligned to 2 MiB and advised whole; smaller ones are
// ordinary 64-byte aligned allocations.
template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    const std::size_t align = bytes >= kHugePage ? kHugePage : 64;
    const std::size_t size = (bytes + align - 1) / align * align;  // aligned_alloc's precondition
    void* p = std::aligned_alloc(align, size == 0 ? align : size);
    if (p == nullptr) throw std::bad_alloc();
    if (align == kHugePage) advise_huge_pages(p, size);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) { std::free(p); }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const HugePageAllocator<U>&) const { return false; }
};

}  // namespace gfxcore::detail
