// Embree 3 / Embree 4 differences, the only ones the backend meets: the header path,
// the intersect/occluded argument (an RTCIntersectContext in 3, optional argument
// structs in 4). Included only by files in cpp/src/embree/.
#pragma once

#include "build_config.h"

#if GFXCORE_EMBREE_MAJOR == 4
#include <embree4/rtcore.h>
#elif GFXCORE_EMBREE_MAJOR == 3
#include <embree3/rtcore.h>
#else
#error "cpp/src/embree is compiled only when gfxcore is built with Embree"
#endif

namespace gfxcore::detail::embree {

inline void intersect1(RTCScene scene, RTCRayHit& rayhit) {
#if GFXCORE_EMBREE_MAJOR == 4
  rtcIntersect1(scene, &rayhit, nullptr);
#else
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcIntersect1(scene, &context, &rayhit);
#endif
}

inline void occluded1(RTCScene scene, RTCRay& ray) {
#if GFXCORE_EMBREE_MAJOR == 4
  rtcOccluded1(scene, &ray, nullptr);
#else
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcOccluded1(scene, &context, &ray);
#endif
}

}  // namespace gfxcore::detail::embree
