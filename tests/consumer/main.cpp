// Links libgfxcore and libgfxcore_io through find_package(gfxcore): runs the seed's
// Problem 1, writes and reads back a PNG, and ray traces a one-quad RenderScene.
#include <gfxcore/gfxcore.h>
#include <gfxcore/io.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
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
  const std::string png = std::string(argc > 1 ? argv[1] : ".") + "/consumer.png";
  std::vector<std::uint8_t> pixels(4 * 3 * 3);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(i * 7);
  io::write_image(png, pixels.data(), 4, 3, 3, io::PixelType::u8);
  const io::Image back = io::read_image(png);
  const bool io_ok = back.width == 4 && back.height == 3 && back.channels == 3 && back.bytes == pixels;
  std::printf("io: %s round trip %s\n", png.c_str(), io_ok ? "exact" : "FAILED");
  // A red emissive quad in front of the camera: the center pixel sees it.
  RenderScene scene;
  Material red;
  red.base_color = {0, 0, 0, 1};
  red.emissive = {1, 0, 0};
  scene.materials.push_back(red);
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  quad.material = 0;
  scene.meshes.push_back(quad);
  scene.instances.push_back({0, translate(0, 0, -2), "quad"});
  Camera camera;  // at the origin, looking down -z
  RenderOptions options;
  options.width = options.height = 9;
  options.mode = RenderMode::raytrace;
  options.tone_map = ToneMap::none;
  const Frame frame = Renderer(scene).render(camera, options);
  const std::uint8_t* center = &frame.color[(4 * 9 + 4) * 3];
  const bool render_ok = center[0] == 255 && center[1] == 0 && center[2] == 0 && frame.instance[4 * 9 + 4] == 0;
  std::printf("render: center pixel (%d, %d, %d) %s\n", center[0], center[1], center[2], render_ok ? "ok" : "FAILED");
  return ok && io_ok && render_ok ? 0 : 1;
}
