// Embree 3 / Embree 4 differences, the only ones the backend meets: the header path,
// the intersect/occluded argument (an RTCIntersectContext in 3, optional argument
// structs in 4), and how a batch of rays is traced in one call: Embree 3's stream API
// (rtcIntersect1M / rtcOccluded1M) is gone from Embree 4, which gets packets of 8
// (rtcIntersect8 / rtcOccluded8 with valid masks) instead. The packet path is compiled
// under both versions. Included only by files in cpp/src/embree/.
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

// `coherent`: the rays are flagged coherent (RTC_INTERSECT_CONTEXT_FLAG_COHERENT in 3,
// RTC_RAY_QUERY_FLAG_COHERENT in 4), else incoherent (the default of both).
inline void intersect8(const int* valid, RTCScene scene, RTCRayHit8& packet, bool coherent) {
#if GFXCORE_EMBREE_MAJOR == 4
  RTCIntersectArguments args;
  rtcInitIntersectArguments(&args);
  if (coherent) args.flags = RTC_RAY_QUERY_FLAG_COHERENT;
  rtcIntersect8(valid, scene, &packet, &args);
#else
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherent) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect8(valid, scene, &context, &packet);
#endif
}

inline void occluded8(const int* valid, RTCScene scene, RTCRay8& packet, bool coherent) {
#if GFXCORE_EMBREE_MAJOR == 4
  RTCOccludedArguments args;
  rtcInitOccludedArguments(&args);
  if (coherent) args.flags = RTC_RAY_QUERY_FLAG_COHERENT;
  rtcOccluded8(valid, scene, &packet, &args);
#else
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherent) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded8(valid, scene, &context, &packet);
#endif
}

// Lane i of a packet from / to the single-ray layout.
template <class Packet>
inline void put_ray(Packet& p, int i, const RTCRay& r) {
  p.org_x[i] = r.org_x, p.org_y[i] = r.org_y, p.org_z[i] = r.org_z, p.tnear[i] = r.tnear;
  p.dir_x[i] = r.dir_x, p.dir_y[i] = r.dir_y, p.dir_z[i] = r.dir_z, p.time[i] = r.time;
  p.tfar[i] = r.tfar, p.mask[i] = r.mask, p.id[i] = r.id, p.flags[i] = r.flags;
}

// Packets of 8 over rays[0 .. n); lanes past n are invalid.
inline void intersect_packets(RTCScene scene, RTCRayHit* rays, unsigned n, bool coherent) {
  for (unsigned first = 0; first < n; first += 8) {
    RTCRayHit8 p;
    alignas(32) int valid[8];  // Embree wants the mask aligned like the packet
    for (int i = 0; i < 8; ++i) {
      valid[i] = first + unsigned(i) < n ? -1 : 0;
      const RTCRayHit& r = rays[valid[i] ? first + unsigned(i) : first];
      put_ray(p.ray, i, r.ray);
      p.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      p.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    intersect8(valid, scene, p, coherent);
    for (unsigned i = 0; i < 8 && first + i < n; ++i) {
      RTCRayHit& r = rays[first + i];
      r.ray.tfar = p.ray.tfar[i];
      r.hit.u = p.hit.u[i], r.hit.v = p.hit.v[i];
      r.hit.primID = p.hit.primID[i], r.hit.geomID = p.hit.geomID[i], r.hit.instID[0] = p.hit.instID[0][i];
    }
  }
}

inline void occluded_packets(RTCScene scene, RTCRay* rays, unsigned n, bool coherent) {
  for (unsigned first = 0; first < n; first += 8) {
    RTCRay8 p;
    alignas(32) int valid[8];  // Embree wants the mask aligned like the packet
    for (int i = 0; i < 8; ++i) {
      valid[i] = first + unsigned(i) < n ? -1 : 0;
      put_ray(p, i, rays[valid[i] ? first + unsigned(i) : first]);
    }
    occluded8(valid, scene, p, coherent);
    for (unsigned i = 0; i < 8 && first + i < n; ++i) rays[first + i].tfar = p.tfar[i];
  }
}

// Closest hits of rays[0 .. n) in one call: the stream API where it exists (Embree 3),
// else packets of 8. Rays come in with geomID = instID[0] = RTC_INVALID_GEOMETRY_ID.
inline void intersect_batch(RTCScene scene, RTCRayHit* rays, unsigned n, bool coherent) {
#if GFXCORE_EMBREE_MAJOR == 4
  intersect_packets(scene, rays, n, coherent);
#else
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherent) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect1M(scene, &context, rays, n, sizeof(RTCRayHit));
#endif
}

// Any hit of rays[0 .. n): tfar becomes -inf for an occluded ray.
inline void occluded_batch(RTCScene scene, RTCRay* rays, unsigned n, bool coherent) {
#if GFXCORE_EMBREE_MAJOR == 4
  occluded_packets(scene, rays, n, coherent);
#else
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherent) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded1M(scene, &context, rays, n, sizeof(RTCRay));
#endif
}

}  // namespace gfxcore::detail::embree
