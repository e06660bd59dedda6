// The bytes of a .gltf or .glb, checked before tinygltf parses them (private to the glTF loader).
//
// tinygltf's JSON parser recurses once per nesting level (deep input overflows the stack),
// its GLB reader trusts the chunk lengths, and 2.7 stores some integers in an int (2^40
// becomes 0): each is refused here first, in one linear pass without allocation per byte.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gfxcore::io::gltf {

// Deepest nesting of JSON objects and arrays accepted (a glTF document needs about 8;
// extras may need more). Fixed: it protects the stack of the parser, not a tunable.
constexpr int kMaxJsonDepth = 64;

// A buffer as the JSON declares it: its uri (JSON escapes decoded for ASCII; "" without
// one) and byteLength (-1 when absent or not a number).
struct DeclaredBuffer {
  std::string uri;
  double byte_length = -1;
};

// What is wrong with JSON text for tinygltf (nesting deeper than kMaxJsonDepth, a sparse
// byteOffset that is not an integer in 0..2^31-1; "" when nothing), and the buffers it
// declares, so that a buffer file's size can be checked before tinygltf reads it.
// Malformed JSON is left for the parser to report.
struct JsonScan {
  std::string problem;
  std::vector<DeclaredBuffer> buffers;
};
JsonScan scan_json(const char* text, std::size_t size);

// The JSON chunk of a GLB after its header and chunk table were checked against the file
// size (a BIN chunk may not run past the end); `length` is the GLB's declared length.
struct GlbLayout {
  std::size_t json_offset = 0, json_size = 0, length = 0;
};
// Throws std::runtime_error "load_gltf: '<file>': <what>" for a bad header or chunk.
GlbLayout check_glb(const unsigned char* bytes, std::size_t size, const std::string& file);

}  // namespace gfxcore::io::gltf
