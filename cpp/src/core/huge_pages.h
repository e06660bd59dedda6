// Transparent huge pages for large arrays (madvise(MADV_HUGEPAGE), Linux; a hint,
// ignored where unsupported or disabled; this machine's THP mode is "madvise", so
// without it nothing gets huge pages). The BVH's: traversal reads the wide nodes and leaf
// triangles at random, and with 4 KiB pages most fetches also miss the TLB (one 2 MiB
// entry covers 512 of them; Embree advises its BVH memory the same way); the builders
// write tens of MB of fresh memory, faulted in one 4 KiB page at a time otherwise (S1: 34 K
// faults and about 40 ms of system time per build; 1.7 K and about 15 ms with the hint).
// The rasterizer's framebuffers: a 128-pixel tile row is 512 bytes of a 7.5 KiB row at
// 1920 pixels, so every row of every buffer a tile touches is another 4 KiB page (about
// 800 per tile and draw at 1080p).
// Internal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>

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
// ordinary 64-byte aligned allocations. Elements made without arguments (resize,
// emplace_back()) are default-initialised, not value-initialised: a trivial type is left
// as it is, so a vector that is resized and then written does not first write zeros
// over every fresh page (52 MB of leaf triangles for S1, in one serial memset).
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
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const HugePageAllocator<U>&) const { return false; }
};

// A fixed-size array of n elements that are never initialised here: for scratch that
// the caller writes in full (each element made with placement new) before reading it.
// On huge pages like HugePageAllocator's blocks; fresh pages are only paid for when
// first written, so writing them in a parallel loop also spreads the kernel's page
// clearing over the threads.
template <class T>
class UninitArray {
  static_assert(std::is_trivially_destructible_v<T>, "elements are never destroyed");

 public:
  UninitArray() = default;
  explicit UninitArray(std::size_t n) : m_data(HugePageAllocator<T>().allocate(n)), m_size(n) {}
  ~UninitArray() { reset(); }
  UninitArray(UninitArray&& o) noexcept : m_data(o.m_data), m_size(o.m_size) { o.m_data = nullptr, o.m_size = 0; }
  UninitArray& operator=(UninitArray&& o) noexcept {
    if (this != &o) reset(), std::swap(m_data, o.m_data), std::swap(m_size, o.m_size);
    return *this;
  }
  UninitArray(const UninitArray&) = delete;
  UninitArray& operator=(const UninitArray&) = delete;
  void reset() {
    if (m_data != nullptr) HugePageAllocator<T>().deallocate(m_data, m_size);
    m_data = nullptr, m_size = 0;
  }
  bool empty() const { return m_size == 0; }

  T* data() { return m_data; }
  const T* data() const { return m_data; }
  std::size_t size() const { return m_size; }
  T& operator[](std::size_t i) { return m_data[i]; }
  const T& operator[](std::size_t i) const { return m_data[i]; }

 private:
  T* m_data = nullptr;
  std::size_t m_size = 0;
};

}  // namespace gfxcore::detail
