// gfxcore::project: validation at the API edge, then the active ISA's kernel.
#include <gfxcore/cpu.h>
#include <gfxcore/math.h>

#include "build_config.h"
#include "math/project_dispatch.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gfxcore {

void project(StridedView<const Point3f> points, const Mat4& mvp, int width, int height,
             StridedView<ScreenPoint> out) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("project: width and height must be > 0, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  if (out.size() != points.size())
    throw std::invalid_argument("project: out holds " + std::to_string(out.size()) +
                                " elements, points " + std::to_string(points.size()));
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(mvp(r, c)))  // a NaN matrix would give NaN screen points for any input
        throw std::invalid_argument("project: mvp must be finite, got " + std::to_string(mvp(r, c)) + " at (" +
                                    std::to_string(r) + ", " + std::to_string(c) + ")");
  if (points.empty()) return;
  const detail::ScreenTransform st = detail::make_screen_transform(mvp, width, height);
#if GFXCORE_HAVE_AVX2
  if (active_isa() >= Isa::avx2) return avx2::project_points(st, points, out);
#endif
  scalar::project_points(st, points, out);
}

}  // namespace gfxcore
