// An output buffer of the shading pass (hdr, color): 64-byte aligned, so that its
// kernels can stream whole aligned spans, and zeroed once when allocated; from 2 MiB on,
// 2 MiB aligned and on huge pages (core/huge_pages.h).
#pragma once

#include "core/huge_pages.h"

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

namespace gfxcore::detail {

template <class T>
class AlignedBuffer {
 public:
  bool empty() const { return m_size == 0; }
  T* data() const { return m_data.get(); }
  void resize(std::size_t n) {
    if (n == m_size) return;
    const std::size_t align = n * sizeof(T) >= kHugePage ? kHugePage : 64;
    const std::size_t bytes = (n * sizeof(T) + align - 1) / align * align;
    m_data.reset(static_cast<T*>(std::aligned_alloc(align, bytes)));
    if (!m_data) throw std::bad_alloc();
    if (align == kHugePage) advise_huge_pages(m_data.get(), bytes);
    std::memset(m_data.get(), 0, bytes);
    m_size = n;
  }

 private:
  struct Free {
    void operator()(T* p) const { std::free(p); }
  };
  std::unique_ptr<T, Free> m_data;
  std::size_t m_size = 0;
};

}  // namespace gfxcore::detail
