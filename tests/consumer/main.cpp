// Links libgfxcore through find_package(gfxcore) and runs the seed's Problem 1.
#include <gfxcore/gfxcore.h>

#include <cmath>
#include <cstdio>

int main() {
  using namespace gfxcore;
  const Mat4 mvp = perspective(60, 1.5, 1, 50) * look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}) *
                   translate(1, 0, 0) * rotate(90, {0, 0, 1});
  const Point3f p{0.5f, 0.25f, 0.0f};
  ScreenPoint s{};
  project(StridedView<const Point3f>(&p, 1), mvp, 1920, 1080, StridedView<ScreenPoint>(&s, 1));
  std::printf("gfxcore %s (%s): pixel (%.1f, %.1f) depth %.4f\n", GFXCORE_VERSION_STRING,
              isa_name(active_isa()), s.x, s.y, s.depth);
  const bool ok = std::fabs(s.x - 1126.3f) < 0.05f && std::fabs(s.y - 446.5f) < 0.05f &&
                  std::fabs(s.depth - 0.8163f) < 5e-5f;
  return ok ? 0 : 1;
}
