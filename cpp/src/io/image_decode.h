// Decoding an encoded image (PNG, JPEG, ...) held in memory, for the glTF loader.
#pragma once

#include <gfxcore/io.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace gfxcore::io {

// Largest width or height accepted from a file (the Texture limit), checked from the header
// before any pixel is decoded.
constexpr int kMaxImageSize = 1 << 15;

// Same pixel rules as read_image. `label` names the image in errors (file and image);
// the format is recognised from the data's signature. Throws std::runtime_error.
Image decode_image(const std::string& label, const std::uint8_t* data, std::size_t size);

}  // namespace gfxcore::io
