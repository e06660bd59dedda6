// gfxcore/build_info.h: what this libgfxcore was built with.
#pragma once

#include <gfxcore/export.h>

namespace gfxcore {

struct BuildInfo {
  const char* version;      // gfxcore's version, e.g. "0.1.0"
  const char* compiler;     // compiler id and version
  const char* build_type;   // CMake build type
  bool avx2_kernels;        // whether the AVX2 variants were compiled in
  const char* embree;       // Embree version built against, "" when built without it
  const char* tbb;          // oneTBB version
  const char* glm;          // GLM version
  const char* openimageio;  // OpenImageIO version
  const char* tinygltf;     // tinygltf version
  bool avx512_kernels;      // whether the AVX-512 variants were compiled in (last, so that
                            // the fields before it keep their offsets)
};

// Static strings, valid for the life of the process.
GFXCORE_API const BuildInfo& build_info() noexcept;

// The version that the loaded Embree library reports for a freshly created device, or
// "" when gfxcore was built without Embree. Creates and releases an Embree device
// (milliseconds); throws std::runtime_error if Embree cannot create one.
GFXCORE_API const char* embree_runtime_version();

}  // namespace gfxcore
