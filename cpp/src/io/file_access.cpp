// Regular files and confinement to folders (see file_access.h).
#include "file_access.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace gfxcore::io::files {
namespace fs = std::filesystem;
namespace {

// What fstat says against being read as a regular file of at most max_bytes bytes.
std::string stat_problem(const struct stat& st, std::uint64_t max_bytes) {
  if (!S_ISREG(st.st_mode)) return S_ISDIR(st.st_mode) ? "it is a folder" : "it is not a regular file";
  if (st.st_size == 0) return "is empty";
  if (std::uint64_t(st.st_size) > max_bytes)
    return "is larger than the limit of " + std::to_string(max_bytes) + " bytes";
  return "";
}

// Closes a descriptor on every path out of read_regular_file.
struct Descriptor {
  int fd;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

// `inner` lies strictly inside `root`, compared component by component (so /a/bc is not
// inside /a/b, as a string prefix test would say).
bool strictly_inside(const fs::path& inner, const fs::path& root) {
  auto i = inner.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++i) {
    if (r->empty()) continue;  // the empty last component of a path ending in '/'
    if (i == inner.end() || *i != *r) return false;
  }
  return i != inner.end();
}

}  // namespace

std::string regular_file_problem(const std::string& path, std::uint64_t max_bytes, std::uint64_t& size) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return std::string("cannot open: ") + std::strerror(errno);
  size = std::uint64_t(st.st_size);
  return stat_problem(st, max_bytes);
}

std::string read_regular_file(const std::string& path, std::uint64_t max_bytes, std::vector<unsigned char>& out) {
  // O_NONBLOCK: opening a FIFO would otherwise wait for a writer before fstat can refuse it.
  const Descriptor d{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (d.fd < 0) return std::string("cannot open: ") + std::strerror(errno);
  struct stat st;
  if (::fstat(d.fd, &st) != 0) return std::string("cannot open: ") + std::strerror(errno);
  if (std::string why = stat_problem(st, max_bytes); !why.empty()) return why;
  out.resize(std::size_t(st.st_size));
  for (std::size_t at = 0; at < out.size();) {
    const ssize_t n = ::read(d.fd, out.data() + at, out.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return std::string("cannot read: ") + std::strerror(errno);
    if (n == 0) return "cannot read: the file shrank while being read";
    at += std::size_t(n);
  }
  return "";
}

Confinement::Confinement(const std::string& model_path, const std::vector<std::string>& allow_paths) {
  std::error_code ec;
  const fs::path folder = fs::absolute(fs::path(model_path), ec).parent_path();
  fs::path root = fs::canonical(folder, ec);
  if (ec) root = folder.lexically_normal();  // the model file's own open reports the problem
  m_base = root.string();
  m_roots.push_back(root);
  for (const std::string& a : allow_paths) {
    fs::path allowed = fs::canonical(fs::path(a), ec);
    if (ec || !fs::is_directory(allowed, ec))
      throw std::invalid_argument("load_gltf: allow_paths entry '" + a + "' is not an existing folder");
    m_roots.push_back(std::move(allowed));
  }
}

std::string Confinement::resolve(const std::string& uri, std::string& why) const {
  auto refuse = [&why](const char* reason) {
    why = reason;
    return std::string();
  };
  if (uri.empty()) return refuse("is an empty URI");
  // open() would stop at a NUL byte (from %00) and so open another file than the one checked.
  if (uri.find('\0') != std::string::npos) return refuse("contains a NUL byte");
  std::error_code ec;
  const fs::path resolved = fs::weakly_canonical(m_roots[0] / uri, ec);  // an absolute URI replaces the base
  if (ec) return refuse("cannot be resolved (a symlink loop or an unreadable folder)");
  for (const fs::path& root : m_roots)
    if (strictly_inside(resolved, root)) return resolved.string();
  return refuse(m_roots.size() == 1 ? "lies outside the model's folder (allow_paths can allow other folders)"
                                    : "lies outside the model's folder and the allowed folders");
}

std::string percent_decoded(const std::string& uri) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;  // as tinygltf: a non-hex digit counts as 0
  };
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && i + 2 < uri.size()) {
      out += char(hex(uri[i + 1]) << 4 | hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

}  // namespace gfxcore::io::files
