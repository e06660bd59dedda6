// The native two-level traversal, written once over the lane width W (W = 1 scalar,
// W = 8 AVX2) and compiled by trace_scalar.cpp and trace_avx2.cpp. A ray is traced
// alone through 8-wide nodes (bvh/wide_bvh.h): the 8 child boxes of a node are tested
// kWide / W lanes at a time with Ize's robust slab test (bvh/intersect.h), the children
// hit are visited nearest first (sorted by entry distance, on an explicit stack), and
// entries farther than the closest hit found when they pop are skipped (in a scene of
// one large mesh, 8 rays' walks advance in turns to overlap their memory waits). The lane
// operations round identically in every width, so both variants visit the same nodes
// in the same order and return bit-identical hits. Among hits at equal t the least
// (inst_id, geom_id, prim_id) wins (`better`), whatever the visiting order, so the
// packet traversal (trace_packet_kernel.h) returns the same hits as this one.
#pragma once

#include "bvh/build.h"
#include "bvh/intersect.h"
#include "scene/trace.h"
#include "simd/vfloat.h"

#include <cstddef>
#include <cstdint>

namespace gfxcore::GFXCORE_ISA {

using detail::kWide;
using detail::WideNode;

// A path from the root passes at most kMaxDepth binary nodes, hence at most as many
// wide nodes; each wide node on it leaves at most kWide - 1 deferred siblings.
inline constexpr int kWideStackSize = (kWide - 1) * detail::kMaxDepth + 1;

// The slab test's per-ray constants, broadcast to W lanes.
template <int W>
struct WideBoxRay {
  simd::vfloat<W> o[3], inv[3];
  int near_is_hi[3];
};

template <int W>
inline WideBoxRay<W> make_wide_box_ray(const float o[3], const float d[3]) {
  const BoxRay r = make_box_ray(o, d);
  WideBoxRay<W> w;
  for (int k = 0; k < 3; ++k) {
    w.o[k] = simd::vfloat<W>::broadcast(r.o[k]);
    w.inv[k] = simd::vfloat<W>::broadcast(r.inv[k]);
    w.near_is_hi[k] = r.near_is_hi[k];
  }
  return w;
}

// Ize's test (intersect_box) on all children of `n`: returns a bit per child hit
// within [tnear, tfar] and each child's entry distance in dist.
template <int W>
inline unsigned intersect_children(const WideNode& n, const WideBoxRay<W>& r, float tnear, float tfar,
                                   float* dist) {
  using vf = simd::vfloat<W>;
  const vf scale = vf::broadcast(kFarScale);
  unsigned mask = 0;
  for (int c = 0; c < kWide; c += W) {
    vf t0 = vf::broadcast(tnear), t1 = vf::broadcast(tfar);
    for (int k = 0; k < 3; ++k) {
      const float* near_plane = r.near_is_hi[k] ? n.hi[k] : n.lo[k];
      const float* far_plane = r.near_is_hi[k] ? n.lo[k] : n.hi[k];
      const vf tn = (vf::load(near_plane + c) - r.o[k]) * r.inv[k];
      const vf tf = (vf::load(far_plane + c) - r.o[k]) * r.inv[k] * scale;
      t0 = max(t0, tn);  // tn > t0 ? tn : t0: a NaN never wins
      t1 = min(t1, tf);
    }
    simd::store(dist + c, t0);
    mask |= simd::bits(t0 <= t1) << c;
  }
  return mask;
}

// The distance up to which boxes are entered once the closest hit so far is at t:
// slightly beyond t, so that a hit whose computed t rounds below the computed entry of
// its own box (a triangle lying in a box face, as in axis-aligned floors) is still
// tested after an equally near hit elsewhere; otherwise the result of such a tie
// would depend on which leaf came first. 2^-16 relative is far above the few ulps by
// which the two computations differ; it only admits boxes whose entry is within
// 0.0015% of the hit.
inline constexpr float kCullMargin = 0x1p-16f;
inline float cull_far(float t) { return t + __builtin_fabsf(t) * kCullMargin; }

struct StackEntry {
  std::uint32_t child, count;  // as in WideNode: count > 0 is a leaf
  float entry;
};

// Starts the memory loads of the cache lines of [p, p + bytes), so that the misses of
// several children overlap.
inline void prefetch(const void* p, std::size_t bytes) {
  const std::uintptr_t first = reinterpret_cast<std::uintptr_t>(p) & ~std::uintptr_t(63);
  const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(p) + bytes;
  for (std::uintptr_t line = first; line < end; line += 64) __builtin_prefetch(reinterpret_cast<const void*>(line));
}

// One ray's traversal state: the slab test's constants, its [tnear, tfar] (tfar shrinks
// with the closest hit), the entry visited next and the deferred ones.
template <int W>
struct Walk {
  WideBoxRay<W> r;
  float tnear, tfar;
  StackEntry e;
  int top;
  StackEntry stack[kWideStackSize];
};

// Starts a walk at the root; false when there is nothing to visit (tnear beyond the cull
// distance of tfar).
template <int W>
inline bool walk_start(Walk<W>& w, const float o[3], const float d[3], float tnear, float tfar) {
  w.r = make_wide_box_ray<W>(o, d);
  w.tnear = tnear, w.tfar = tfar;
  w.e = {0, 0, tnear};  // the root
  w.top = 0;
  return tnear <= cull_far(tfar);
}

enum class WalkStep { more, done, stopped };

// The traversal from the root of `nodes`, nearest child first when Ordered, for up to
// `steps` visits (a node or a leaf each) from w.e; false from walk_start means there is
// nothing to visit. A visit tests a leaf, or a node's children (the nearest is visited
// next, the others deferred), then picks the next entry, dropping deferred ones beyond
// the cull distance. `leaf(first, count, tfar)` tests a leaf, shrinks tfar on a hit and
// returns true to stop (any-hit queries, which need no order: any hit in [tnear, tfar]
// answers them, so they skip the sort). `leaf_data`, when not null, holds `leaf_bytes`
// per leaf position (prefetched with the box test). The walk's scalars live in locals
// during the visits (stack stores could alias them in w).
template <int W, bool Ordered, class Leaf>
inline WalkStep walk(const WideNode* nodes, Walk<W>& w, const char* leaf_data, std::size_t leaf_bytes, Leaf&& leaf,
                     int steps) {
  StackEntry e = w.e;  // within the cull distance (walk_start, and below)
  float tfar = w.tfar;
  int top = w.top;
  WalkStep result = WalkStep::more;
  for (;;) {
    if (e.count != 0) {
      if (leaf(e.child, e.count, tfar)) {
        result = WalkStep::stopped;
        break;
      }
    } else {
      const WideNode& n = nodes[e.child];
      alignas(32) float dist[kWide];
      unsigned mask = intersect_children<W>(n, w.r, w.tnear, cull_far(tfar), dist);
      // Children hit, farthest first; among equal distances the lower slot is nearer.
      int order[kWide];
      int hits = 0;
      for (; mask != 0; mask &= mask - 1) {
        const int i = __builtin_ctz(mask);
        if (n.empty_slot(i)) continue;  // entered only by a ray with an infinite origin
        // The loads of every child entered start now, before the ordering.
        if (n.count[i] == 0) prefetch(nodes + n.child[i], sizeof(WideNode));
        else if (leaf_data != nullptr) prefetch(leaf_data + n.child[i] * leaf_bytes, n.count[i] * leaf_bytes);
        if (!Ordered) {
          order[hits++] = i;
          continue;
        }
        int j = hits++;
        for (; j > 0 && dist[order[j - 1]] <= dist[i]; --j) order[j] = order[j - 1];
        order[j] = i;
      }
      for (int j = 0; j + 1 < hits; ++j) w.stack[top++] = {n.child[order[j]], n.count[order[j]], dist[order[j]]};
      if (hits > 0) {  // entered within cull_far(tfar), which has not changed since
        const int i = order[hits - 1];
        e = {n.child[i], n.count[i], dist[i]};
        if (--steps == 0) break;
        continue;
      }
    }
    const float cull = cull_far(tfar);
    while (top > 0 && !(w.stack[top - 1].entry <= cull)) --top;
    if (top == 0) {
      result = WalkStep::done;
      break;
    }
    e = w.stack[--top];
    if (--steps == 0) break;
  }
  w.e = e, w.tfar = tfar, w.top = top;
  return result;
}

// The whole traversal of one ray; true when a leaf stopped it.
template <int W, bool Ordered = true, class Leaf>
bool traverse(const WideNode* nodes, const float o[3], const float d[3], float tnear, float& tfar,
              const char* leaf_data, std::size_t leaf_bytes, Leaf&& leaf) {
  Walk<W> w;
  if (!walk_start<W>(w, o, d, tnear, tfar)) return false;
  const WalkStep step = walk<W, Ordered>(nodes, w, leaf_data, leaf_bytes, leaf, -1);  // -1: no step limit
  tfar = w.tfar;
  return step == WalkStep::stopped;
}

// The watertight test's fallback (Woop, Benthin and Wald), for the lanes in `lanes` whose
// edge functions U, V, W came out exactly 0 in float: recomputed from the same 2x2
// products in double, where they are exact. Shared by the single-ray and packet kernels,
// which must agree bit for bit.
template <int W>
inline void exact_edges(unsigned lanes, simd::vfloat<W> Ax, simd::vfloat<W> Ay, simd::vfloat<W> Bx,
                        simd::vfloat<W> By, simd::vfloat<W> Cx, simd::vfloat<W> Cy, simd::vfloat<W>& U,
                        simd::vfloat<W>& V, simd::vfloat<W>& Wf) {
  alignas(32) float ax[W], ay[W], bx[W], by[W], cx[W], cy[W], u[W], v[W], w[W];
  simd::store(ax, Ax), simd::store(ay, Ay), simd::store(bx, Bx), simd::store(by, By);
  simd::store(cx, Cx), simd::store(cy, Cy), simd::store(u, U), simd::store(v, V), simd::store(w, Wf);
  for (unsigned m = lanes; m != 0; m &= m - 1) {
    const int i = __builtin_ctz(m);
    u[i] = static_cast<float>(double(cx[i]) * double(by[i]) - double(cy[i]) * double(bx[i]));
    v[i] = static_cast<float>(double(ax[i]) * double(cy[i]) - double(ay[i]) * double(cx[i]));
    w[i] = static_cast<float>(double(bx[i]) * double(ay[i]) - double(by[i]) * double(ax[i]));
  }
  U = simd::vfloat<W>::load(u), V = simd::vfloat<W>::load(v), Wf = simd::vfloat<W>::load(w);
}

// The watertight test (intersect_watertight, the same operations in the same order) on
// the triangles of one leaf, W at a time. The leaf's `count` triangles are stored as
// nine runs of `count` floats (v0.x, v0.y, v0.z, v1.x, ... v2.z; TraceGeometry), then
// the run of primitive ids. A triangle is accepted when tnear <= t <= tmax; returns the
// accepted one with the least t, and among equal t the least primitive id, in index,
// t, u, v (the caller compares it with hits in other leaves, `better`).
template <int W>
bool intersect_leaf(const WatertightRay& r, const float* leaf, std::uint32_t count, float tnear, float tmax,
                    std::uint32_t& index, float& t_out, float& u_out, float& v_out) {
  using vf = simd::vfloat<W>;
  const vf o[3] = {vf::broadcast(r.o[0]), vf::broadcast(r.o[1]), vf::broadcast(r.o[2])};
  const vf sx = vf::broadcast(r.sx), sy = vf::broadcast(r.sy), sz = vf::broadcast(r.sz);
  const vf zero = vf::broadcast(0.0f), vnear = vf::broadcast(tnear);
  const float* ids = leaf + 9 * std::size_t(count);
  auto id = [ids](std::uint32_t k) {
    std::uint32_t p;
    __builtin_memcpy(&p, ids + k, sizeof p);
    return p;
  };
  bool found = false;
  for (std::uint32_t c = 0; c < count; c += W) {
    const simd::vmask<W> valid = simd::lanes_below<W>(std::int32_t(c), std::int32_t(count));
    const float* base = leaf + c;
    auto rel = [&](int vertex, int axis) { return simd::load(base + (3 * vertex + axis) * count, valid) - o[axis]; };
    const vf Akz = rel(0, r.kz), Bkz = rel(1, r.kz), Ckz = rel(2, r.kz);
    const vf Ax = rel(0, r.kx) - sx * Akz, Ay = rel(0, r.ky) - sy * Akz;
    const vf Bx = rel(1, r.kx) - sx * Bkz, By = rel(1, r.ky) - sy * Bkz;
    const vf Cx = rel(2, r.kx) - sx * Ckz, Cy = rel(2, r.ky) - sy * Ckz;
    vf U = Cx * By - Cy * Bx, V = Ax * Cy - Ay * Cx, Wf = Bx * Ay - By * Ax;
    const simd::vmask<W> exact = valid & ((U == zero) | (V == zero) | (Wf == zero));
    if (simd::any(exact)) {
      exact_edges<W>(simd::bits(exact), Ax, Ay, Bx, By, Cx, Cy, U, V, Wf);
    }
    const simd::vmask<W> outside =
        ((U < zero) | (V < zero) | (Wf < zero)) & ((U > zero) | (V > zero) | (Wf > zero));
    const vf det = U + V + Wf;
    const simd::vmask<W> inside = valid & !outside & (det != zero);
    if (!simd::any(inside)) continue;  // the usual case: no division for a leaf the ray misses
    const vf T = U * (sz * Akz) + V * (sz * Bkz) + Wf * (sz * Ckz);
    const vf rcp = vf::broadcast(1.0f) / det;
    const vf t = T * rcp;
    const vf vfar = vf::broadcast(tmax);
    const simd::vmask<W> hit = inside & (vnear <= t) & (t <= vfar);
    if (!simd::any(hit)) continue;
    float ts[W];
    simd::store(ts, t);
    int lane = -1;
    for (unsigned m = simd::bits(hit); m != 0; m &= m - 1) {
      const int i = __builtin_ctz(m);
      if (lane < 0 || ts[i] < ts[lane] || (ts[i] == ts[lane] && id(c + i) < id(c + lane))) lane = i;
    }
    if (found && (ts[lane] > t_out || (ts[lane] == t_out && id(c + lane) > id(index)))) continue;
    float us[W], vs[W];
    simd::store(us, V * rcp), simd::store(vs, Wf * rcp);
    index = c + std::uint32_t(lane), t_out = ts[lane], u_out = us[lane], v_out = vs[lane];
    tmax = t_out, found = true;
  }
  return found;
}

// Whether a hit at t on (inst, geom, prim) replaces `best`: a nearer t, or the same t
// and a lexicographically smaller (inst_id, geom_id, prim_id) (inst_id -1, in place,
// first). A total order, so the closest hit does not depend on the visiting order.
inline bool better(const detail::Hit& best, float t, std::int32_t inst, std::int32_t geom, std::int32_t prim) {
  if (best.geom_id < 0 || t < best.t) return true;
  if (t > best.t) return false;
  if (inst != best.inst_id) return inst < best.inst_id;
  if (geom != best.geom_id) return geom < best.geom_id;
  return prim < best.prim_id;
}

// The triangles of one mesh leaf for a ray: on a hit that `better` accepts (any hit for
// AnyHit) records it in best, shrinks tmax and sets found; returns true to stop (AnyHit).
template <int W, bool AnyHit>
inline bool mesh_leaf(const detail::TraceGeometry& g, const WatertightRay& wr, std::int32_t geom_id,
                      std::int32_t inst_id, float tnear, std::uint32_t first, std::uint32_t count, float& tmax,
                      detail::Hit& best, bool& found) {
  std::uint32_t k;
  float t, u, v;
  const float* leaf = g.triangles + detail::kLeafWords * std::size_t(first);
  if (!intersect_leaf<W>(wr, leaf, count, tnear, tmax, k, t, u, v)) return false;
  std::int32_t prim;
  __builtin_memcpy(&prim, leaf + 9 * std::size_t(count) + k, sizeof prim);  // the id run
  if (!AnyHit && !better(best, t, inst_id, geom_id, prim)) return false;
  best = {t, u, v, prim, geom_id, inst_id, leaf + k, count};
  tmax = t;
  found = true;
  return AnyHit;
}

// One geometry in object space; true when it was hit (meaningful for AnyHit).
template <int W, bool AnyHit>
bool trace_geometry(const detail::TraceGeometry& g, std::int32_t geom_id, std::int32_t inst_id, const float o[3],
                    const float d[3], float tnear, float& tfar, detail::Hit& best) {
  bool found = false;
  if (g.triangles != nullptr) {
    const WatertightRay wr = make_watertight_ray(o, d);
    auto triangles = [&](std::uint32_t first, std::uint32_t count, float& tmax) {
      return mesh_leaf<W, AnyHit>(g, wr, geom_id, inst_id, tnear, first, count, tmax, best, found);
    };
    const char* data = reinterpret_cast<const char*>(g.triangles);
    return traverse<W, !AnyHit>(g.nodes, o, d, tnear, tfar, data, detail::kLeafWords * sizeof(float), triangles) ||
           found;
  }
  auto spheres = [&](std::uint32_t first, std::uint32_t count, float& tmax) {
    for (std::uint32_t k = first; k < first + count; ++k) {
      const std::uint32_t p = g.prims[k];
      float t;
      if (!intersect_sphere(o, d, g.spheres + 4 * std::size_t(p), tnear, tmax, t) ||
          !better(best, t, inst_id, geom_id, std::int32_t(p)))
        continue;
      best = {t, 0, 0, std::int32_t(p), geom_id, inst_id};
      tmax = t;
      found = true;
      if (AnyHit) return true;
    }
    return false;
  };
  return traverse<W, !AnyHit>(g.nodes, o, d, tnear, tfar, nullptr, 0, spheres) || found;
}

// The top level over the traced instances; rays of transformed instances are carried
// into object space with the float inverse.
template <int W, bool AnyHit>
bool trace_ray(const detail::TraceScene& s, const detail::Ray& ray, detail::Hit& best) {
  float tfar = ray.tfar;
  auto instances = [&](std::uint32_t first, std::uint32_t count, float& tmax) {
    for (std::uint32_t k = first; k < first + count; ++k) {
      const detail::TracedInstance& ti = s.traced[s.top_prims[k]];
      float o[3], d[3];
      const float *po = ray.o, *pd = ray.d;
      if (!ti.identity) {
        const Point3f ob = ti.to_object.point({ray.o[0], ray.o[1], ray.o[2]});
        const Vector3f db = ti.to_object.vector({ray.d[0], ray.d[1], ray.d[2]});
        o[0] = ob.x, o[1] = ob.y, o[2] = ob.z;
        d[0] = db.x, d[1] = db.y, d[2] = db.z;
        if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;
        po = o, pd = d;
      }
      const detail::TraceGeometry& g = s.geoms[ti.geom];
      if (trace_geometry<W, AnyHit>(g, std::int32_t(ti.geom), ti.inst_id, po, pd, ray.tnear, tmax, best) && AnyHit)
        return true;
    }
    return false;
  };
  if (s.single) return instances(s.top[0].child[0], 1, tfar) || best.geom_id >= 0;  // TraceScene::single
  return traverse<W, !AnyHit>(s.top, ray.o, ray.d, ray.tnear, tfar, nullptr, 0, instances) || best.geom_id >= 0;
}

// Rays walked in turns through a scene of one large mesh in place (TraceScene::interleave):
// one step each (a node or a leaf), so that while one ray waits for its next node from
// memory the others compute. Each ray's own traversal, and so its hit, is that of
// trace_ray. 8 in turns: 4 gave 25% less of the gain on S1, 16 only 3% more for twice
// the stack.
inline constexpr int kInterleave = 8;

// The rays rays[index[j]], j < n (with hits[index[j]] coming in as misses), closest hit
// into hits, or any hit into occluded (AnyHit). False when the scene is not one large
// mesh in place (nothing traced).
template <int W, bool AnyHit>
bool trace_interleaved(const detail::TraceScene& s, const detail::Ray* rays, const std::uint32_t* index, std::size_t n,
                       detail::Hit* hits, bool* occluded) {
  if (!s.interleave) return false;
  const detail::TracedInstance& ti = s.traced[s.top_prims[s.top[0].child[0]]];
  const detail::TraceGeometry& g = s.geoms[ti.geom];
  const std::int32_t geom = std::int32_t(ti.geom), inst = ti.inst_id;
  const char* data = reinterpret_cast<const char*>(g.triangles);
  Walk<W> walks[kInterleave];
  WatertightRay wr[kInterleave];
  std::size_t ray[kInterleave];
  bool found[kInterleave];
  std::size_t next = 0;
  int live = 0;
  auto start = [&](int k) {  // the next ray with something to visit into walk k
    for (; next < n; ++next) {
      const detail::Ray& r = rays[index[next]];
      if (!walk_start<W>(walks[k], r.o, r.d, r.tnear, r.tfar)) {
        if (AnyHit) occluded[index[next]] = false;
        continue;
      }
      ray[k] = index[next++];
      wr[k] = make_watertight_ray(r.o, r.d);
      found[k] = false;
      return true;
    }
    return false;
  };
  bool busy[kInterleave];
  for (int k = 0; k < kInterleave; ++k) live += (busy[k] = start(k)) ? 1 : 0;
  while (live > 0) {
    for (int k = 0; k < kInterleave; ++k) {
      if (!busy[k]) continue;
      auto leaf = [&](std::uint32_t first, std::uint32_t count, float& tmax) {
        return mesh_leaf<W, AnyHit>(g, wr[k], geom, inst, walks[k].tnear, first, count, tmax, hits[ray[k]], found[k]);
      };
      const WalkStep step = walk<W, !AnyHit>(g.nodes, walks[k], data, detail::kLeafWords * sizeof(float), leaf, 1);
      if (step == WalkStep::more) continue;
      if (AnyHit) occluded[ray[k]] = found[k];
      if (!start(k)) busy[k] = false, --live;
    }
  }
  return true;
}

template <int W>
void trace_intersect(const detail::TraceScene& s, const detail::Ray* rays, detail::Hit* hits, std::size_t n) {
  std::uint32_t index[64];
  for (std::size_t first = 0; first < n; first += 64) {
    const std::size_t m = n - first < 64 ? n - first : 64;
    for (std::size_t i = 0; i < m; ++i) index[i] = std::uint32_t(first + i);
    if (trace_interleaved<W, false>(s, rays, index, m, hits, nullptr)) continue;
    for (std::size_t i = first; i < first + m; ++i) trace_ray<W, false>(s, rays[i], hits[i]);
  }
}

template <int W>
void trace_occluded(const detail::TraceScene& s, const detail::Ray* rays, bool* out, std::size_t n) {
  constexpr float kInf = __builtin_inff();
  std::uint32_t index[64];
  detail::Hit h[64];
  for (std::size_t first = 0; first < n; first += 64) {
    const std::size_t m = n - first < 64 ? n - first : 64;
    for (std::size_t i = 0; i < m; ++i) index[i] = std::uint32_t(i), h[i] = {kInf, 0, 0, -1, -1, -1};
    if (trace_interleaved<W, true>(s, rays + first, index, m, h, out + first)) continue;
    for (std::size_t i = first; i < first + m; ++i) {
      detail::Hit x{kInf, 0, 0, -1, -1, -1};
      out[i] = trace_ray<W, true>(s, rays[i], x);
    }
  }
}

}  // namespace gfxcore::GFXCORE_ISA
