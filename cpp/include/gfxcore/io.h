// gfxcore/io.h: reading and writing images through OpenImageIO (library gfxcore::io).
//
// A separate library (libgfxcore_io) so that programs that do not touch image files do
// not load OpenImageIO and its dependencies. Pixels are row-major (height, width,
// channels), row 0 at the top of the image. Thread safety: calls may run concurrently.
#pragma once

#include <gfxcore/export.h>

#include <cstdint>
#include <string>
#include <vector>

namespace gfxcore::io {

enum class PixelType { u8, f32 };

struct Image {
  int width = 0, height = 0, channels = 0;
  PixelType type = PixelType::u8;
  std::vector<std::uint8_t> bytes;  // width * height * channels elements of `type`
};

// Reads the first subimage of any format OpenImageIO reads (PNG, JPEG, EXR, HDR, TIFF, ...).
// 8-bit files give u8 pixels (values as stored, e.g. sRGB-encoded); every other bit depth
// gives f32 (integers normalized to [0, 1], floating point as stored). Throws
// std::runtime_error naming the file and OpenImageIO's reason.
GFXCORE_API Image read_image(const std::string& path);

// Writes pixels; the format follows the file extension. f32 pixels go to 8-bit formats
// (PNG, JPEG) clamped to [0, 1] and rounded; EXR and HDR keep floats. Throws
// std::invalid_argument for bad sizes, std::runtime_error naming the file on failure.
GFXCORE_API void write_image(const std::string& path, const void* pixels, int width, int height, int channels,
                             PixelType type);

}  // namespace gfxcore::io
