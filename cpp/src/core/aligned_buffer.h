// An output buffer of the shading pass (hdr, color): 64-byte aligned, so that its
// kernels can stream whole aligned spans, and zeroed once when allocated.
#pragma once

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
    const std::size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
    m_data.reset(static_cast<T*>(std::aligned_alloc(64, bytes)));
    if (!m_data) throw std::bad_alloc();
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
