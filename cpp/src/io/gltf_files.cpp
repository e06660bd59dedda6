// tinygltf's file system callbacks, confined (see gltf_files.h).
#include "gltf_files.h"

#include "gltf_accessor.h"

#include <type_traits>
#include <vector>

namespace gfxcore::io::gltf {
namespace {

// tinygltf tries the base folder joined with the URI, then the current directory: the
// latter (a path without our prefix) is never looked up.
std::string expand_path(const std::string& joined, void* user) {
  FileAccess& a = *static_cast<FileAccess*>(user);
  if (joined.compare(0, a.prefix.size(), a.prefix) != 0) return "";
  const std::string uri = joined.substr(a.prefix.size());
  std::string why;
  std::string resolved = a.confinement.resolve(uri, why);
  if (resolved.empty()) a.refuse(uri, why);
  else a.uri_of[resolved] = uri;
  return resolved;
}

bool file_exists(const std::string& resolved, void* user) {
  if (resolved.empty()) return false;
  FileAccess& a = *static_cast<FileAccess*>(user);
  std::uint64_t size = 0;
  const std::string why = files::regular_file_problem(resolved, a.limit(resolved), size);
  if (!why.empty()) a.refuse(a.uri(resolved), why);
  return why.empty();
}

bool read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& resolved, void* user) {
  FileAccess& a = *static_cast<FileAccess*>(user);
  const std::string why = files::read_regular_file(resolved, a.limit(resolved), *out);
  if (!why.empty()) {
    a.refuse(a.uri(resolved), why);
    if (err) *err = why;
    return false;
  }
  a.budget -= out->size();
  a.last_read = a.uri(resolved);
  return true;
}

bool file_size(std::size_t* size, std::string* err, const std::string& resolved, void* user) {
  FileAccess& a = *static_cast<FileAccess*>(user);
  std::uint64_t bytes = 0;
  const std::string why = files::regular_file_problem(resolved, a.limit(resolved), bytes);
  if (!why.empty()) {
    a.refuse(a.uri(resolved), why);
    if (err) *err = why;
    return false;
  }
  *size = std::size_t(bytes);
  return true;
}

bool write_whole_file(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "gfxcore writes no file through tinygltf";
  return false;
}

// tinygltf 2.8 added GetFileSizeInBytes (and a bool SetFsCallbacks that wants every
// callback set); 2.7 has neither.
template <class Fs, class = void>
struct has_file_size : std::false_type {};
template <class Fs>
struct has_file_size<Fs, std::void_t<decltype(&Fs::GetFileSizeInBytes)>> : std::true_type {};

template <class Reader, class Fs>
void install(Reader& reader, Fs fs, const std::string& file) {
  if constexpr (has_file_size<Fs>::value) fs.GetFileSizeInBytes = &file_size;
  if constexpr (std::is_same_v<decltype(reader.SetFsCallbacks(fs)), bool>) {
    if (!reader.SetFsCallbacks(fs)) fail(file, "tinygltf refused gfxcore's file callbacks");
  } else {
    reader.SetFsCallbacks(fs);
  }
}

}  // namespace

void install_file_access(tinygltf::TinyGLTF& reader, FileAccess& access, const std::string& file) {
  tinygltf::FsCallbacks fs{};
  fs.FileExists = &file_exists;
  fs.ExpandFilePath = &expand_path;
  fs.ReadWholeFile = &read_whole_file;
  fs.WriteWholeFile = &write_whole_file;
  fs.user_data = &access;
  install(reader, fs, file);
}

std::string printable(const std::string& uri) {
  std::string out;
  for (const char c : uri) {
    const auto b = static_cast<unsigned char>(c);
    if (b >= 0x20 && b != 0x7f) {
      out += c;
    } else {
      const char hex[] = "0123456789ABCDEF";
      out += {'%', hex[b >> 4], hex[b & 15]};
    }
  }
  return out;
}


}  // namespace gfxcore::io::gltf
