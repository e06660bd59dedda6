// Sutherland-Hodgman clipping in homogeneous coordinates (gfxcore/clip.h).
#include <gfxcore/clip.h>

#include <stdexcept>
#include <utility>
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

namespace {

// The clipping itself, ping-ponging between buffers a and b (each with room for
// max_clipped_vertices_any(n, plane_count) vertices and their origins); returns the final
// vertex count, the polygon left in a.
std::size_t clip_in(const Vec4d* in, std::size_t n, const ClipPlane* planes, std::size_t plane_count, Vec4d*& a,
                    int*& a_orig, Vec4d*& b, int*& b_orig) {
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = in[i];
    a_orig[i] = static_cast<int>(i);
  }
  std::size_t m = n;
  for (std::size_t k = 0; k < plane_count && m != 0; ++k) {
    std::size_t count = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t j = (i + 1) % m;
      const double da = distance(planes[k], a[i]), db = distance(planes[k], a[j]);
      const bool ia = da >= 0, ib = db >= 0;
      if (ia) {
        b[count] = a[i];
        b_orig[count++] = a_orig[i];
      }
      if (ia != ib) {
        b[count] = ia ? crossing(a[i], da, a[j], db) : crossing(a[j], db, a[i], da);
        b_orig[count++] = -1;
      }
    }
    std::swap(a, b);
    std::swap(a_orig, b_orig);
    m = count;
  }
  return m;
}

}  // namespace

std::size_t clip_polygon(const Vec4d* in, std::size_t n, const ClipPlane* planes, std::size_t plane_count,
                         Vec4d* out, std::size_t cap, int* original) {
  if (cap < n + plane_count)
    throw std::invalid_argument("clip_polygon: capacity " + std::to_string(cap) + " < " +
                                std::to_string(n + plane_count) + " (vertices + planes)");
  // Triangles (every polygon the rasterizer clips) use buffers on the stack; others
  // allocate.
  constexpr std::size_t kSmall = max_clipped_vertices_any(3, 6);
  const std::size_t room = max_clipped_vertices_any(n, plane_count);
  Vec4d small_v[2][kSmall];
  int small_o[2][kSmall];
  std::vector<Vec4d> big_v;
  std::vector<int> big_o;
  Vec4d *a = small_v[0], *b = small_v[1];
  int *a_orig = small_o[0], *b_orig = small_o[1];
  if (room > kSmall) {
    big_v.resize(2 * room);
    big_o.resize(2 * room);
    a = big_v.data();
    b = a + room;
    a_orig = big_o.data();
    b_orig = a_orig + room;
  }
  const std::size_t m = clip_in(in, n, planes, plane_count, a, a_orig, b, b_orig);
  if (m < 3) return 0;
  if (m > cap)
    throw std::invalid_argument("clip_polygon: the clipped polygon has " + std::to_string(m) +
                                " vertices, more than the capacity " + std::to_string(cap) + " (it is not convex)");
  for (std::size_t i = 0; i < m; ++i) {
    out[i] = a[i];
    if (original) original[i] = a_orig[i];
  }
  return m;
}

}  // namespace gfxcore
