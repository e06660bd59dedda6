// libFuzzer target: gfxcore::io::load_gltf over one .gltf or .glb file (issue 22).
// Any std::runtime_error (FileError included) is the documented way to reject input;
// everything else (a sanitizer report, another exception, a crash) is a finding.
#include "fuzz_input.h"

#include <gfxcore/io.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The loader tells .glb from .gltf by the data's magic, not by the name.
  const std::string path = gfxcore::fuzz::InputFile::instance().write(data, size, "input.gltf");
  try {
    const gfxcore::RenderScene scene = gfxcore::io::load_gltf(path);
    (void)scene;
  } catch (const std::runtime_error&) {
  }
  return 0;
}
