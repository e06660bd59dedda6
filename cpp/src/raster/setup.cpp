// Triangle setup (see setup.h for the fixed-point derivation).
#include "raster/setup.h"

#include "build_config.h"

#include <gfxcore/clip.h>

#include <algorithm>
#include <cmath>

namespace gfxcore::raster {
namespace {

constexpr int kUnit = 1 << kSubpixelBits;  // fixed-point units per pixel
constexpr int kHalf = kUnit / 2;           // pixel center offset

// Planes in homogeneous screen coordinates (X, Y, D, W); a point is inside when
// a X + b Y + c D + d W >= 0. Bit k of an outcode is set when plane k excludes a vertex.
constexpr ClipPlane kPlanes[6] = {
    {0, 0, 1, 0},                                    // near:   D >= 0   (z_ndc >= -1)
    {0, 0, -1, 1},                                   // far:    D <= W   (z_ndc <= 1)
    {1, 0, 0, kGuardBandPixels},                     // left:   x_s >= -G
    {-1, 0, 0, kGuardBandPixels},                    // right:  x_s <= G
    {0, 1, 0, kGuardBandPixels},                     // top:    y_s >= -G
    {0, -1, 0, kGuardBandPixels},                    // bottom: y_s <= G
};

// Affine functions of the screen position (px, py), over the whole screen, for one
// original triangle, all from the adjugate of M = [X; Y; W] (rows) of its three vertices,
// without dividing by any w: e_i(p) = a_i px + b_i py + c_i is proportional to the
// perspective-correct barycentric b_i, and D / W (the depth) is sum_i e_i D_i / det(M).
struct ScreenPlanes {
  double zx, zy, zc;           // depth
  double a[3], b[3], c[3];     // e_i
};

bool screen_planes(const Xydw& p0, const Xydw& p1, const Xydw& p2, ScreenPlanes& out) {
  const double X[3] = {p0.X, p1.X, p2.X}, Y[3] = {p0.Y, p1.Y, p2.Y};
  const double W[3] = {p0.W, p1.W, p2.W}, D[3] = {p0.D, p1.D, p2.D};
  double a[3], b[3], c[3];
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    a[i] = Y[j] * W[k] - Y[k] * W[j];
    b[i] = X[k] * W[j] - X[j] * W[k];
    c[i] = X[j] * Y[k] - X[k] * Y[j];
  }
  const double det = W[0] * c[0] + W[1] * c[1] + W[2] * c[2];
  if (!(det != 0.0) || !std::isfinite(det)) return false;
  out.zx = (a[0] * D[0] + a[1] * D[1] + a[2] * D[2]) / det;
  out.zy = (b[0] * D[0] + b[1] * D[1] + b[2] * D[2]) / det;
  out.zc = (c[0] * D[0] + c[1] * D[1] + c[2] * D[2]) / det;
  for (int i = 0; i < 3; ++i) {
    out.a[i] = a[i];
    out.b[i] = b[i];
    out.c[i] = c[i];
  }
  return std::isfinite(out.zx) && std::isfinite(out.zy) && std::isfinite(out.zc);
}

// The plane f(px, py) = fx px + fy py + fc relative to pixel (i0, j0), times `scale`.
Plane relative(double fx, double fy, double fc, std::int32_t i0, std::int32_t j0, double scale) {
  return {static_cast<float>((fx * (i0 + 0.5) + fy * (j0 + 0.5) + fc) * scale), static_cast<float>(fx * scale),
          static_cast<float>(fy * scale)};
}

std::int32_t snap_d(double pixels) { return static_cast<std::int32_t>(std::nearbyint(pixels * kUnit)); }

// Smallest i with 256 i + 128 >= v (the first pixel whose center is at or after v), and
// largest i with 256 i + 128 <= v.
std::int32_t first_center_at_or_after(std::int32_t v) { return -((kHalf - v) >> kSubpixelBits); }
std::int32_t last_center_at_or_before(std::int32_t v) { return (v - kHalf) >> kSubpixelBits; }

// A snapped triangle that survived culling: oriented (positive area) and with its covered
// pixel range in the viewport.
struct Snapped {
  std::int32_t x[3], y[3];
  std::int32_t min_x, min_y, max_x, max_y;
};

// Orients and bounds the snapped triangle (x[i], y[i]); false when it is culled (facing,
// zero area) or covers no pixel center of the viewport. Integer work only.
bool prepare(const std::int32_t x_in[3], const std::int32_t y_in[3], const SetupParams& p, Snapped& s) {
  for (int i = 0; i < 3; ++i) {
    s.x[i] = x_in[i];
    s.y[i] = y_in[i];
  }
  const std::int64_t area =
      std::int64_t(s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - std::int64_t(s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
  if (area == 0) return false;
  // Counter-clockwise in NDC (y up) is clockwise on screen (y down): negative area.
  const bool front = area < 0;
  if ((p.cull == CullMode::back && !front) || (p.cull == CullMode::front && front)) return false;
  if (area < 0) {
    std::swap(s.x[1], s.x[2]);
    std::swap(s.y[1], s.y[2]);
  }
  s.min_x = std::max(first_center_at_or_after(std::min({s.x[0], s.x[1], s.x[2]})), 0);
  s.min_y = std::max(first_center_at_or_after(std::min({s.y[0], s.y[1], s.y[2]})), 0);
  s.max_x = std::min(last_center_at_or_before(std::max({s.x[0], s.x[1], s.x[2]})), p.width - 1);
  s.max_y = std::min(last_center_at_or_before(std::max({s.y[0], s.y[1], s.y[2]})), p.height - 1);
  return s.min_x <= s.max_x && s.min_y <= s.max_y;
}

// Appends the prepared triangle with its edge equations and planes.
bool finish(const Snapped& s, const ScreenPlanes& plane, std::int32_t id, Bins& out) {
  RasterTriangle t;
  t.min_x = s.min_x;
  t.min_y = s.min_y;
  t.max_x = s.max_x;
  t.max_y = s.max_y;
  const std::int64_t cx = std::int64_t(t.min_x) * kUnit + kHalf, cy = std::int64_t(t.min_y) * kUnit + kHalf;
  for (int e = 0; e < 3; ++e) {
    // Edge e runs from vertex e + 1 to vertex e + 2 (it is opposite vertex e).
    const int a = (e + 1) % 3, b = (e + 2) % 3;
    const std::int64_t dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a];
    const int top_left = (dy < 0 || (dy == 0 && dx > 0)) ? 1 : 0;
    const std::int64_t f = dx * (cy - s.y[a]) - dy * (cx - s.x[a]) - 1 + top_left;
    t.q0[e] = f >> kSubpixelBits;  // arithmetic shift: floor division by 256
    t.qx[e] = static_cast<std::int32_t>(-dy);
    t.qy[e] = static_cast<std::int32_t>(dx);
  }
  t.z = relative(plane.zx, plane.zy, plane.zc, t.min_x, t.min_y, 1.0);
  const double sa = plane.a[0] + plane.a[1] + plane.a[2], sb = plane.b[0] + plane.b[1] + plane.b[2];
  const double sc = plane.c[0] + plane.c[1] + plane.c[2];
  // Scale by 1 / s at the piece's centroid: inside the visible triangle, where
  // s = det(M) / w is finite and non-zero (at a bounding-box corner it might not be).
  const double gx = (s.x[0] + s.x[1] + s.x[2]) / (3.0 * kUnit), gy = (s.y[0] + s.y[1] + s.y[2]) / (3.0 * kUnit);
  const double s_mid = sa * gx + sb * gy + sc;
  if (!(s_mid != 0.0) || !std::isfinite(s_mid)) return false;
  const double k = 1.0 / s_mid;
  t.e1 = relative(plane.a[1], plane.b[1], plane.c[1], t.min_x, t.min_y, k);
  t.e2 = relative(plane.a[2], plane.b[2], plane.c[2], t.min_x, t.min_y, k);
  t.s = relative(sa, sb, sc, t.min_x, t.min_y, k);
  t.triangle_id = id;
  out.add(t);
  return true;
}

bool emit(const std::int32_t x[3], const std::int32_t y[3], const ScreenPlanes& plane, std::int32_t id,
          const SetupParams& p, Bins& out) {
  Snapped s;
  return prepare(x, y, p, s) && finish(s, plane, id, out);
}

// Clips against the planes in `code`, then draws the polygon as a fan.
bool clip_and_emit(const Xydw v[3], unsigned code, const ScreenPlanes& plane, std::int32_t id,
                   const SetupParams& p, Bins& out) {
  ClipPlane planes[6];
  std::size_t count = 0;
  for (int k = 0; k < 6; ++k)
    if (code & (1u << k)) planes[count++] = kPlanes[k];
  const Vec4d in[3] = {{v[0].X, v[0].Y, v[0].D, v[0].W}, {v[1].X, v[1].Y, v[1].D, v[1].W},
                       {v[2].X, v[2].Y, v[2].D, v[2].W}};
  Vec4d poly[max_clipped_vertices(6)];
  int original[max_clipped_vertices(6)];
  const std::size_t n = clip_polygon(in, 3, planes, count, poly, max_clipped_vertices(6), original);
  std::int32_t x[max_clipped_vertices(6)], y[max_clipped_vertices(6)];
  for (std::size_t i = 0; i < n; ++i) {
    if (!(poly[i].w > 0.0)) return false;  // only the degenerate point w = 0 can remain
    if (original[i] >= 0) {
      // An input vertex snaps exactly as in the unclipped path, so edges shared with
      // unclipped neighbours stay watertight.
      const Xydw& o = v[original[i]];
      x[i] = snap(o.X / o.W);
      y[i] = snap(o.Y / o.W);
    } else {
      x[i] = snap_d(poly[i].x / poly[i].w);
      y[i] = snap_d(poly[i].y / poly[i].w);
    }
  }
  bool any = false;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const std::int32_t fx[3] = {x[0], x[i], x[i + 1]}, fy[3] = {y[0], y[i], y[i + 1]};
    any |= emit(fx, fy, plane, id, p, out);
  }
  return any;
}

}  // namespace

std::int32_t snap(float pixels) { return static_cast<std::int32_t>(std::nearbyint(pixels * float(kUnit))); }

namespace {

void cull_batch(const VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris, std::size_t n,
                const SetupParams& p, CullBatch& out) {
#if GFXCORE_HAVE_AVX2
  if (p.isa == Isa::avx2) return avx2::cull_batch(snaps, vertex_count, tris, n, p, out);
#endif
  scalar::cull_batch(snaps, vertex_count, tris, n, p, out);
}

}  // namespace

void setup_triangles(const Xydw* verts, const VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris,
                     std::size_t begin, std::size_t end, const SetupParams& params,
                     std::int32_t id_base, Bins& out, SetupCounts& counts) {
  CullBatch batch;
  for (std::size_t b0 = begin; b0 < end; b0 += kSetupBatch) {
    const std::size_t n = std::min(end - b0, kSetupBatch);
    cull_batch(snaps, vertex_count, tris + b0, n, params, batch);
    std::size_t kept = 0;
    for (std::size_t w = 0; w < kSetupBatch / 64; ++w) {
      for (std::uint64_t m = batch.draw[w] | batch.clip[w]; m != 0; m &= m - 1) {
        const std::size_t i = w * 64 + std::size_t(__builtin_ctzll(m));
        const Triangle& tri = tris[b0 + i];
        const auto id = static_cast<std::int32_t>(id_base + std::int64_t(b0 + i));
        const Xydw v[3] = {verts[tri.v[0]], verts[tri.v[1]], verts[tri.v[2]]};
        ScreenPlanes plane;
        bool drawn;
        if (batch.clip[w] >> (i % 64) & 1) {
          ++counts.clipped;
          drawn = screen_planes(v[0], v[1], v[2], plane) &&
                  clip_and_emit(v, std::uint32_t(batch.code[i]) & ~kBehindEye, plane, id, params, out);
        } else {
          // Unclipped and kept by the first pass: the planes only for these.
          const Snapped sn{{batch.x[0][i], batch.x[1][i], batch.x[2][i]},
                           {batch.y[0][i], batch.y[1][i], batch.y[2][i]},
                           batch.min_x[i], batch.min_y[i], batch.max_x[i], batch.max_y[i]};
          drawn = screen_planes(v[0], v[1], v[2], plane) && finish(sn, plane, id, out);
        }
        kept += drawn;
      }
    }
    counts.culled += n - kept;
  }
}

}  // namespace gfxcore::raster
