// Sutherland-Hodgman clipping in homogeneous coordinates (gfxcore/clip.h).
#include <gfxcore/clip.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace gfxcore {
namespace {

double distance(const ClipPlane& p, const Vec4d& v) { return p.a * v.x + p.b * v.y + p.c * v.z + p.d * v.w; }

// The crossing point of an edge with a plane, always interpolated from the inside end.
Vec4d crossing(const Vec4d& in, double d_in, const Vec4d& out, double d_out) {
  const double t = d_in / (d_in - d_out);
  return {in.x + t * (out.x - in.x), in.y + t * (out.y - in.y), in.z + t * (out.z - in.z),
          in.w + t * (out.w - in.w)};
}

constexpr ClipPlane kFrustum[6] = {
    {1, 0, 0, 1},   // left:   x >= -w
    {-1, 0, 0, 1},  // right:  x <= w
    {0, 1, 0, 1},   // bottom: y >= -w
    {0, -1, 0, 1},  // top:    y <= w
    {0, 0, 1, 1},   // near:   z >= -w
    {0, 0, -1, 1},  // far:    z <= w
};

}  // namespace

const ClipPlane* frustum_planes() noexcept { return kFrustum; }

std::size_t clip_polygon(const Vec4d* in, std::size_t n, const ClipPlane* planes, std::size_t plane_count,
                         Vec4d* out, std::size_t cap, int* original) {
  if (cap < n + plane_count)
    throw std::invalid_argument("clip_polygon: capacity " + std::to_string(cap) + " < " +
                                std::to_string(n + plane_count) + " (vertices + planes)");
  // Two buffers, swapped after each plane.
  std::vector<Vec4d> cur(in, in + n), next;
  std::vector<int> cur_orig(n), next_orig;
  for (std::size_t i = 0; i < n; ++i) cur_orig[i] = static_cast<int>(i);
  cur.reserve(n + plane_count);
  next.reserve(n + plane_count);
  for (std::size_t k = 0; k < plane_count && !cur.empty(); ++k) {
    next.clear();
    next_orig.clear();
    const std::size_t m = cur.size();
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t j = (i + 1) % m;
      const double da = distance(planes[k], cur[i]), db = distance(planes[k], cur[j]);
      const bool ia = da >= 0, ib = db >= 0;
      if (ia) {
        next.push_back(cur[i]);
        next_orig.push_back(cur_orig[i]);
      }
      if (ia != ib) {
        next.push_back(ia ? crossing(cur[i], da, cur[j], db) : crossing(cur[j], db, cur[i], da));
        next_orig.push_back(-1);
      }
    }
    cur.swap(next);
    cur_orig.swap(next_orig);
  }
  if (cur.size() < 3) return 0;
  for (std::size_t i = 0; i < cur.size(); ++i) {
    out[i] = cur[i];
    if (original) original[i] = cur_orig[i];
  }
  return cur.size();
}

}  // namespace gfxcore
