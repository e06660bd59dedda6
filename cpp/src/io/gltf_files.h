// tinygltf's file system callbacks, confined (private to the glTF loader).
//
// tinygltf's own callbacks join the base folder and any URI, then try the current
// directory; these resolve every URI through files::Confinement instead, read regular
// files only and check sizes before reading.
#pragma once

#include "file_access.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>

namespace gfxcore::io::gltf {

// What tinygltf may read for one load: each path it asks for is confined (file_access.h)
// and read as a regular file within the byte budget. Refusals are kept by decoded URI, so
// that errors name the URI, never a resolved path outside or its size.
struct FileAccess {
  const files::Confinement& confinement;
  std::string prefix;    // the base folder as tinygltf joins it to a URI (JoinPath)
  std::uint64_t budget;  // bytes the referenced files may still have
  std::map<std::string, std::string> uri_of;   // resolved path -> decoded URI
  std::map<std::string, std::uint64_t> declared;  // decoded buffer URI -> its largest byteLength
  std::map<std::string, std::string> refused;  // decoded URI -> why (the first reason)
  std::string last_refused, last_read;         // decoded URIs

  void refuse(const std::string& uri, const std::string& why) {
    refused.emplace(uri, why);
    last_refused = uri;
  }
  std::string uri(const std::string& resolved) const {
    const auto it = uri_of.find(resolved);
    return it == uri_of.end() ? resolved : it->second;
  }
  // A buffer file may not exceed its byteLength (plus the padding some exporters add), an
  // image file the budget: refused from its size, before a byte is read.
  std::uint64_t limit(const std::string& resolved) const {
    constexpr std::uint64_t kPadding = 4096;
    const auto it = declared.find(uri(resolved));
    return it == declared.end() ? budget : std::min(budget, it->second + kPadding);
  }
};

// Installs the callbacks over `access` into `reader` (tinygltf 2.7 to 2.9).
void install_file_access(tinygltf::TinyGLTF& reader, FileAccess& access, const std::string& file);

// A decoded URI for a message: control bytes (a %00 in the file) percent-encoded again.
std::string printable(const std::string& uri);

}  // namespace gfxcore::io::gltf
