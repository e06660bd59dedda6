// An allocator for the large arrays that traversal reads at random (wide nodes, leaf
// triangles): blocks of at least kHugePage bytes are aligned to 2 MiB and advised to the
// kernel as transparent huge pages (madvise(MADV_HUGEPAGE), Linux; a hint, ignored where
// unsupported or disabled). Incoherent rays touch a new 4 KiB page at almost every node and
// leaf, so with 4 KiB pages most fetches also miss the TLB; one 2 MiB entry covers 512 of
// them (Embree advises its BVH memory the same way). Internal.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace gfxcore::detail {

// The x86-64 huge page; blocks below it stay ordinary 64-byte aligned allocations.
inline constexpr std::size_t kHugePage = std::size_t(2) << 20;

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
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (align == kHugePage) (void)madvise(p, size, MADV_HUGEPAGE);
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) { std::free(p); }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const HugePageAllocator<U>&) const { return false; }
};

}  // namespace gfxcore::detail
