// glTF accessors, range-checked (see gltf_accessor.h).
#include "gltf_accessor.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace gfxcore::io::gltf {
namespace {

int component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;  // INT and DOUBLE are not glTF 2.0 accessor types
  }
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    default: return 0;  // matrices: no attribute the loader reads is one
  }
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "an unknown type";
  }
}

// `count` elements of `element` bytes every `stride` bytes from `offset` fit in `size` bytes
// (written so that nothing overflows).
bool fits(std::size_t offset, std::size_t count, std::size_t element, std::size_t stride, std::size_t size) {
  if (count == 0) return offset <= size;
  if (offset > size || size - offset < element) return false;
  return count - 1 <= (size - offset - element) / stride;
}

template <class T>
double load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // glTF is little-endian, as is every supported host
  return double(v);
}

// Decodes `count` elements of `components` components into out (dense).
void decode(const std::uint8_t* data, std::size_t stride, std::size_t count, int components, int type,
            bool normalized, double* out) {
  double (*read)(const std::uint8_t*) = nullptr;
  double scale = 1.0, lowest = -1e300;
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: read = load<std::int8_t>, scale = 1.0 / 127, lowest = -1.0; break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: read = load<std::uint8_t>, scale = 1.0 / 255; break;
    case TINYGLTF_COMPONENT_TYPE_SHORT: read = load<std::int16_t>, scale = 1.0 / 32767, lowest = -1.0; break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: read = load<std::uint16_t>, scale = 1.0 / 65535; break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: read = load<std::uint32_t>, scale = 1.0 / 4294967295.0; break;
    default: read = load<float>, normalized = false; break;
  }
  const int size = component_size(type);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* e = data + i * stride;
    for (int c = 0; c < components; ++c) {
      const double v = read(e + c * size);
      out[i * components + c] = normalized ? std::max(v * scale, lowest) : v;
    }
  }
}

// Sparse byte offsets are int in tinygltf 2.7 and size_t in newer versions.
template <class T>
bool negative(T v) {
  if constexpr (std::is_signed_v<T>) return v < 0;
  return false;
}

std::string accessor_label(int index, const tinygltf::Accessor& a, const std::string& what) {
  return what + " (accessor " + std::to_string(index) + (a.name.empty() ? "" : " '" + a.name + "'") + ")";
}

void apply_sparse(const tinygltf::Model& model, const tinygltf::Accessor& a, const std::string& label,
                  const std::string& file, AccessorData& out, Budget& budget) {
  const auto& s = a.sparse;
  if (s.count < 1 || std::size_t(s.count) > out.count)
    fail(file, label + ": sparse count " + std::to_string(s.count) + " not in 1.." + std::to_string(out.count));
  const std::size_t n = std::size_t(s.count);
  const int isize = component_size(s.indices.componentType);
  if (isize == 0 || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
      s.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
    fail(file, label + ": sparse indices must be unsigned byte, short or int");
  if (negative(s.indices.byteOffset) || negative(s.values.byteOffset)) fail(file, label + ": negative sparse byteOffset");
  const ByteRange iv = buffer_view_bytes(model, s.indices.bufferView, file, label + " sparse indices");
  const ByteRange vv = buffer_view_bytes(model, s.values.bufferView, file, label + " sparse values");
  const std::size_t element = std::size_t(component_size(a.componentType)) * out.components;
  if (!fits(std::size_t(s.indices.byteOffset), n, std::size_t(isize), std::size_t(isize), iv.size))
    fail(file, label + ": sparse indices run past their buffer view");
  if (!fits(std::size_t(s.values.byteOffset), n, element, element, vv.size))
    fail(file, label + ": sparse values run past their buffer view");
  budget.charge(n, (1 + std::uint64_t(out.components)) * sizeof(double), label + " sparse");
  std::vector<double> index(n), values(n * out.components);
  decode(iv.data + s.indices.byteOffset, std::size_t(isize), n, 1, s.indices.componentType, false, index.data());
  decode(vv.data + s.values.byteOffset, element, n, out.components, a.componentType, out.normalized, values.data());
  for (std::size_t k = 0; k < n; ++k) {
    if (index[k] >= double(out.count))
      fail(file, label + ": sparse index " + std::to_string(std::uint64_t(index[k])) + " >= count " +
                     std::to_string(out.count));
    std::copy_n(values.data() + k * out.components, out.components,
                out.values.data() + std::size_t(index[k]) * out.components);
  }
}

}  // namespace

void fail(const std::string& file, const std::string& what) {
  throw std::runtime_error("load_gltf: '" + file + "': " + what);
}

void Budget::charge(std::uint64_t count, std::uint64_t each, const std::string& what) {
  if (each != 0 && count > m_left / each)
    fail(m_file, what + ": decoding would pass the decode budget of " + std::to_string(m_total) +
                     " bytes (LoadOptions: decode_bytes_base, decode_bytes_per_input_byte, max_decode_bytes)");
  m_left -= count * each;
}

ByteRange buffer_view_bytes(const tinygltf::Model& model, int view, const std::string& file, const std::string& what) {
  if (view < 0 || std::size_t(view) >= model.bufferViews.size())
    fail(file, what + ": buffer view " + std::to_string(view) + " out of range (" +
                   std::to_string(model.bufferViews.size()) + " buffer views)");
  const tinygltf::BufferView& v = model.bufferViews[std::size_t(view)];
  if (v.buffer < 0 || std::size_t(v.buffer) >= model.buffers.size())
    fail(file, what + ": buffer view " + std::to_string(view) + " names buffer " + std::to_string(v.buffer) +
                   " of " + std::to_string(model.buffers.size()));
  const std::vector<unsigned char>& b = model.buffers[std::size_t(v.buffer)].data;
  if (v.byteOffset > b.size() || v.byteLength > b.size() - v.byteOffset)
    fail(file, what + ": buffer view " + std::to_string(view) + " (bytes " + std::to_string(v.byteOffset) + " + " +
                   std::to_string(v.byteLength) + ") runs past the end of buffer " + std::to_string(v.buffer) + " (" +
                   std::to_string(b.size()) + " bytes)");
  return {b.data() + v.byteOffset, v.byteLength};
}

AccessorData read_accessor(const tinygltf::Model& model, int index, std::initializer_list<int> types,
                           const std::string& file, const std::string& what, Budget& budget) {
  if (index < 0 || std::size_t(index) >= model.accessors.size())
    fail(file, what + ": accessor " + std::to_string(index) + " out of range (" +
                   std::to_string(model.accessors.size()) + " accessors)");
  const tinygltf::Accessor& a = model.accessors[std::size_t(index)];
  const std::string label = accessor_label(index, a, what);
  if (std::find(types.begin(), types.end(), a.type) == types.end())
    fail(file, label + ": unexpected type " + type_name(a.type));
  const int csize = component_size(a.componentType);
  if (csize == 0) fail(file, label + ": unsupported componentType " + std::to_string(a.componentType));
  AccessorData out;
  out.count = a.count;
  out.components = type_components(a.type);
  out.component_type = a.componentType;
  out.normalized = a.normalized && a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT;
  const std::size_t element = std::size_t(csize) * out.components;
  const std::uint64_t value_bytes = std::uint64_t(out.components) * sizeof(double);
  if (a.bufferView < 0) {  // zeros of any count: bounded by the budget alone
    budget.charge(a.count, value_bytes, label);
    out.values.assign(a.count * out.components, 0.0);
  } else {
    const ByteRange bytes = buffer_view_bytes(model, a.bufferView, file, label);
    const std::size_t given = model.bufferViews[std::size_t(a.bufferView)].byteStride;
    if (given != 0 && (given < element || given > 252))
      fail(file, label + ": byteStride " + std::to_string(given) + " must be in " + std::to_string(element) + "..252");
    const std::size_t stride = given != 0 ? given : element;
    if (!fits(a.byteOffset, a.count, element, stride, bytes.size))
      fail(file, label + ": " + std::to_string(a.count) + " elements of " + std::to_string(element) +
                     " bytes (stride " + std::to_string(stride) + ") from byte " + std::to_string(a.byteOffset) +
                     " run past the end of buffer view " + std::to_string(a.bufferView) + " (" +
                     std::to_string(bytes.size) + " bytes)");
    budget.charge(a.count, value_bytes, label);
    out.values.resize(a.count * out.components);
    decode(bytes.data + a.byteOffset, stride, a.count, out.components, a.componentType, out.normalized,
           out.values.data());
  }
  if (a.sparse.isSparse) apply_sparse(model, a, label, file, out, budget);
  return out;
}

std::vector<std::uint32_t> read_indices(const tinygltf::Model& model, int index, const std::string& file,
                                        const std::string& what, Budget& budget) {
  const AccessorData d = read_accessor(model, index, {TINYGLTF_TYPE_SCALAR}, file, what, budget);
  if (d.normalized || (d.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                       d.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                       d.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
    fail(file, what + ": indices must be unsigned byte, short or int, not normalized");
  budget.charge(d.count, sizeof(std::uint32_t), what);
  std::vector<std::uint32_t> out(d.count);
  for (std::size_t i = 0; i < d.count; ++i) out[i] = std::uint32_t(d.values[i]);
  return out;
}

}  // namespace gfxcore::io::gltf
