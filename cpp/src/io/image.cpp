// Image files through OpenImageIO (gfxcore/io.h).
#include <gfxcore/io.h>

#include "file_access.h"
#include "image_decode.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace gfxcore::io {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, const std::string& why) {
  throw std::runtime_error(what + " '" + path + "': " + (why.empty() ? std::string("unknown error") : why));
}

// Pixels as stored: no premultiplication by alpha (OpenImageIO's default for PNG).
OIIO::ImageSpec read_config() {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  return config;
}

// The header's claims against the limits of image_decode.h, before any pixel is allocated.
void check_spec(const OIIO::ImageSpec& spec, std::uint64_t bytes, std::uint64_t max_bytes, const std::string& path,
                const char* what) {
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) fail(path, what, "empty image");
  const std::string size = std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" +
                           std::to_string(spec.nchannels);
  if (spec.width > kMaxImageSize || spec.height > kMaxImageSize || spec.depth > 1)
    fail(path, what, "image of " + size + " is larger than " + std::to_string(kMaxImageSize) + " pixels on a side");
  if (spec.nchannels > kMaxImageChannels)
    fail(path, what, "image of " + size + " has more than " + std::to_string(kMaxImageChannels) + " channels");
  if (bytes > std::min(max_bytes, kMaxImageBytes))
    fail(path, what, "image of " + size + " would decode to more than " + std::to_string(std::min(max_bytes, kMaxImageBytes)) +
                         " bytes");
}

Image read_pixels(OIIO::ImageInput& in, const std::string& path, const char* what, std::uint64_t max_bytes) {
  const OIIO::ImageSpec& spec = in.spec();
  const bool u8 = spec.format == OIIO::TypeDesc::UINT8;
  const std::uint64_t bytes = std::uint64_t(std::max(spec.width, 0)) * std::uint64_t(std::max(spec.height, 0)) *
                              std::uint64_t(std::max(spec.nchannels, 0)) * (u8 ? 1 : 4);
  check_spec(spec, bytes, max_bytes, path, what);
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = spec.nchannels;
  img.type = u8 ? PixelType::u8 : PixelType::f32;
  const OIIO::TypeDesc out = u8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
  img.bytes.resize(std::size_t(bytes));
  if (!in.read_image(0, 0, 0, img.channels, out, img.bytes.data())) fail(path, what, in.geterror());
  in.close();
  return img;
}

// The file name extension OpenImageIO picks its reader by, from the data's signature.
const char* extension_of(const std::uint8_t* data, std::size_t size) {
  auto starts = [&](const char* magic, std::size_t n) { return size >= n && std::memcmp(data, magic, n) == 0; };
  if (starts("\x89PNG\r\n\x1a\n", 8)) return ".png";
  if (starts("\xff\xd8\xff", 3)) return ".jpg";
  if (size >= 12 && starts("RIFF", 4) && std::memcmp(data + 8, "WEBP", 4) == 0) return ".webp";
  if (starts("BM", 2)) return ".bmp";
  if (starts("GIF8", 4)) return ".gif";
  return nullptr;
}

// CRC-32 of PNG chunks (ISO 3309, the polynomial reflected: 0xEDB88320).
std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t big_endian(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

// The chunk structure of a PNG: every chunk inside the data with a correct CRC, up to IEND.
// OpenImageIO 2.4 reports a read past the end or a bad CRC through libpng, which prints to
// stderr and longjmps over C++ objects (leaking them); checked here first, that does not
// happen for truncated or corrupted chunk structure. Returns what is wrong, or "".
std::string png_structure_error(const std::uint8_t* data, std::size_t size) {
  for (std::size_t at = 8;;) {
    if (size - at < 12) return "truncated PNG (no IEND chunk)";
    const std::uint32_t length = big_endian(data + at);
    if (length > 0x7FFFFFFFu || size - at - 12 < length) return "truncated PNG (a chunk runs past the end)";
    if (crc32(data + at + 4, std::size_t(length) + 4) != big_endian(data + at + 8 + length))
      return "corrupt PNG (chunk CRC mismatch)";
    if (std::memcmp(data + at + 4, "IEND", 4) == 0) return "";
    at += 12 + std::size_t(length);
  }
}

std::uint32_t little_endian(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

// The OpenEXR header bytes read_image looks at before OpenEXR opens the file.
constexpr std::size_t kMaxExrHeaderBytes = std::size_t(1) << 24;
// Tiles a part may declare: OpenEXR sizes a part's offset table (8 bytes a tile) from them.
constexpr std::int64_t kMaxExrTiles = std::int64_t(1) << 22;

// The data window and tile size of every part of an OpenEXR file (the first `size` bytes of
// it; `whole`: all of it), checked before OpenEXR opens it: its open() allocates offset
// tables sized from them, so a header of a few hundred bytes could ask for gigabytes.
// An attribute is allocated at its declared size before it is read, so one that runs past
// the file's end is refused too. Returns what is wrong, or "".
std::string exr_header_error(const std::uint8_t* data, std::size_t size, bool whole) {
  const std::string cut = whole ? "truncated OpenEXR header"
                                : "OpenEXR headers longer than " + std::to_string(kMaxExrHeaderBytes) + " bytes";
  if (size < 8) return cut;
  const bool multipart = (little_endian(data + 4) & 0x1000) != 0;
  std::size_t at = 8;
  auto text = [&](std::string& out) {
    const void* end = std::memchr(data + at, 0, size - at);
    if (end == nullptr) return false;
    const auto* e = static_cast<const std::uint8_t*>(end);
    out.assign(reinterpret_cast<const char*>(data + at), reinterpret_cast<const char*>(e));
    at = std::size_t(e - data) + 1;
    return true;
  };
  for (;;) {  // one header per part
    std::int64_t width = 0, height = 0, tile_w = 0, tile_h = 0;
    bool window = false, tiled = false;
    for (std::string name, type;;) {
      if (at >= size || !text(name)) return cut;
      if (name.empty()) break;
      if (!text(type) || size - at < 4) return cut;
      const std::uint32_t n = little_endian(data + at);
      at += 4;
      if (n > size - at)
        return whole ? "an OpenEXR attribute of " + std::to_string(n) + " bytes runs past the end of the file" : cut;
      const std::uint8_t* v = data + at;
      at += n;
      if (name == "dataWindow" && type == "box2i" && n == 16) {
        auto i32 = [&](int k) { return std::int64_t(std::int32_t(little_endian(v + 4 * k))); };
        width = i32(2) - i32(0) + 1, height = i32(3) - i32(1) + 1, window = true;
      } else if (name == "tiles" && type == "tiledesc" && n == 9) {
        tile_w = little_endian(v), tile_h = little_endian(v + 4), tiled = true;
      }
    }
    if (window && (width < 1 || height < 1 || width > kMaxImageSize || height > kMaxImageSize))
      return "OpenEXR data window of " + std::to_string(width) + "x" + std::to_string(height) + " (at most " +
             std::to_string(kMaxImageSize) + " pixels a side)";
    if (window && tiled) {
      if (tile_w < 1 || tile_h < 1) return "OpenEXR tiles of " + std::to_string(tile_w) + "x" + std::to_string(tile_h);
      const std::int64_t tiles = ((width + tile_w - 1) / tile_w) * ((height + tile_h - 1) / tile_h);
      if (tiles > kMaxExrTiles)
        return "OpenEXR image of " + std::to_string(tiles) + " tiles (at most " + std::to_string(kMaxExrTiles) + ")";
    }
    if (!multipart || at >= size || data[at] == 0) return "";  // a multi-part file ends its headers with a 0
  }
}

// OpenImageIO's readers may throw past their error reporting (its GIF probe of an unknown
// signature: std::length_error); such logic errors become the runtime_error of a bad file.
template <class F>
Image guarded(const std::string& path, const char* what, F&& read) {
  try {
    return read();
  } catch (const std::logic_error& e) {
    fail(path, what, std::string("OpenImageIO failed: ") + e.what());
  }
}

Image decode_checked(const std::string& label, const std::uint8_t* data, std::size_t size, std::uint64_t max_bytes) {
  const char* ext = extension_of(data, size);
  if (ext == nullptr) fail(label, "cannot decode", "not a PNG, JPEG, WebP, BMP or GIF image");
  if (std::strcmp(ext, ".png") == 0)
    if (const std::string why = png_structure_error(data, size); !why.empty()) fail(label, "cannot decode", why);
  // OpenImageIO 2.4 takes the proxy from the open() configuration (it resets one given to
  // create() alone).
  OIIO::Filesystem::IOMemReader reader(data, size);
  OIIO::ImageSpec config = read_config();
  void* proxy = &reader;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  const std::string name = std::string("memory") + ext;
  auto in = OIIO::ImageInput::create(name, false, &config, &reader);
  if (!in) fail(label, "cannot decode", OIIO::geterror());
  OIIO::ImageSpec opened;
  if (!in->open(name, opened, config)) fail(label, "cannot decode", in->geterror());
  return read_pixels(*in, label, "cannot decode", max_bytes);
}

}  // namespace

Image read_image(const std::string& path) {
  // A FIFO or a device (/dev/zero) would block or stream forever inside OpenImageIO.
  std::uint64_t size = 0;
  const std::string why = files::regular_file_problem(path, std::numeric_limits<std::uint64_t>::max(), size);
  if (!why.empty()) fail(path, "cannot read", why);
  // PNGs are decoded from memory after the chunk check, so libpng never longjmps over
  // OpenImageIO's objects (see png_structure_error).
  char magic[8] = {};
  std::ifstream(path, std::ios::binary).read(magic, sizeof magic);
  if (std::memcmp(magic, "\x89PNG\r\n\x1a\n", 8) == 0) {
    std::vector<unsigned char> bytes;
    if (const std::string problem = files::read_regular_file(path, kMaxImageBytes, bytes); !problem.empty())
      fail(path, "cannot read", problem);
    return guarded(path, "cannot read", [&] { return decode_checked(path, bytes.data(), bytes.size(), kMaxImageBytes); });
  }
  if (std::memcmp(magic, "\x76\x2f\x31\x01", 4) == 0) {
    std::vector<char> head(std::size_t(std::min<std::uint64_t>(size, kMaxExrHeaderBytes)));
    std::ifstream(path, std::ios::binary).read(head.data(), std::streamsize(head.size()));
    const std::string problem =
        exr_header_error(reinterpret_cast<const std::uint8_t*>(head.data()), head.size(), head.size() == size);
    if (!problem.empty()) fail(path, "cannot read", problem);
  }
  return guarded(path, "cannot read", [&] {
    const OIIO::ImageSpec config = read_config();
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) fail(path, "cannot read", OIIO::geterror());
    return read_pixels(*in, path, "cannot read", kMaxImageBytes);
  });
}

Image decode_image(const std::string& label, const std::uint8_t* data, std::size_t size, std::uint64_t max_bytes) {
  return guarded(label, "cannot decode", [&] { return decode_checked(label, data, size, max_bytes); });
}

namespace {

// libjpeg's JPEG_MAX_DIMENSION: past it libjpeg's error handler ends the process.
constexpr int kMaxJpegSize = 65500;

[[noreturn]] void fail_write(const std::string& path, const std::string& why) {
  throw FileError("cannot write '" + path + "': " + (why.empty() ? std::string("unknown error") : why));
}

// The writer for the path's extension, after the folder it goes to was found writable.
std::unique_ptr<OIIO::ImageOutput> writer_for(const std::string& path) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) fail_write(path, OIIO::geterror());
  const std::filesystem::path file(path);
  const std::filesystem::path folder = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) fail_write(path, "it is a folder");
  if (!std::filesystem::exists(folder, ec)) fail_write(path, "the folder '" + folder.string() + "' does not exist");
  if (!std::filesystem::is_directory(folder, ec)) fail_write(path, "'" + folder.string() + "' is not a folder");
  if (::access(folder.c_str(), W_OK | X_OK) != 0)
    fail_write(path, "the folder '" + folder.string() + "' is not writable: " + std::strerror(errno));
  return out;
}

// The encoded file, in memory: the encoders never see a file system error, which libjpeg
// would answer by ending the process and libpng and the BMP writer by a truncated file.
std::vector<unsigned char> encode(OIIO::ImageOutput& out, const std::string& path, const void* pixels, int width,
                                  int height, int channels, PixelType type) {
  const std::string format = out.format_name();
  if (format == "jpeg" && (width > kMaxJpegSize || height > kMaxJpegSize))
    fail_write(path, "JPEG holds at most " + std::to_string(kMaxJpegSize) + " pixels on a side, got " +
                         std::to_string(width) + "x" + std::to_string(height));
  // Floats stay floats where the format holds them; 8-bit formats get 8 bits.
  const bool float_file = format == "openexr" || format == "hdr" || format == "tiff";
  const OIIO::TypeDesc stored = type == PixelType::u8 || !float_file ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
  OIIO::ImageSpec spec(width, height, channels, stored);
  spec.attribute("oiio:UnassociatedAlpha", 1);  // the pixels are not premultiplied
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  if (!out.set_ioproxy(&proxy)) fail_write(path, "the " + format + " writer cannot encode to memory");
  if (!out.open(path, spec)) fail_write(path, out.geterror());
  const OIIO::TypeDesc given = type == PixelType::u8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
  if (!out.write_image(given, pixels)) fail_write(path, out.geterror());
  if (!out.close()) fail_write(path, out.geterror());
  return bytes;
}

// A temporary file in the target's folder (rename is atomic only within one file system),
// created exclusively so that concurrent writes of one path never share one.
std::pair<int, std::string> create_temporary(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path file(path);
  for (int attempt = 0;; ++attempt) {
    std::filesystem::path tmp = file;
    tmp.replace_filename("." + file.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                         std::to_string(counter++));
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return {fd, tmp.string()};
    if (errno != EEXIST || attempt == 100)
      fail_write(path, std::string("cannot create a temporary file: ") + std::strerror(errno));
  }
}

// Writes the bytes to a temporary file, flushes them to the disk and renames the file into
// place: the path holds the old file or the whole new one, never a part.
void replace_file(const std::string& path, const std::vector<unsigned char>& bytes) {
  const auto created = create_temporary(path);
  int fd = created.first;
  const std::string& tmp = created.second;
  auto abandon = [&](const char* step) {
    const std::string why = std::string(step) + ": " + std::strerror(errno);
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    fail_write(path, why);
  };
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) abandon("write failed");
    done += std::size_t(n);
  }
  if (::fsync(fd) != 0) abandon("fsync failed");
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0) abandon("close failed");
  if (::rename(tmp.c_str(), path.c_str()) != 0) abandon("rename failed");
}

}  // namespace

void check_image_output(const std::string& path) { writer_for(path); }

void write_image(const std::string& path, const void* pixels, int width, int height, int channels, PixelType type) {
  if (width <= 0 || height <= 0 || channels <= 0 || channels > 4 || pixels == nullptr)
    throw std::invalid_argument("write_image: need width, height > 0 and 1 to 4 channels, got " + std::to_string(width) +
                                "x" + std::to_string(height) + "x" + std::to_string(channels));
  auto out = writer_for(path);
  replace_file(path, encode(*out, path, pixels, width, height, channels, type));
}

}  // namespace gfxcore::io
