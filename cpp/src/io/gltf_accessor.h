// glTF accessors read with every range checked first (private to the glTF loader).
//
// tinygltf parses the JSON and loads the buffers but checks few ranges, so everything that
// points into a buffer (buffer views, accessors, sparse substitutions, image views) is
// validated here before a byte is read.
#pragma once

#include <tiny_gltf.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace gfxcore::io::gltf {

// std::runtime_error "load_gltf: '<file>': <what>".
[[noreturn]] void fail(const std::string& file, const std::string& what);

// The bytes decoding may still allocate (LoadOptions' decode budget), charged before each
// allocation so that a small file cannot make the loader allocate gigabytes.
class Budget {
 public:
  Budget(std::uint64_t bytes, std::string file) : m_left(bytes), m_total(bytes), m_file(std::move(file)) {}
  // Takes count * each bytes, or throws std::runtime_error naming `what` (no overflow).
  void charge(std::uint64_t count, std::uint64_t each, const std::string& what);
  std::uint64_t left() const { return m_left; }

 private:
  std::uint64_t m_left, m_total;
  std::string m_file;
};

// Bytes of a buffer view, checked against its buffer.
struct ByteRange {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};
ByteRange buffer_view_bytes(const tinygltf::Model& model, int view, const std::string& file, const std::string& what);

// An accessor's elements as doubles, `components` per element (count * components values):
// floats as stored, normalized integers mapped to [0, 1] or [-1, 1] (glTF's rules), other
// integers as their values. Byte strides, accessors without a buffer view (zeros) and
// sparse substitutions are handled. `types` lists the accepted TINYGLTF_TYPE_* values. The
// values (8 bytes each) are charged to `budget` before they are allocated.
struct AccessorData {
  std::size_t count = 0;
  int components = 0;
  int component_type = 0;  // TINYGLTF_COMPONENT_TYPE_*
  bool normalized = false;
  std::vector<double> values;
};
AccessorData read_accessor(const tinygltf::Model& model, int index, std::initializer_list<int> types,
                           const std::string& file, const std::string& what, Budget& budget);

// An index accessor: SCALAR, unsigned byte / short / int, not normalized.
std::vector<std::uint32_t> read_indices(const tinygltf::Model& model, int index, const std::string& file,
                                        const std::string& what, Budget& budget);

}  // namespace gfxcore::io::gltf
