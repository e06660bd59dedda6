#include <gfxcore/build_info.h>
#include <gfxcore/version.h>

#include "build_config.h"

namespace gfxcore {

const BuildInfo& build_info() noexcept {
  static const BuildInfo info{
      GFXCORE_VERSION_STRING,       GFXCORE_BUILD_COMPILER,    GFXCORE_BUILD_TYPE,
      GFXCORE_HAVE_AVX2 != 0,       GFXCORE_BUILD_EMBREE_VERSION, GFXCORE_BUILD_TBB_VERSION,
      GFXCORE_BUILD_GLM_VERSION,    GFXCORE_BUILD_OIIO_VERSION, GFXCORE_BUILD_TINYGLTF_VERSION,
      GFXCORE_HAVE_AVX512 != 0,
  };
  return info;
}

#if GFXCORE_EMBREE_MAJOR == 0
const char* embree_runtime_version() { return ""; }
#endif

}  // namespace gfxcore
