// Decoding an encoded image (PNG, JPEG, ...) held in memory, for the glTF loader.
#pragma once

#include <gfxcore/io.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace gfxcore::io {

// What an image file may claim, checked from its header before any pixel is allocated or
// decoded (read_image and the glTF loader): 2^16 on a side (JPEG's own limit, 65500, fits;
// a Texture takes up to 2^15), more channels than any colour or AOV layout needs, and
// decoded pixels of at most 2 GiB.
constexpr int kMaxImageSize = 1 << 16;
constexpr int kMaxImageChannels = 16;
constexpr std::uint64_t kMaxImageBytes = std::uint64_t(1) << 31;

// Same pixel rules as read_image. `label` names the image in errors (file and image);
// the format is recognised from the data's signature; the decoded pixels may take at most
// `max_bytes` (and kMaxImageBytes), checked from the header. Throws std::runtime_error.
Image decode_image(const std::string& label, const std::uint8_t* data, std::size_t size, std::uint64_t max_bytes);

}  // namespace gfxcore::io
