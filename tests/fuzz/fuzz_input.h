// The fuzz targets' input file: load_gltf and read_image take a path, so each input is
// written to one file in a private folder, in memory (/dev/shm) where that exists.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <unistd.h>

namespace gfxcore::fuzz {

class InputFile {
 public:
  static InputFile& instance() {
    static InputFile file;
    return file;
  }

  // Replaces the content of the file `name` (its extension may pick a reader) with `data`;
  // returns its path.
  std::string write(const std::uint8_t* data, std::size_t size, const std::string& name) {
    const std::string path = m_dir + "/" + name;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) std::abort();
    for (std::size_t done = 0; done < size;) {
      const ssize_t n = ::write(fd, data + done, size - done);
      if (n <= 0) std::abort();
      done += std::size_t(n);
    }
    ::close(fd);
    if (!m_last.empty() && m_last != path) ::unlink(m_last.c_str());
    m_last = path;
    return path;
  }

  ~InputFile() {
    if (!m_last.empty()) ::unlink(m_last.c_str());
    ::rmdir(m_dir.c_str());
  }

 private:
  InputFile() {
    // A fresh folder per process: relative URIs in the input resolve inside it, and
    // parallel fuzzers never share a file.
    const char* base = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp");
    std::string templ = std::string(base) + "/gfxcore-fuzz-XXXXXX";
    if (::mkdtemp(templ.data()) == nullptr) std::abort();
    m_dir = templ;
  }

  std::string m_dir, m_last;
};

}  // namespace gfxcore::fuzz
