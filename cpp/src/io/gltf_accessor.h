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
#include <vector>

namespace gfxcore::io::gltf {

// std::runtime_error "load_gltf: '<file>': <what>".
[[noreturn]] void fail(const std::string& file, const std::string& what);

// Bytes of a buffer view, checked against its buffer.
struct ByteRange {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};
ByteRange buffer_view_bytes(const tinygltf::Model& model, int view, const std::string& file, const std::string& what);

// An accessor's elements as doubles, `components` per element (count * components values):
// floats as stored, normalized integers mapped to [0, 1] or [-1, 1] (glTF's rules), other
// integers as their values. Byte strides, accessors without a buffer view (zeros) and
// sparse substitutions are handled. `types` lists the accepted TINYGLTF_TYPE_* values.
struct AccessorData {
  std::size_t count = 0;
  int components = 0;
  int component_type = 0;  // TINYGLTF_COMPONENT_TYPE_*
  bool normalized = false;
  std::vector<double> values;
};
AccessorData read_accessor(const tinygltf::Model& model, int index, std::initializer_list<int> types,
                           const std::string& file, const std::string& what);

// An index accessor: SCALAR, unsigned byte / short / int, not normalized.
std::vector<std::uint32_t> read_indices(const tinygltf::Model& model, int index, const std::string& file,
                                        const std::string& what);

}  // namespace gfxcore::io::gltf
