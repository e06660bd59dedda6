// The coherent-ray path of the native traversal: a packet of W rays (one lane per ray,
// structure of arrays) walks the 8-wide BVHs together. Per node, each child box is
// tested against all the packet's active rays at once with the same per-ray slab test
// as the single-ray kernel (Ize's test, the same operations in the same order), so every
// ray enters exactly the boxes its own test accepts; the children hit by some active
// ray are visited nearest first for the first active ray (entry distances of the other
// rays only cull), each with the mask of rays that entered it. A leaf runs the watertight
// test of Woop, Benthin and Wald one triangle at a time against the active rays, with the
// operations of intersect_leaf per (ray, triangle). The node fetch, the child ordering
// and the stack work are shared by W rays (Wald, Slusallek, Benthin and Wagner,
// "Interactive Rendering with Coherent Ray Tracing", 2001; Wald, Benthin and Boulos 2008
// for packets over wide BVHs).
//
// A packet needs the rays to agree on the sign of every direction component and on the
// watertight test's dominant axis (then the slab test's near planes and the test's axis
// permutation are the same in every lane); make_packet checks it in each space a
// packet enters (world, and each instance's object space), and lanes of a packet that
// fails it, or meet a sphere geometry, are traced one by one there. Hits are those of
// the single-ray kernel bit for bit: each (ray, box) and (ray, triangle) test computes
// the same values, and the closest hit is the least (t, inst_id, geom_id, prim_id)
// (trace_kernel.h `better`), which no visiting order changes.
// Only the AVX2 variant uses it (W = 8 rays); the scalar kernel traces rays one by one.
#pragma once

#include "scene/trace_kernel.h"

namespace gfxcore::GFXCORE_ISA {

// The packet's rays in the space of the BVH being walked, with the per-ray constants
// of both tests (make_box_ray, make_watertight_ray) and their shared choices.
template <int W>
struct Packet {
  simd::vfloat<W> o[3], d[3], inv[3];
  int near_is_hi[3];
  int kx, ky, kz;
  simd::vfloat<W> sx, sy, sz;
  // The lanes' ranges of o and inv per axis, for the interval test of a node's children
  // (packet_cull); `interval` is false when some inv is infinite or zero (a zero or
  // overflowed direction component), where the corner products could be NaN.
  float o_lo[3], o_hi[3], inv_lo[3], inv_hi[3];
  bool interval;
};

// Per-ray state shared by the top and bottom levels: tnear, the closest hit so far (its
// t is tfar; kept in the caller's W hits, which come in as misses), cull_far(tfar), and
// the lanes still traced (any-hit clears a lane at its first hit).
template <int W>
struct PacketState {
  alignas(32) float tnear[W];
  alignas(32) float tfar[W];
  alignas(32) float cull[W];
  detail::Hit* best;
  unsigned live;
};

// Builds the packet of the lanes in `lanes`; false when they disagree on a direction
// sign or on the dominant axis (other lanes are never looked at).
template <int W>
bool make_packet(const simd::vfloat<W> o[3], const simd::vfloat<W> d[3], unsigned lanes, Packet<W>& p) {
  using vf = simd::vfloat<W>;
  for (int k = 0; k < 3; ++k) {
    p.o[k] = o[k], p.d[k] = d[k];
    p.inv[k] = vf::broadcast(1.0f) / d[k];
    const unsigned negative = simd::sign_bits(p.inv[k]) & lanes;
    if (negative != 0 && negative != lanes) return false;
    p.near_is_hi[k] = negative != 0 ? 1 : 0;
  }
  // The dominant axis as make_watertight_ray picks it: x when ax > ay and ax > az, y when
  // ay >= ax and ay > az, else z (|d| by clearing the sign: sign_bits are 0 then).
  vf a[3];
  for (int k = 0; k < 3; ++k) a[k] = max(d[k], vf::broadcast(0.0f) - d[k]);
  const unsigned x_gt_y = simd::bits(a[0] > a[1]) & lanes;
  const unsigned is_x = x_gt_y & simd::bits(a[0] > a[2]);
  const unsigned is_y = ~x_gt_y & lanes & simd::bits(a[1] > a[2]);
  const unsigned is_z = lanes & ~is_x & ~is_y;
  const int kz = is_x == lanes ? 0 : is_y == lanes ? 1 : is_z == lanes ? 2 : -1;
  if (kz < 0) return false;
  p.kz = kz;
  p.kx = kz + 1 == 3 ? 0 : kz + 1;
  p.ky = p.kx + 1 == 3 ? 0 : p.kx + 1;
  if (p.near_is_hi[kz]) {  // d[kz] < 0 (non-zero: the largest component of a non-zero d)
    const int k = p.kx;
    p.kx = p.ky;
    p.ky = k;
  }
  p.sx = d[p.kx] / d[p.kz];
  p.sy = d[p.ky] / d[p.kz];
  p.sz = vf::broadcast(1.0f) / d[p.kz];
  const simd::vmask<W> in = simd::from_bits<W>(lanes);
  const vf inf = vf::broadcast(__builtin_inff()), ninf = vf::broadcast(-__builtin_inff());
  p.interval = true;
  for (int k = 0; k < 3; ++k) {
    p.o_lo[k] = reduce_min(select(in, o[k], inf)), p.o_hi[k] = reduce_max(select(in, o[k], ninf));
    p.inv_lo[k] = reduce_min(select(in, p.inv[k], inf)), p.inv_hi[k] = reduce_max(select(in, p.inv[k], ninf));
    const vf ai = max(p.inv[k], vf::broadcast(0.0f) - p.inv[k]);
    p.interval = p.interval && (simd::bits((ai > vf::broadcast(0.0f)) & (ai < inf)) & lanes) == lanes;
  }
  return true;
}

// The children of `n` that some lane may enter: interval arithmetic over the packet.
// A lane's entry (p - o) * inv rounds monotonically in o and, for fixed o, in inv, so
// its least value over the lanes is at a corner of [o_lo, o_hi] x [inv_lo, inv_hi]
// (the same float operations at the corners bound the lanes' computed values, not just
// the exact ones); likewise the greatest exit. A child whose least entry (or least
// tnear) exceeds its greatest exit (or greatest cull_far(tfar)) is entered by no lane.
// inv has one sign in all lanes (make_packet), so the o corner is known: p - o falls as
// o grows and (p - o) * inv then falls for inv > 0 and grows for inv < 0, so the least
// entry is at o_hi (inv > 0) or o_lo (inv < 0) and the greatest exit at the other end;
// only the inv corner depends on the child (on the sign of p - o). The two corners
// tested are where the four corners' minimum (maximum) lies, so the mask is the same.
template <int W>
inline unsigned packet_cull(const WideNode& n, const Packet<W>& p, float tnear_lo, float cull_hi) {
  using vf = simd::vfloat<W>;
  if (!p.interval) return (1u << kWide) - 1;
  const vf scale = vf::broadcast(kFarScale);
  unsigned mask = 0;
  for (int c = 0; c < kWide; c += W) {
    vf t0 = vf::broadcast(tnear_lo), t1 = vf::broadcast(cull_hi);
    for (int k = 0; k < 3; ++k) {
      const bool neg = p.near_is_hi[k] != 0;  // inv < 0
      const vf o_entry = vf::broadcast(neg ? p.o_lo[k] : p.o_hi[k]);
      const vf o_exit = vf::broadcast(neg ? p.o_hi[k] : p.o_lo[k]);
      const vf ilo = vf::broadcast(p.inv_lo[k]), ihi = vf::broadcast(p.inv_hi[k]);
      const vf pn = vf::load((neg ? n.hi[k] : n.lo[k]) + c);
      const vf pf = vf::load((neg ? n.lo[k] : n.hi[k]) + c);
      const vf ne = pn - o_entry, fx = pf - o_exit;
      const vf tn = min(ne * ilo, ne * ihi);
      const vf tf = max(fx * ilo * scale, fx * ihi * scale);
      t0 = max(t0, tn);
      t1 = min(t1, tf);
    }
    mask |= simd::bits(t0 <= t1) << c;
  }
  return mask;
}

// Children of `n` entered by the rays in `active`: per child slot the mask of rays
// (masks[i]) and their entry distances (dist + i * W); returns a bit per slot entered.
template <int W>
inline unsigned packet_children(const WideNode& n, const Packet<W>& p, simd::vfloat<W> tnear,
                                simd::vfloat<W> tfar, unsigned active, unsigned* masks, float* dist) {
  using vf = simd::vfloat<W>;
  const vf scale = vf::broadcast(kFarScale);
  unsigned slots = 0;
  for (unsigned cand = packet_cull<W>(n, p, reduce_min(tnear), reduce_max(tfar)); cand != 0; cand &= cand - 1) {
    const int c = __builtin_ctz(cand);
    if (n.empty_slot(c)) continue;
    vf t0 = tnear, t1 = tfar;
    for (int k = 0; k < 3; ++k) {
      const float near_plane = p.near_is_hi[k] ? n.hi[k][c] : n.lo[k][c];
      const float far_plane = p.near_is_hi[k] ? n.lo[k][c] : n.hi[k][c];
      const vf tn = (vf::broadcast(near_plane) - p.o[k]) * p.inv[k];
      const vf tf = (vf::broadcast(far_plane) - p.o[k]) * p.inv[k] * scale;
      t0 = max(t0, tn);
      t1 = min(t1, tf);
    }
    const unsigned m = simd::bits(t0 <= t1) & active;
    if (m == 0) continue;
    masks[c] = m;
    simd::store(dist + c * W, t0);
    slots |= 1u << c;
  }
  return slots;
}

template <int W>
struct PacketEntry {
  std::uint32_t child, count;  // as in WideNode: count > 0 is a leaf
  unsigned mask;               // rays that entered it
  alignas(32) float entry[W];  // their entry distances
};

// Traversal of `nodes` by the rays in `lanes`. `leaf(first, count, mask)` tests a leaf
// for the rays in mask and updates st (tfar, cull, best, live).
template <int W, class Leaf>
void traverse_packet(const WideNode* nodes, const Packet<W>& p, PacketState<W>& st, unsigned lanes,
                     const char* leaf_data, std::size_t leaf_bytes, Leaf&& leaf) {
  using vf = simd::vfloat<W>;
  const vf tnear = vf::load(st.tnear);
  PacketEntry<W> stack[kWideStackSize];
  int top = 0;
  alignas(32) float dist[kWide * W];
  unsigned masks[kWide];
  std::uint32_t child = 0, count = 0;
  unsigned mask = lanes;
  for (;;) {
    mask &= st.live;
    if (mask != 0) {
      if (count != 0) {
        leaf(child, count, mask);
      } else {
        const WideNode& n = nodes[child];
        unsigned slots = packet_children<W>(n, p, tnear, vf::load(st.cull), mask, masks, dist);
        // Ordered by the first active ray's entry, farthest first (lower slot nearer on ties).
        const int first = __builtin_ctz(mask);
        int order[kWide];
        int hits = 0;
        for (; slots != 0; slots &= slots - 1) {
          const int i = __builtin_ctz(slots);
          const float e = (masks[i] >> first & 1u) ? dist[i * W + first] : __builtin_inff();
          int j = hits++;
          for (; j > 0; --j) {
            const int o = order[j - 1];
            const float eo = (masks[o] >> first & 1u) ? dist[o * W + first] : __builtin_inff();
            if (eo > e) break;
            order[j] = o;
          }
          order[j] = i;
        }
        for (int j = 0; j < hits; ++j) {
          const int i = order[j];
          if (n.count[i] == 0) prefetch(nodes + n.child[i], sizeof(WideNode));
          else if (leaf_data != nullptr) prefetch(leaf_data + n.child[i] * leaf_bytes, n.count[i] * leaf_bytes);
        }
        for (int j = 0; j + 1 < hits; ++j) {
          const int i = order[j];
          PacketEntry<W>& s = stack[top++];
          s.child = n.child[i], s.count = n.count[i], s.mask = masks[i];
          simd::store(s.entry, vf::load(dist + i * W));
        }
        if (hits > 0) {
          const int i = order[hits - 1];
          child = n.child[i], count = n.count[i], mask = masks[i];
          continue;
        }
      }
    }
    // The next deferred entry that some live ray still reaches before its closest hit.
    for (;;) {
      if (top == 0) return;
      const PacketEntry<W>& s = stack[--top];
      mask = s.mask & st.live & simd::bits(vf::load(s.entry) <= vf::load(st.cull));
      if (mask == 0) continue;
      child = s.child, count = s.count;
      break;
    }
  }
}

// Records a hit of lane i at t (closest hit: when `better`; any hit: the lane is done).
// `tri`, `stride`: the triangle's coordinates in the leaf (Hit::tri).
template <int W, bool AnyHit>
inline void packet_record(PacketState<W>& st, int i, float t, float u, float v, std::int32_t prim,
                          std::int32_t geom, std::int32_t inst, const float* tri, std::uint32_t stride) {
  if (AnyHit) {
    st.best[i] = {t, u, v, prim, geom, inst, tri, stride};
    st.live &= ~(1u << i);
    return;
  }
  if (!better(st.best[i], t, inst, geom, prim)) return;
  st.best[i] = {t, u, v, prim, geom, inst, tri, stride};
  st.tfar[i] = t;
  st.cull[i] = cull_far(t);
}

// The watertight test (intersect_watertight's operations, as in intersect_leaf) of one
// leaf's triangles against the rays in `mask`, one triangle for all rays at a time.
template <int W, bool AnyHit>
void packet_leaf(const Packet<W>& p, PacketState<W>& st, const float* leaf, std::uint32_t count, unsigned mask,
                 std::int32_t geom, std::int32_t inst) {
  using vf = simd::vfloat<W>;
  const vf zero = vf::broadcast(0.0f), vnear = vf::load(st.tnear);
  const float* ids = leaf + 9 * std::size_t(count);
  for (std::uint32_t j = 0; j < count && mask != 0; ++j) {
    auto rel = [&](int vertex, int axis) { return vf::broadcast(leaf[(3 * vertex + axis) * count + j]) - p.o[axis]; };
    const vf Akz = rel(0, p.kz), Bkz = rel(1, p.kz), Ckz = rel(2, p.kz);
    const vf Ax = rel(0, p.kx) - p.sx * Akz, Ay = rel(0, p.ky) - p.sy * Akz;
    const vf Bx = rel(1, p.kx) - p.sx * Bkz, By = rel(1, p.ky) - p.sy * Bkz;
    const vf Cx = rel(2, p.kx) - p.sx * Ckz, Cy = rel(2, p.ky) - p.sy * Ckz;
    vf U = Cx * By - Cy * Bx, V = Ax * Cy - Ay * Cx, Wf = Bx * Ay - By * Ax;
    const unsigned exact = simd::bits((U == zero) | (V == zero) | (Wf == zero)) & mask;
    if (exact != 0) {
      exact_edges<W>(exact, Ax, Ay, Bx, By, Cx, Cy, U, V, Wf);
    }
    const simd::vmask<W> outside =
        ((U < zero) | (V < zero) | (Wf < zero)) & ((U > zero) | (V > zero) | (Wf > zero));
    const vf det = U + V + Wf;
    const simd::vmask<W> inside = (!outside) & (det != zero);
    if ((simd::bits(inside) & mask) == 0) continue;  // no division when every ray misses
    const vf T = U * (p.sz * Akz) + V * (p.sz * Bkz) + Wf * (p.sz * Ckz);
    const vf rcp = vf::broadcast(1.0f) / det;
    const vf t = T * rcp;
    const unsigned hit = simd::bits(inside & (vnear <= t) & (t <= vf::load(st.tfar))) & mask;
    if (hit == 0) continue;
    alignas(32) float ts[W], us[W], vs[W];
    simd::store(ts, t), simd::store(us, V * rcp), simd::store(vs, Wf * rcp);
    std::int32_t prim;
    __builtin_memcpy(&prim, ids + j, sizeof prim);
    for (unsigned m = hit; m != 0; m &= m - 1) {
      const int i = __builtin_ctz(m);
      packet_record<W, AnyHit>(st, i, ts[i], us[i], vs[i], prim, geom, inst, leaf + j, count);
    }
    if (AnyHit) mask &= st.live;
  }
}

// One geometry for the rays in `lanes` (o, d in its space): as a packet when make_packet
// accepts them and it is a mesh, else ray by ray with the single-ray kernel.
// `world`, when not null, is the packet of o, d already made (geometries in place).
template <int W, bool AnyHit>
void packet_geometry(const detail::TraceGeometry& g, std::int32_t geom, std::int32_t inst, const simd::vfloat<W> o[3],
                     const simd::vfloat<W> d[3], unsigned lanes, PacketState<W>& st, const Packet<W>* world) {
  Packet<W> own;
  const bool packet = g.triangles != nullptr && (world != nullptr || make_packet<W>(o, d, lanes, own));
  if (packet) {
    const Packet<W>& p = world != nullptr ? *world : own;
    auto triangles = [&](std::uint32_t first, std::uint32_t count, unsigned mask) {
      packet_leaf<W, AnyHit>(p, st, g.triangles + detail::kLeafWords * std::size_t(first), count, mask, geom, inst);
    };
    const char* data = reinterpret_cast<const char*>(g.triangles);
    traverse_packet<W>(g.nodes, p, st, lanes, data, detail::kLeafWords * sizeof(float), triangles);
    return;
  }
  alignas(32) float lo[3][W], ld[3][W];
  for (int k = 0; k < 3; ++k) simd::store(lo[k], o[k]), simd::store(ld[k], d[k]);
  for (unsigned m = lanes; m != 0; m &= m - 1) {
    const int i = __builtin_ctz(m);
    const float ro[3] = {lo[0][i], lo[1][i], lo[2][i]}, rd[3] = {ld[0][i], ld[1][i], ld[2][i]};
    float tfar = st.tfar[i];
    if (trace_geometry<W, AnyHit>(g, geom, inst, ro, rd, st.tnear[i], tfar, st.best[i]) && AnyHit) {
      st.live &= ~(1u << i);
      continue;
    }
    st.tfar[i] = tfar;
    st.cull[i] = cull_far(tfar);
  }
}

// The rays of one traced instance in its object space (Affine3f::point / vector, the same
// operations lane by lane); lanes whose direction becomes zero are dropped from `lanes`, as
// the single-ray kernel skips them.
template <int W>
void packet_to_object(const Affine3f& a, const Packet<W>& world, simd::vfloat<W> o[3], simd::vfloat<W> d[3],
                      unsigned& lanes) {
  using vf = simd::vfloat<W>;
  auto m = [&a](int k) { return vf::broadcast(a.m[k]); };
  for (int r = 0; r < 3; ++r) {
    o[r] = m(4 * r) * world.o[0] + m(4 * r + 1) * world.o[1] + m(4 * r + 2) * world.o[2] + m(4 * r + 3);
    d[r] = m(4 * r) * world.d[0] + m(4 * r + 1) * world.d[1] + m(4 * r + 2) * world.d[2];
  }
  const vf zero = vf::broadcast(0.0f);
  lanes &= ~simd::bits((d[0] == zero) & (d[1] == zero) & (d[2] == zero));
}

// W rays (8 floats each: o, d, tnear, tfar) transposed into lanes, in two halves.
template <int W>
inline void load_rays(const detail::Ray* rays, simd::vfloat<W> o[3], simd::vfloat<W> d[3], simd::vfloat<W>& tnear,
                      simd::vfloat<W>& tfar) {
  static_assert(sizeof(detail::Ray) == 8 * sizeof(float), "Ray is o[3], d[3], tnear, tfar");
  const std::byte* in = reinterpret_cast<const std::byte*>(rays);
  simd::load4(in, sizeof(detail::Ray), o[0], o[1], o[2], d[0]);
  simd::load4(in + 4 * sizeof(float), sizeof(detail::Ray), d[1], d[2], tnear, tfar);
}

// The lanes whose direction d lies in detail::coherent_packet's cone around d0 (within
// acos(kCoherentCos)), computed with its float operations.
template <int W>
inline simd::vmask<W> in_cone(const simd::vfloat<W> d[3], const float d0[3]) {
  using vf = simd::vfloat<W>;
  const float len0 = d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2];
  const vf dot = d[0] * vf::broadcast(d0[0]) + d[1] * vf::broadcast(d0[1]) + d[2] * vf::broadcast(d0[2]);
  const vf len = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  return dot * dot >= vf::broadcast(detail::kCoherentCos * detail::kCoherentCos * len0) * len;
}

// W prepared rays as one packet through the top level and the geometries' bottom
// levels; `hits` come in as misses. Closest hits into hits, or any hit into occluded
// (AnyHit; hits then holds the hits found). False, with nothing written, when the world rays do not form a packet
// (detail::coherent_packet).
template <int W, bool AnyHit>
bool trace_packet(const detail::TraceScene& s, const detail::Ray* rays, detail::Hit* hits, bool* occluded) {
  using vf = simd::vfloat<W>;
  constexpr unsigned kAll = W == 32 ? ~0u : (1u << W) - 1;
  // Random directions mostly differ in some sign already between the first and last ray.
  for (int k = 0; k < 3; ++k)
    if (__builtin_signbit(rays[0].d[k]) != __builtin_signbit(rays[W - 1].d[k])) return false;
  vf o[3], d[3], tnear, tfar;
  load_rays<W>(rays, o, d, tnear, tfar);
  PacketState<W> st;
  simd::store(st.tnear, tnear), simd::store(st.tfar, tfar);
  for (int i = 0; i < W; ++i) st.cull[i] = cull_far(st.tfar[i]);
  st.best = hits;
  st.live = kAll;
  // detail::coherent_packet's cone; its sign and dominant-axis tests are make_packet's.
  if (simd::bits(in_cone<W>(d, rays[0].d)) != kAll) return false;
  Packet<W> world;
  if (!make_packet<W>(o, d, kAll, world)) return false;
  auto instances = [&](std::uint32_t first, std::uint32_t count, unsigned mask) {
    for (std::uint32_t k = first; k < first + count; ++k) {
      const detail::TracedInstance& ti = s.traced[s.top_prims[k]];
      unsigned lanes = mask & st.live;
      if (lanes == 0) return;
      const detail::TraceGeometry& g = s.geoms[ti.geom];
      if (ti.identity) {
        packet_geometry<W, AnyHit>(g, std::int32_t(ti.geom), ti.inst_id, world.o, world.d, lanes, st, &world);
        continue;
      }
      vf oo[3], od[3];
      packet_to_object<W>(ti.to_object, world, oo, od, lanes);
      if (lanes != 0) packet_geometry<W, AnyHit>(g, std::int32_t(ti.geom), ti.inst_id, oo, od, lanes, st, nullptr);
    }
  };
  if (s.single) instances(s.top[0].child[0], 1, kAll);  // TraceScene::single
  else traverse_packet<W>(s.top, world, st, kAll, nullptr, 0, instances);
  if (AnyHit)
    for (int i = 0; i < W; ++i) occluded[i] = (st.live >> i & 1u) == 0;
  return true;
}

// Whether every group of 8 consecutive rays of rays[0, n) (the last one shorter) passes
// detail::coherent_packet, as the Embree backend asks before flagging a batch coherent.
// Full groups are tested in lanes with coherent_packet's own float operations (the same
// answer, bit for bit); a short last group by coherent_packet itself.
template <int W>
bool coherent_groups(const detail::Ray* rays, std::size_t n) {
  static_assert(W == 8, "groups of 8 rays, one per lane");
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;
  std::size_t i = 0;
  for (; i + W <= n; i += W) {
    const detail::Ray* g = rays + i;
    vf o[3], d[3], tnear, tfar;
    load_rays<W>(g, o, d, tnear, tfar);
    const float* d0 = g[0].d;
    // Signs: each component's sign bits all equal to the first ray's.
    for (int k = 0; k < 3; ++k) {
      const unsigned signs = simd::sign_bits(d[k]);
      if (signs != (__builtin_signbit(d0[k]) ? 0xffu : 0u)) return false;
    }
    // Dominant axis, as make_watertight_ray picks it.
    const vi magnitude = vi::broadcast(0x7fffffff);
    const vf ax = simd::as_float(simd::as_int(d[0]) & magnitude), ay = simd::as_float(simd::as_int(d[1]) & magnitude),
             az = simd::as_float(simd::as_int(d[2]) & magnitude);
    const vi axis = simd::select(ax > ay, simd::select(ax > az, vi::broadcast(0), vi::broadcast(2)),
                                 simd::select(ay > az, vi::broadcast(1), vi::broadcast(2)));
    const float bx = __builtin_fabsf(d0[0]), by = __builtin_fabsf(d0[1]), bz = __builtin_fabsf(d0[2]);
    const int axis0 = bx > by ? (bx > bz ? 0 : 2) : (by > bz ? 1 : 2);
    const vm one_axis = axis == vi::broadcast(axis0);
    // The cone (lanes 1 .. 7; coherent_packet does not test the first ray against itself).
    if ((simd::bits(one_axis & in_cone<W>(d, d0)) | 1u) != 0xffu) return false;
  }
  return i == n || detail::coherent_packet(rays + i, n - i);
}

// The batch entry points: each group of W consecutive rays that detail::coherent_packet
// accepts (checked by trace_packet, in SIMD) is traced as a packet, the other rays (and a
// tail of fewer than W) one by one.
template <int W>
void trace_intersect_packets(const detail::TraceScene& s, const detail::Ray* rays, detail::Hit* hits, std::size_t n) {
  constexpr std::size_t kBlock = 64;
  std::uint32_t rest[kBlock];  // rays not traced as packets
  for (std::size_t first = 0; first < n; first += kBlock) {
    const std::size_t m = n - first < kBlock ? n - first : kBlock;
    std::size_t count = 0, i = 0;
    for (; i + W <= m; i += W) {
      if (trace_packet<W, false>(s, rays + first + i, hits + first + i, nullptr)) continue;
      for (std::size_t k = i; k < i + W; ++k) rest[count++] = std::uint32_t(k);
    }
    for (; i < m; ++i) rest[count++] = std::uint32_t(i);
    if (trace_interleaved<W, false>(s, rays + first, rest, count, hits + first, nullptr)) continue;
    for (std::size_t k = 0; k < count; ++k) trace_ray<W, false>(s, rays[first + rest[k]], hits[first + rest[k]]);
  }
}

template <int W>
void trace_occluded_packets(const detail::TraceScene& s, const detail::Ray* rays, bool* out, std::size_t n) {
  constexpr float kInf = __builtin_inff();
  constexpr std::size_t kBlock = 64;
  std::uint32_t rest[kBlock];
  detail::Hit h[kBlock];
  for (std::size_t first = 0; first < n; first += kBlock) {
    const std::size_t m = n - first < kBlock ? n - first : kBlock;
    for (std::size_t k = 0; k < m; ++k) h[k] = {kInf, 0, 0, -1, -1, -1};
    std::size_t count = 0, i = 0;
    for (; i + W <= m; i += W) {
      if (trace_packet<W, true>(s, rays + first + i, h + i, out + first + i)) continue;
      for (std::size_t k = i; k < i + W; ++k) rest[count++] = std::uint32_t(k);
    }
    for (; i < m; ++i) rest[count++] = std::uint32_t(i);
    if (trace_interleaved<W, true>(s, rays + first, rest, count, h, out + first)) continue;
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t r = first + rest[k];
      out[r] = trace_ray<W, true>(s, rays[r], h[rest[k]]);
    }
  }
}

}  // namespace gfxcore::GFXCORE_ISA
