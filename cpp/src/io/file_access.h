// Which files the io module opens, and how (private to gfxcore::io).
//
// Only regular files are read (a FIFO, a directory or a device such as /dev/zero would
// block, fail late or never end), and their size is known before a byte is read. Files a
// model references must lie inside the model's folder or a folder the caller allowed
// (LoadOptions::allow_paths), decided on the symlink-resolved, normalized path.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace gfxcore::io::files {

// What stops `path` from being read as a regular file of at most `max_bytes` bytes, or ""
// (the file's size is then in `size`). Never names the path: callers choose what to show.
std::string regular_file_problem(const std::string& path, std::uint64_t max_bytes, std::uint64_t& size);

// Reads a whole regular file of at most `max_bytes` bytes into `out`, the size checked on
// the open descriptor before reading. Returns what went wrong ("" on success).
std::string read_regular_file(const std::string& path, std::uint64_t max_bytes, std::vector<unsigned char>& out);

// The folders a model may reference files in: its own folder, then the allowed ones, all
// resolved (canonical) when constructed. Throws std::invalid_argument for an allowed path
// that is not an existing folder.
class Confinement {
 public:
  Confinement(const std::string& model_path, const std::vector<std::string>& allow_paths);

  // The model's folder, canonical (the base directory URIs are relative to).
  const std::string& base() const { return m_base; }

  // The canonical path a percent-decoded URI names, when it lies strictly inside one of the
  // folders; otherwise "" with the reason in `why` (which names no resolved path).
  std::string resolve(const std::string& uri, std::string& why) const;

 private:
  std::string m_base;
  std::vector<std::filesystem::path> m_roots;  // m_roots[0] is the model's folder
};

// A URI percent-decoded the way tinygltf decodes it before looking for the file ('+' is a
// space, %XX a byte), so that a refusal recorded by path can be found again from the URI.
std::string percent_decoded(const std::string& uri);

}  // namespace gfxcore::io::files
