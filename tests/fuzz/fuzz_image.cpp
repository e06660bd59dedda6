// libFuzzer target: gfxcore::io::read_image over one image file of any format (issue 22).
// Any std::runtime_error is the documented way to reject input; everything else is a finding.
#include "fuzz_input.h"

#include <gfxcore/io.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace {

// A name whose extension matches the data's signature, so that OpenImageIO opens the
// matching reader first (with an unknown extension it tries every reader it has).
const char* name_for(const std::uint8_t* d, std::size_t n) {
  auto starts = [&](const char* magic, std::size_t k) { return n >= k && std::memcmp(d, magic, k) == 0; };
  if (starts("\x89PNG", 4)) return "input.png";
  if (starts("\xff\xd8\xff", 3)) return "input.jpg";
  if (starts("v/1\x01", 4)) return "input.exr";
  if (starts("#?", 2)) return "input.hdr";
  if (starts("II*\0", 4) || starts("MM\0*", 4)) return "input.tif";
  if (starts("BM", 2)) return "input.bmp";
  if (starts("GIF8", 4)) return "input.gif";
  if (starts("P", 1) && n > 1 && d[1] >= '1' && d[1] <= '6') return "input.ppm";
  if (n >= 12 && starts("RIFF", 4) && std::memcmp(d + 8, "WEBP", 4) == 0) return "input.webp";
  return "input.tga";  // TGA has no signature
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gfxcore::fuzz::InputFile::instance().write(data, size, name_for(data, size));
  try {
    const gfxcore::io::Image image = gfxcore::io::read_image(path);
    (void)image;
  } catch (const std::runtime_error&) {
  }
  return 0;
}
