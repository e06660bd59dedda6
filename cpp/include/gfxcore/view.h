// gfxcore/view.h: StridedView, the one non-owning array view of the C++ API.
//
// Every bulk input and output is a (pointer, count, byte stride) triple, so that
// NumPy arrays, std::vector, interleaved vertex buffers and struct-of-arrays all pass
// without copies. A view never owns or frees memory; the caller keeps it alive for
// the duration of the call that receives it.
#pragma once

#include <cstddef>
#include <type_traits>

namespace gfxcore {

template <class T>
class StridedView {
  using Byte = std::conditional_t<std::is_const_v<T>, const std::byte, std::byte>;

 public:
  constexpr StridedView() = default;
  // `stride_bytes` is the distance between consecutive elements; it defaults to
  // sizeof(T) (packed). It must be a multiple of alignof(T) when count > 1.
  constexpr StridedView(T* data, std::size_t count, std::size_t stride_bytes = sizeof(T))
      : m_data(data), m_count(count), m_stride(stride_bytes) {}
  // A mutable view converts to a const one.
  template <class U, class = std::enable_if_t<std::is_same_v<const U, T>>>
  constexpr StridedView(const StridedView<U>& other)
      : m_data(other.data()), m_count(other.size()), m_stride(other.stride_bytes()) {}

  constexpr T* data() const { return m_data; }
  constexpr std::size_t size() const { return m_count; }
  constexpr bool empty() const { return m_count == 0; }
  constexpr std::size_t stride_bytes() const { return m_stride; }
  constexpr bool packed() const { return m_stride == sizeof(T); }

  T& operator[](std::size_t i) const {
    return *reinterpret_cast<T*>(reinterpret_cast<Byte*>(m_data) + i * m_stride);
  }
  // Elements [first, first + count).
  StridedView subview(std::size_t first, std::size_t count) const {
    return StridedView(&(*this)[first], count, m_stride);
  }

 private:
  T* m_data = nullptr;
  std::size_t m_count = 0;
  std::size_t m_stride = sizeof(T);
};

}  // namespace gfxcore
