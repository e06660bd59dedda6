// JSON and GLB checks before tinygltf parses (see gltf_container.h).
#include "gltf_container.h"

#include "gltf_accessor.h"

#include <climits>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace gfxcore::io::gltf {
namespace {

// One open object or array: whether it is an object, and the key it is the value of.
struct Frame {
  bool object;
  std::string key;
};

// The string starting at text[at] == '"', its escapes decoded for ASCII (enough to compare
// keys, which a file may spell with \u escapes); `at` ends on the closing quote.
std::string scan_string(const char* text, std::size_t size, std::size_t& at) {
  std::string out;
  for (++at; at < size && text[at] != '"'; ++at) {
    if (text[at] != '\\') {
      out += text[at];
    } else if (++at < size) {
      const char e = text[at];
      if (e == 'u' && size - at > 4) {
        const unsigned long code = std::strtoul(std::string(text + at + 1, 4).c_str(), nullptr, 16);
        out += code < 0x80 ? char(code) : '?';
        at += 4;
      } else {
        out += e == 'n' ? '\n' : e == 't' ? '\t' : e;  // only ASCII identity matters here
      }
    }
  }
  return out;
}

// tinygltf 2.7 keeps a sparse accessor's byteOffset in an int; a larger value wraps silently.
bool in_sparse_offset(const std::vector<Frame>& stack, const std::string& key) {
  const std::size_t n = stack.size();
  return key == "byteOffset" && n >= 2 && (stack[n - 1].key == "indices" || stack[n - 1].key == "values") &&
         stack[n - 2].key == "sparse";
}

// An element of the top-level "buffers" array is open innermost.
bool in_buffer(const std::vector<Frame>& stack) {
  return stack.size() == 3 && stack[0].object && !stack[1].object && stack[1].key == "buffers" && stack[2].object;
}

}  // namespace

JsonScan scan_json(const char* text, std::size_t size) {
  JsonScan scan;
  std::vector<Frame> stack;
  std::string key;  // the key the next value belongs to, in an object
  bool expect_key = false;
  for (std::size_t at = 0; at < size; ++at) {
    const char c = text[at];
    if (c == '"') {
      std::string s = scan_string(text, size, at);
      if (expect_key) key = std::move(s), expect_key = false;
      else if (in_buffer(stack) && key == "uri") scan.buffers.back().uri = std::move(s);
    } else if (c == '{' || c == '[') {
      if (stack.size() >= std::size_t(kMaxJsonDepth)) {
        scan.problem = "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels (at byte " +
                       std::to_string(at) + ")";
        return scan;
      }
      stack.push_back({c == '{', key});
      if (in_buffer(stack)) scan.buffers.emplace_back();
      key.clear();
      expect_key = c == '{';
    } else if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
      key.clear();
    } else if (c == ',') {
      expect_key = !stack.empty() && stack.back().object;
      if (expect_key) key.clear();
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      const std::size_t from = at;
      while (at + 1 < size && std::strchr("+-.eE0123456789", text[at + 1]) != nullptr && text[at + 1] != '\0') ++at;
      const std::string number(text + from, at + 1 - from);
      const double v = std::strtod(number.c_str(), nullptr);
      if (in_buffer(stack) && key == "byteLength") scan.buffers.back().byte_length = v;
      if (in_sparse_offset(stack, key) && !(v >= 0 && v <= INT_MAX && v == double(long(v)))) {
        scan.problem = "sparse " + stack.back().key + " byteOffset " + number + " is not an integer in 0.." +
                       std::to_string(INT_MAX);
        return scan;
      }
    }
  }
  return scan;
}

GlbLayout check_glb(const unsigned char* bytes, std::size_t size, const std::string& file) {
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, bytes + at, 4);  // little-endian, as every supported host
    return std::size_t(v);
  };
  if (size < 20) fail(file, "GLB of " + std::to_string(size) + " bytes is shorter than its header and JSON chunk header");
  if (u32(4) != 2) fail(file, "GLB version " + std::to_string(u32(4)) + " (gfxcore reads version 2)");
  GlbLayout g;
  g.length = u32(8);
  if (g.length > size || g.length < 20)
    fail(file, "GLB header declares " + std::to_string(g.length) + " bytes, the file has " + std::to_string(size));
  g.json_offset = 20;
  g.json_size = u32(12);
  if (std::memcmp(bytes + 16, "JSON", 4) != 0) fail(file, "the first GLB chunk is not JSON");
  if (g.json_size > g.length - 20)
    fail(file, "GLB JSON chunk of " + std::to_string(g.json_size) + " bytes runs past the end of the file");
  // Every further chunk (BIN, then any others) lies inside the declared length.
  for (std::size_t at = 20 + g.json_size; at < g.length;) {
    if (g.length - at < 8) fail(file, "truncated GLB chunk header at byte " + std::to_string(at));
    const std::size_t n = u32(at);
    if (n > g.length - at - 8)
      fail(file, "GLB chunk at byte " + std::to_string(at) + " declares " + std::to_string(n) +
                     " bytes, past the end of the file");
    at += 8 + n;
  }
  return g;
}

}  // namespace gfxcore::io::gltf
