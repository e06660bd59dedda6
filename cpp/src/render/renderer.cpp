// The raster, raytrace (Whitted) and hybrid renderers (gfxcore/render.h).
//
// A frame is rendered in bands of rows. Each band is a wavefront: a batch of paths (a ray
// plus its throughput and pixel) is intersected at once through gfxcore::Scene, every hit
// is shaded in parallel into fixed per-path slots (emitted radiance, one shadow ray per
// light, up to three child paths), and the slots are then gathered in path order on one
// thread, so images do not depend on the thread count. Raster and hybrid take the first
// hits from the rasterizer's visibility buffer instead of camera rays.
#include <gfxcore/render.h>

#include <gfxcore/raster.h>
#include <gfxcore/shading.h>

#include "core/thread_pool.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

namespace gfxcore {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kMaxLayers = 16;       // alpha / back-face continuations per path
constexpr float kMinWeight = kMinPathWeight;

double now() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

// Moves p off its surface along n by a number of float ulps that grows with |p| (and by a
// fixed small distance near the origin, where ulps vanish), after Waechter and Binder,
// "A Fast and Robust Method for Avoiding Self-Intersection" (Ray Tracing Gems, 2019).
Point3f offset_point(Point3f p, Vector3f n) {
  constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
  Point3f r;
  for (int k = 0; k < 3; ++k) {
    const float pk = p[k], nk = n[k];
    if (std::fabs(pk) < kOrigin) {
      r[k] = pk + kFloatScale * nk;
      continue;
    }
    std::int32_t bits;
    std::memcpy(&bits, &pk, sizeof bits);
    const auto ulps = static_cast<std::int32_t>(kIntScale * nk);
    bits += (pk < 0.0f) ? -ulps : ulps;
    float moved;
    std::memcpy(&moved, &bits, sizeof moved);
    r[k] = moved;
  }
  return r;
}

// Exact unpolarized Fresnel reflectance of a dielectric interface; eta = n_incident /
// n_transmitted, cos_i > 0. Returns 1 on total internal reflection (cos_t unset then).
float dielectric_fresnel(float cos_i, float eta, float& cos_t) {
  const float sin2_t = eta * eta * std::max(0.0f, 1.0f - cos_i * cos_i);
  if (sin2_t >= 1.0f) return 1.0f;
  cos_t = std::sqrt(1.0f - sin2_t);
  const float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  const float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  return 0.5f * (rs * rs + rp * rp);
}

// An RGB triple of one value.
constexpr Vector3f splat(float s) { return {s, s, s}; }

Vector3f schlick(float cos_theta, Vector3f f0) {
  const float x = 1.0f - std::clamp(cos_theta, 0.0f, 1.0f), x5 = x * x * x * x * x;
  return f0 + (splat(1.0f) - f0) * x5;
}

// ---------------------------------------------------------------------------------------
// Camera rays. Directions are not normalized: in camera space they are (x, y, -1), so t is
// the camera-space depth and [znear, zfar] is the rasterizer's clip range.
struct CameraRays {
  bool ortho = false;
  Point3f eye;
  Vector3f right, up, back;  // columns of camera_to_world
  float tan_x = 1, tan_y = 1, xmag = 1, ymag = 1, znear = 0.01f, zfar = kInf;
  int width = 1, height = 1;
  float spread = 0;  // cone spread angle per pixel (radians), secondary rays
  Mat4 view_projection;

  CameraRays(const Camera& c, int w, int h) : width(w), height(h) {
    const Mat4& m = c.camera_to_world;
    auto col = [&](int k) { return Vector3f{float(m(0, k)), float(m(1, k)), float(m(2, k))}; };
    right = col(0), up = col(1), back = col(2), eye = as_point(col(3));
    const double aspect = c.aspect > 0.0 ? c.aspect : double(w) / double(h);
    znear = float(c.znear);
    zfar = float(c.zfar);
    const Mat4 view = inverse_affine(m);
    if (c.type == Camera::Type::orthographic) {
      ortho = true;
      xmag = float(c.xmag), ymag = float(c.ymag);
      if (!std::isfinite(c.zfar))
        throw std::invalid_argument("render: an orthographic camera needs a finite zfar");
      view_projection = orthographic(-c.xmag, c.xmag, -c.ymag, c.ymag, c.znear, c.zfar) * view;
      spread = 0.0f;
    } else {
      const double t = std::tan(c.yfov_deg * kPi / 360.0);
      tan_y = float(t), tan_x = float(t * aspect);
      view_projection = perspective(c.yfov_deg, aspect, c.znear, c.zfar) * view;
      spread = float(2.0 * t / h);
    }
  }
  float ndc_x(float px) const { return 2.0f * px / float(width) - 1.0f; }
  float ndc_y(float py) const { return 1.0f - 2.0f * py / float(height); }
  // The ray through screen position (px, py) (pixel centers at + 0.5).
  void ray(float px, float py, Point3f& o, Vector3f& d) const {
    const float x = ndc_x(px), y = ndc_y(py);
    if (ortho) {
      o = eye + right * (x * xmag) + up * (y * ymag);
      d = -back;
    } else {
      o = eye;
      d = right * (x * tan_x) + up * (y * tan_y) - back;
    }
  }
};

// ---------------------------------------------------------------------------------------
// Per-frame work items.
struct Path {
  Point3f o;  // ray
  Vector3f d;
  float tnear, tfar;
  Vector3f weight;
  std::int32_t pixel;
  std::int16_t depth;   // secondary bounces so far
  std::int8_t layers;   // continuations so far
  std::int8_t camera;   // 1: a camera ray (pixel differentials apply)
  float cone_width;     // ray cone at the origin (secondary rays)
};

struct ShadowRay {
  Point3f o;
  Vector3f d;
  float tfar;
  Vector3f radiance;  // what arrives when unoccluded
  std::int32_t pixel;  // -1: empty slot
};

// A hit to shade: from a ray query or from the visibility buffer.
struct HitRecord {
  std::int32_t inst = -1, prim = -1;
  float u = 0, v = 0, t = 0;
  bool rasterized = false;  // from the visibility buffer
};

struct InstanceInfo {
  Affine3f to_world, to_object;  // normals: to_object.transposed
  float det_sign = 1;
  std::uint32_t mesh = 0;
};

// What shading a surface needs, reconstructed from a hit.
struct Surface {
  Point3f p;    // world position
  Vector3f ng;  // unit geometric normal on the side the ray came from
  Vector3f n;   // unit shading normal (interpolated, normal-mapped), same side
  bool front;   // the ray hit the counter-clockwise side
  Vector3f base;
  float alpha = 1, metallic = 0, roughness = 1, occlusion = 1;
  Vector3f emissive;
  const Material* material;
  float width = 0;  // ray cone width at the hit
};

}  // namespace

// ---------------------------------------------------------------------------------------
class RendererImpl {
 public:
  RendererImpl(RenderScene s, Backend backend, int threads)
      : scene(std::move(s)), accel(make_options(backend, threads)), pool(threads) {
    scene.validate();
    const double t0 = now();
    std::vector<std::int32_t> geom(scene.meshes.size(), -1);
    for (const Instance& inst : scene.instances) {
      const Mesh& mesh = scene.meshes[inst.mesh];
      if (geom[inst.mesh] < 0)
        geom[inst.mesh] = std::int32_t(accel.add_mesh(
            {mesh.positions.data(), mesh.positions.size()}, {mesh.triangles.data(), mesh.triangles.size()}));
      accel.add_instance(std::uint32_t(geom[inst.mesh]), inst.transform);
      InstanceInfo info;
      info.to_world = Affine3f::from(inst.transform);
      info.to_object = Affine3f::from(inverse_affine(inst.transform));
      info.det_sign = affine_determinant(inst.transform) < 0 ? -1.0f : 1.0f;
      info.mesh = inst.mesh;
      instances.push_back(info);
      triangles += mesh.triangles.size();
    }
    if (instances.empty()) throw std::invalid_argument("Renderer: the scene has no instance (nothing to draw)");
    accel.commit();
    // Shadow rays: when some materials let light through, they are traced against the
    // opaque instances (any hit) and then through the clear ones (layered closest hits),
    // each in its own acceleration structure.
    auto clear = [&](const Instance& inst) {
      const std::int32_t mi = scene.meshes[inst.mesh].material;
      const Material& m = mi >= 0 ? scene.materials[std::size_t(mi)] : default_material;
      return m.alpha_mode != AlphaMode::opaque || m.transmission > 0.0f;
    };
    std::vector<std::int32_t> opaque_geom(scene.meshes.size(), -1), clear_geom(scene.meshes.size(), -1);
    bool any_clear = false, any_opaque = false;
    for (const Instance& inst : scene.instances) (clear(inst) ? any_clear : any_opaque) = true;
    if (any_clear) {
      clear_accel = std::make_unique<Scene>(make_options(backend, threads));
      if (any_opaque) opaque_accel = std::make_unique<Scene>(make_options(backend, threads));
      for (std::size_t i = 0; i < scene.instances.size(); ++i) {
        const Instance& inst = scene.instances[i];
        const Mesh& mesh = scene.meshes[inst.mesh];
        const bool c = clear(inst);
        Scene& target = c ? *clear_accel : *opaque_accel;
        std::vector<std::int32_t>& g = c ? clear_geom : opaque_geom;
        if (g[inst.mesh] < 0)
          g[inst.mesh] = std::int32_t(target.add_mesh({mesh.positions.data(), mesh.positions.size()},
                                                      {mesh.triangles.data(), mesh.triangles.size()}));
        target.add_instance(std::uint32_t(g[inst.mesh]), inst.transform);
        if (c) clear_instance.push_back(std::int32_t(i));
      }
      clear_accel->commit();
      if (opaque_accel) opaque_accel->commit();
    }
    build_seconds = now() - t0;
  }

  static SceneOptions make_options(Backend backend, int threads) {
    SceneOptions o;
    o.backend = backend;
    o.threads = threads;
    return o;
  }

  Frame render(const Camera& camera, const RenderOptions& options) const;
  Frame render_samples(const Camera& camera, const RenderOptions& options) const;

  RenderScene scene;
  Scene accel;
  mutable detail::ThreadPool pool;
  std::vector<InstanceInfo> instances;
  std::uint64_t triangles = 0;
  double build_seconds = 0;
  std::unique_ptr<Scene> opaque_accel, clear_accel;  // only when some material lets light through
  std::vector<std::int32_t> clear_instance;           // clear_accel's instance -> render instance
  Material default_material;
  mutable std::unique_ptr<Rasterizer> raster;
  mutable int max_anisotropy = 8;  // of the frame being rendered (render() is serialized)
  mutable std::mutex mutex;

 private:
  struct FrameContext;
  Surface surface(const FrameContext& f, const HitRecord& h, const Path& path) const;
  std::array<float, 4> fetch(const TextureRef& ref, const float uv[2][2], const float duv[2][2][2]) const;
  float shade(const FrameContext& f, const Path& path, const HitRecord& h, Vector3f& emitted, ShadowRay* shadows,
              Path* children) const;
  void transmit_shadows(const FrameContext& f, std::vector<ShadowRay>& rays, RenderStats& st) const;
  void occlude(const Scene& s, std::vector<ShadowRay>& rays, RenderStats& st, const CancelToken* cancel) const;
};

struct RendererImpl::FrameContext {
  const RenderOptions* options;
  const CameraRays* camera;
  bool trace;        // shadow and secondary rays (raytrace, hybrid)
  int light_count;
  Vector3f background, ambient;
};

namespace {

// Texture coordinates of a mesh's vertices by set (0, 1); null when absent.
const Vec2f* uv_set(const Mesh& m, int set) {
  const auto& v = set == 0 ? m.uv0 : m.uv1;
  return v.empty() ? nullptr : v.data();
}

}  // namespace

std::array<float, 4> RendererImpl::fetch(const TextureRef& ref, const float uv[2][2],
                                         const float duv[2][2][2]) const {
  const SceneTexture& st = scene.textures[std::size_t(ref.texture)];
  const Texture& tex = *st.texture;
  const int set = ref.texcoord;
  const Vec2f p{uv[set][0], uv[set][1]};
  const Vec2f dx{duv[set][0][0], duv[set][0][1]}, dy{duv[set][1][0], duv[set][1][1]};
  float out[4] = {0, 0, 0, 1};
  const Filter filter = st.nearest && tex.mip_level(dx, dy) <= 0.0f ? Filter::nearest
                        : max_anisotropy > 1                        ? Filter::anisotropic
                                                                    : Filter::trilinear;
  tex.sample(1, {&p, 1}, {&dx, 1}, {&dy, 1}, filter, std::max(1, max_anisotropy), out);
  std::array<float, 4> r{out[0], out[1], out[2], out[3]};
  switch (tex.channels()) {
    case 1: r = {out[0], out[0], out[0], 1.0f}; break;
    case 2: r = {out[0], out[0], out[0], out[1]}; break;
    case 3: r[3] = 1.0f; break;
    default: break;
  }
  return r;
}

Surface RendererImpl::surface(const FrameContext& f, const HitRecord& h, const Path& path) const {
  const InstanceInfo& I = instances[std::size_t(h.inst)];
  const Mesh& mesh = scene.meshes[I.mesh];
  const auto& tri = mesh.triangles[std::size_t(h.prim)];
  const Point3f p0 = I.to_world.point(mesh.positions[tri[0]]), p1 = I.to_world.point(mesh.positions[tri[1]]),
                p2 = I.to_world.point(mesh.positions[tri[2]]);
  const Vector3f e1 = p1 - p0, e2 = p2 - p0, ngw = cross(e1, e2);
  const float ngw2 = dot(ngw, ngw);
  const float b0 = 1.0f - h.u - h.v;
  Surface s;
  s.p = p0 * b0 + p1 * h.u + p2 * h.v;
  // The front side: counter-clockwise in world space, clockwise under a mirroring
  // transform (negative determinant: glTF's rule).
  const Vector3f ng = normalize(ngw) * I.det_sign;
  s.front = dot(ng, path.d) < 0.0f;
  s.ng = s.front ? ng : -ng;
  s.material = mesh.material >= 0 ? &scene.materials[std::size_t(mesh.material)] : &default_material;
  const Material& m = *s.material;

  // Texture coordinates and their screen derivatives (per set).
  float uv[2][2] = {{0, 0}, {0, 0}}, duv[2][2][2] = {};
  // Ray cone width at the hit: a camera ray's pixel footprint, grown by the pixel's spread
  // angle over every later segment (reflection and refraction keep the spread).
  const float dist = length(s.p - path.o);
  const CameraRays& cam = *f.camera;
  s.width = path.camera && cam.ortho ? 2.0f * cam.ymag / float(cam.height) : path.cone_width + cam.spread * dist;
  // Barycentric differentials: a world offset D in the plane moves (b1, b2) by
  // (dot(D x e2, ngw), dot(e1 x D, ngw)) / |ngw|^2.
  float db[2][2] = {};
  bool have_db = false;
  if (path.camera && ngw2 > 0.0f) {
    const CameraRays& c = cam;
    const Vector3f dpx = c.ortho ? c.right * (2.0f * c.xmag / float(c.width)) : Vector3f{};
    const Vector3f dpy = c.ortho ? c.up * (-2.0f * c.ymag / float(c.height)) : Vector3f{};
    const Vector3f ddx = c.ortho ? Vector3f{} : c.right * (2.0f * c.tan_x / float(c.width));
    const Vector3f ddy = c.ortho ? Vector3f{} : c.up * (-2.0f * c.tan_y / float(c.height));
    const Vector3f offs_o[2] = {dpx, dpy}, offs_d[2] = {ddx, ddy};
    for (int k = 0; k < 2; ++k) {
      const Point3f o = path.o + offs_o[k];
      const Vector3f d = path.d + offs_d[k];
      const float denom = dot(d, ngw);
      if (denom == 0.0f) continue;
      const float t = dot(s.p - o, ngw) / denom;
      const Vector3f D = o + d * t - s.p;
      db[k][0] = dot(cross(D, e2), ngw) / ngw2;
      db[k][1] = dot(cross(e1, D), ngw) / ngw2;
    }
    have_db = true;
  }
  for (int set = 0; set < 2; ++set) {
    const Vec2f* t = uv_set(mesh, set);
    if (!t) continue;
    const Vec2f a = t[tri[0]], b = t[tri[1]], c = t[tri[2]];
    uv[set][0] = a.x * b0 + b.x * h.u + c.x * h.v;
    uv[set][1] = a.y * b0 + b.y * h.u + c.y * h.v;
    const float du1 = b.x - a.x, dv1 = b.y - a.y, du2 = c.x - a.x, dv2 = c.y - a.y;
    if (have_db) {
      for (int k = 0; k < 2; ++k) {
        duv[set][k][0] = du1 * db[k][0] + du2 * db[k][1];
        duv[set][k][1] = dv1 * db[k][0] + dv2 * db[k][1];
      }
    } else if (ngw2 > 0.0f) {
      // Ray cone: the footprint's width in uv units, isotropic.
      const float w = s.width * std::sqrt(std::fabs(du1 * dv2 - du2 * dv1) / std::sqrt(ngw2));
      duv[set][0][0] = w, duv[set][1][1] = w;
    }
  }

  // Material inputs.
  std::array<float, 4> base = m.base_color;
  if (!mesh.colors.empty()) {
    const auto &c0 = mesh.colors[tri[0]], &c1 = mesh.colors[tri[1]], &c2 = mesh.colors[tri[2]];
    for (int k = 0; k < 4; ++k) base[std::size_t(k)] *= c0[k] * b0 + c1[k] * h.u + c2[k] * h.v;
  }
  if (m.base_color_texture.valid()) {
    const auto t = fetch(m.base_color_texture, uv, duv);
    for (int k = 0; k < 4; ++k) base[std::size_t(k)] *= t[std::size_t(k)];
  }
  s.base = Vector3f{base[0], base[1], base[2]};
  s.alpha = base[3];
  s.metallic = m.metallic;
  s.roughness = m.roughness;
  if (m.metallic_roughness_texture.valid()) {
    const auto t = fetch(m.metallic_roughness_texture, uv, duv);
    s.roughness *= t[1];
    s.metallic *= t[2];
  }
  s.emissive = Vector3f{m.emissive[0], m.emissive[1], m.emissive[2]};
  if (m.emissive_texture.valid() && max_component(s.emissive) > 0.0f) {
    const auto t = fetch(m.emissive_texture, uv, duv);
    s.emissive = s.emissive * Vector3f{t[0], t[1], t[2]};
  }
  if (m.occlusion_texture.valid()) {
    const auto t = fetch(m.occlusion_texture, uv, duv);
    s.occlusion = 1.0f + m.occlusion_strength * (t[0] - 1.0f);
  }

  // Shading normal: interpolated vertex normals (or the geometric one), normal-mapped,
  // then turned to the side the ray came from (glTF flips back faces' normals).
  Vector3f n = ng;
  if (!mesh.normals.empty()) {
    const Vector3f no = mesh.normals[tri[0]] * b0 + mesh.normals[tri[1]] * h.u + mesh.normals[tri[2]] * h.v;
    n = normalize(I.to_object.transposed(no), ng);
  }
  if (m.normal_texture.valid()) {
    Vector3f T, B;
    bool frame = false;
    if (!mesh.tangents.empty()) {
      const auto &t0 = mesh.tangents[tri[0]], &t1 = mesh.tangents[tri[1]], &t2 = mesh.tangents[tri[2]];
      const Vector3f to = Vector3f{t0[0], t0[1], t0[2]} * b0 + Vector3f{t1[0], t1[1], t1[2]} * h.u +
                          Vector3f{t2[0], t2[1], t2[2]} * h.v;
      T = I.to_world.vector(to);
      B = cross(n, T) * ((t0[3] < 0.0f ? -1.0f : 1.0f) * I.det_sign);
      frame = true;
    } else if (const Vec2f* t = uv_set(mesh, m.normal_texture.texcoord)) {
      const Vec2f a = t[tri[0]], b = t[tri[1]], c = t[tri[2]];
      const float du1 = b.x - a.x, dv1 = b.y - a.y, du2 = c.x - a.x, dv2 = c.y - a.y;
      const float r = du1 * dv2 - du2 * dv1;
      if (r != 0.0f) {
        T = (e1 * dv2 - e2 * dv1) * (1.0f / r);
        B = (e1 * du2 - e2 * du1) * (1.0f / r);  // -dP/dv: the image's up is decreasing v
        frame = true;
      }
    }
    if (frame) {
      T = T - n * dot(n, T);
      const float tl = length(T);
      if (tl > 0.0f && std::isfinite(tl)) {
        T = T * (1.0f / tl);
        const Vector3f nt = cross(n, T);
        B = dot(nt, B) < 0.0f ? -nt : nt;
        const auto c = fetch(m.normal_texture, uv, duv);
        const float x = (2.0f * c[0] - 1.0f) * m.normal_scale, y = (2.0f * c[1] - 1.0f) * m.normal_scale;
        const float z = 2.0f * c[2] - 1.0f;
        n = normalize(T * x + B * y + n * z, n);
      }
    }
  }
  s.n = s.front ? n : -n;
  return s;
}

// Shades one hit of `path`: `emitted` gets the radiance that needs no further ray, shadows[0,
// light_count) the direct light per light behind a shadow ray, children[0..3) the reflected,
// refracted and continued paths (pixel -1 where unused). Returns the surface's coverage
// (alpha and back-face culling; 0: the path went through).
float RendererImpl::shade(const FrameContext& f, const Path& path, const HitRecord& h, Vector3f& emitted,
                          ShadowRay* shadows, Path* children) const {
  emitted = Vector3f{};
  for (int k = 0; k < f.light_count; ++k) shadows[k].pixel = -1;
  for (int k = 0; k < 3; ++k) children[k].pixel = -1;
  const Surface s = surface(f, h, path);
  const Material& m = *s.material;
  const Vector3f d = normalize(path.d);
  const Vector3f v = -d;

  // Alpha: MASK passes below the cutoff, BLEND splits the path (traced modes only).
  float coverage = 1.0f;
  if (f.trace && m.alpha_mode != AlphaMode::opaque)
    coverage = m.alpha_mode == AlphaMode::mask ? (s.alpha >= m.alpha_cutoff ? 1.0f : 0.0f)
                                               : std::clamp(s.alpha, 0.0f, 1.0f);
  // Camera rays skip the back faces of single-sided materials, as rasterization culls them
  // (for hits from the visibility buffer the rasterizer has decided).
  if (f.trace && path.camera && !h.rasterized && !s.front && !m.double_sided) coverage = 0.0f;
  if (coverage < 1.0f) {
    Path& c = children[2];
    if (path.layers < kMaxLayers) {
      const float t_hit = dot(s.p - path.o, path.d) / dot(path.d, path.d);
      c = path;
      c.o = offset_point(s.p, -s.ng);
      c.tnear = 0.0f;
      c.tfar = std::isfinite(path.tfar) ? std::max(0.0f, path.tfar - t_hit) : kInf;
      c.d = path.d;
      c.weight = path.weight * (1.0f - coverage);
      c.layers = std::int8_t(path.layers + 1);
      c.cone_width = s.width;
      if (max_component(c.weight) < kMinWeight) c.pixel = -1;
    }
    if (coverage == 0.0f) return coverage;
  }
  const Vector3f weight = path.weight * coverage;
  if (m.unlit) {
    emitted = weight * s.base;
    return coverage;
  }
  emitted = weight * s.emissive;

  const bool smooth = s.roughness <= kMirrorRoughness;
  const float tw = m.transmission * (1.0f - s.metallic);  // transmissive share
  const Vector3f f0 = splat(0.04f) + (s.base - splat(0.04f)) * s.metallic;
  emitted += weight * f.ambient * s.base * (s.occlusion * (1.0f - tw));

  // Direct light: the metal-rough BRDF per light (specular only on rough surfaces when
  // rays carry the mirror reflection), in shadow rays.
  const float ndv = dot(s.n, v);
  const bool mirror = smooth && f.trace;
  const float roughness = std::max(s.roughness, mirror ? 0.0f : kMirrorRoughness);
  for (int k = 0; k < f.light_count; ++k) {
    const Light& light = scene.lights[std::size_t(k)];
    Vector3f l, E;
    float tfar = kInf;
    const Vector3f base_color{light.color[0], light.color[1], light.color[2]};
    if (light.type == Light::Type::point) {
      const Vector3f L = light.position - s.p;
      const float dist2 = dot(L, L);
      if (!(dist2 > 0.0f)) continue;
      l = L * (1.0f / std::sqrt(dist2));
      E = base_color * (light.intensity / dist2);
      tfar = 1.0f;
    } else {
      l = -normalize(light.direction);
      E = base_color * light.intensity;
    }
    const float ndl = dot(s.n, l);
    if (ndl <= 0.0f || ndv <= 0.0f || dot(s.ng, l) <= 0.0f) continue;
    const Vector3f h_vec = normalize(l + v);
    const float vdh = std::max(0.0f, dot(v, h_vec));
    const Vector3f F = schlick(vdh, f0);
    Vector3f f_r = (splat(1.0f) - F) * s.base * ((1.0f - s.metallic) * (1.0f - tw) / shading::kPi);
    if (!mirror) {
      const shading::CookTorrance ct = shading::cook_torrance(
          {s.n.x, s.n.y, s.n.z}, {l.x, l.y, l.z}, {v.x, v.y, v.z}, roughness, 0.0f);
      // D G / (4 n.v n.l), times the per-channel Fresnel.
      f_r += F * (ct.D * ct.G / (4.0f * ndv * ndl));
    }
    const Vector3f radiance = weight * f_r * E * ndl;
    if (max_component(radiance) <= 0.0f) continue;
    ShadowRay& r = shadows[k];
    r.radiance = radiance;
    r.pixel = path.pixel;
    r.o = offset_point(s.p, s.ng);
    if (light.type == Light::Type::point) {
      r.d = light.position - r.o;
      r.tfar = tfar;
    } else {
      r.d = l;
      r.tfar = kInf;
    }
  }

  // Reflection and refraction.
  Vector3f reflect_weight, refract_weight;
  float eta = 1.0f, cos_t = 0.0f, cos_i = std::max(ndv, 0.0f);
  if (tw > 0.0f) {
    eta = s.front ? 1.0f / m.ior : m.ior;
    const float fr = dielectric_fresnel(std::max(cos_i, 1e-6f), eta, cos_t);
    if (smooth) reflect_weight = splat(tw * fr);
    refract_weight = s.base * (tw * (1.0f - fr));
  }
  if (smooth) reflect_weight += schlick(cos_i, f0) * (1.0f - tw);
  if (!f.trace) {
    // No rays: reflections and refractions see the background.
    emitted += weight * (reflect_weight + refract_weight) * f.background;
    return coverage;
  }
  if (path.depth >= f.options->max_depth) return coverage;
  auto child = [&](Path& c, Vector3f dir, Vector3f w, Vector3f side) {
    if (max_component(w) < kMinWeight) return;
    c = path;
    c.o = offset_point(s.p, side);
    c.d = dir;
    c.tnear = 0.0f;
    c.tfar = kInf;
    c.weight = w;
    c.depth = std::int16_t(path.depth + 1);
    c.layers = 0;
    c.camera = 0;
    c.cone_width = s.width;
  };
  if (max_component(reflect_weight) > 0.0f) {
    Vector3f r = d - s.n * (2.0f * dot(d, s.n));
    if (dot(r, s.ng) <= 0.0f) r = d - s.ng * (2.0f * dot(d, s.ng));  // below the surface: mirror on ng
    child(children[0], normalize(r), weight * reflect_weight, s.ng);
  }
  if (max_component(refract_weight) > 0.0f && cos_t > 0.0f) {
    const Vector3f t = d * eta + s.n * (eta * cos_i - cos_t);
    if (dot(t, s.ng) < 0.0f) child(children[1], normalize(t), weight * refract_weight, -s.ng);
  }
  return coverage;
}

// Shadow rays (those with pixel >= 0) through the alpha-masked, blended and transmissive
// instances: closest hits, layer by layer, each attenuating the ray's radiance by what the
// surface lets through (clear coverage, and transmission times base color, without
// bending). Blocked rays get pixel -1.
void RendererImpl::transmit_shadows(const FrameContext& f, std::vector<ShadowRay>& rays, RenderStats& st) const {
  std::vector<std::size_t> active;
  for (std::size_t i = 0; i < rays.size(); ++i)
    if (rays[i].pixel >= 0) active.push_back(i);
  std::vector<ShadowRay> work;
  std::vector<std::uint8_t> done;
  Hits hits;
  static const float zero = 0.0f;
  for (int layer = 0; layer <= kMaxLayers && !active.empty(); ++layer) {
    const std::size_t n = active.size();
    work.resize(n);
    for (std::size_t j = 0; j < n; ++j) work[j] = rays[active[j]];
    const double tt = now();
    RayBatch batch;
    for (int k = 0; k < 3; ++k) {
      batch.org[k] = StridedView<const float>(&work[0].o.x + k, n, sizeof(ShadowRay));
      batch.dir[k] = StridedView<const float>(&work[0].d.x + k, n, sizeof(ShadowRay));
    }
    batch.tnear = RayBatch::uniform(zero, n);
    batch.tfar = StridedView<const float>(&work[0].tfar, n, sizeof(ShadowRay));
    clear_accel->intersect(batch, hits, f.options->cancel);
    st.trace_seconds += now() - tt;
    st.shadow_rays += n;
    // done: 0 continue, 1 visible, 2 blocked
    done.assign(n, 0);
    pool.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t j = r.begin(); j < r.end(); ++j) {
          ShadowRay& ray = rays[active[j]];
          if (hits.inst_id[j] < 0) {
            done[j] = 1;
            continue;
          }
          const HitRecord h{clear_instance[std::size_t(hits.inst_id[j])], hits.prim_id[j], hits.u[j], hits.v[j],
                            hits.t[j], false};
          Path probe{};
          probe.o = work[j].o, probe.d = work[j].d;
          const Surface s = surface(f, h, probe);
          const Material& m = *s.material;
          const float coverage = m.alpha_mode == AlphaMode::opaque ? 1.0f
                                 : m.alpha_mode == AlphaMode::mask ? (s.alpha >= m.alpha_cutoff ? 1.0f : 0.0f)
                                                                   : std::clamp(s.alpha, 0.0f, 1.0f);
          const float tw = m.transmission * (1.0f - s.metallic);
          const Vector3f pass = splat(1.0f - coverage) + s.base * (coverage * tw);
          ray.radiance = ray.radiance * pass;
          if (max_component(ray.radiance) <= 0.0f || layer == kMaxLayers) {
            done[j] = 2;
            continue;
          }
          const Point3f target = ray.o + ray.d * ray.tfar;  // the light (point) or nothing (directional)
          ray.o = offset_point(s.p, -s.ng);
          if (std::isfinite(ray.tfar)) ray.d = target - ray.o;
        }
      });
    });
    std::size_t keep = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (done[j] == 2) rays[active[j]].pixel = -1;
      if (done[j] == 0) active[keep++] = active[j];
    }
    active.resize(keep);
  }
}

// Any-hit shadow rays against `s`: blocked rays get pixel -1.
void RendererImpl::occlude(const Scene& s, std::vector<ShadowRay>& rays, RenderStats& st,
                           const CancelToken* cancel) const {
  const std::size_t n = rays.size();
  if (n == 0) return;
  const double tt = now();
  std::unique_ptr<bool[]> blocked(new bool[n]);
  RayBatch batch;
  for (int k = 0; k < 3; ++k) {
    batch.org[k] = StridedView<const float>(&rays[0].o.x + k, n, sizeof(ShadowRay));
    batch.dir[k] = StridedView<const float>(&rays[0].d.x + k, n, sizeof(ShadowRay));
  }
  static const float zero = 0.0f;
  batch.tnear = RayBatch::uniform(zero, n);
  batch.tfar = StridedView<const float>(&rays[0].tfar, n, sizeof(ShadowRay));
  s.occluded(batch, {blocked.get(), n}, cancel);
  st.trace_seconds += now() - tt;
  st.shadow_rays += n;
  for (std::size_t i = 0; i < n; ++i)
    if (blocked[i]) rays[i].pixel = -1;
}

// Supersampling renders s x s samples per pixel as a frame s times larger and averages
// them (box filter, in linear light after exposure), then encodes; the ids are those of
// each pixel's sample nearest to its center.
Frame RendererImpl::render(const Camera& camera, const RenderOptions& options) const {
  std::lock_guard<std::mutex> lock(mutex);
  const int s = options.supersample;
  if (s < 1 || s > 4) throw std::invalid_argument("render: supersample must be in 1..4, got " + std::to_string(s));
  if (s == 1) return render_samples(camera, options);
  if (options.width < 1 || options.height < 1 || options.width * s > kMaxFramebufferSize ||
      options.height * s > kMaxFramebufferSize)
    throw std::invalid_argument("render: width and height times supersample must be in 1.." +
                                std::to_string(kMaxFramebufferSize) + ", got " + std::to_string(options.width) + "x" +
                                std::to_string(options.height) + " times " + std::to_string(s));
  RenderOptions big = options;
  big.width *= s;
  big.height *= s;
  big.supersample = 1;
  Frame fine = render_samples(camera, big);
  const double t0 = now();
  const int W = options.width, H = options.height, BW = big.width;
  Frame frame;
  frame.width = W, frame.height = H;
  const std::size_t npix = std::size_t(W) * H;
  frame.hdr.assign(npix * 3, 0.0f);
  frame.color.resize(npix * 3);
  frame.instance.resize(npix);
  frame.triangle.resize(npix);
  const Encoder encoder(options.tone_map, options.transfer);
  const float weight = 1.0f / float(s * s);
  pool.execute([&] {
    tbb::parallel_for(0, H, [&](int y) {
      for (int x = 0; x < W; ++x) {
        const std::size_t p = std::size_t(y) * W + x;
        float acc[3] = {0, 0, 0};
        for (int j = 0; j < s; ++j)
          for (int i = 0; i < s; ++i) {
            const float* h = &fine.hdr[(std::size_t(y * s + j) * BW + std::size_t(x * s + i)) * 3];
            for (int c = 0; c < 3; ++c) acc[c] += h[c];
          }
        for (int c = 0; c < 3; ++c) {
          frame.hdr[p * 3 + std::size_t(c)] = acc[c] * weight;
          frame.color[p * 3 + std::size_t(c)] = encoder(acc[c] * weight);
        }
        const std::size_t center = std::size_t(y * s + s / 2) * BW + std::size_t(x * s + s / 2);
        frame.instance[p] = fine.instance[center];
        frame.triangle[p] = fine.triangle[center];
      }
    });
  });
  frame.stats = fine.stats;
  frame.stats.pixels_covered = 0;
  for (std::int32_t id : frame.instance) frame.stats.pixels_covered += id >= 0;
  frame.stats.shade_seconds += now() - t0;
  frame.stats.seconds += now() - t0;
  return frame;
}

Frame RendererImpl::render_samples(const Camera& camera, const RenderOptions& options) const {
  const double t_start = now();
  if (options.width < 1 || options.height < 1 || options.width > kMaxFramebufferSize ||
      options.height > kMaxFramebufferSize)
    throw std::invalid_argument("render: width and height must be in 1.." + std::to_string(kMaxFramebufferSize) +
                                ", got " + std::to_string(options.width) + "x" + std::to_string(options.height));
  if (options.max_depth < 0 || options.max_depth > 64)
    throw std::invalid_argument("render: max_depth must be in 0..64, got " + std::to_string(options.max_depth));
  if (options.anisotropy < 1 || options.anisotropy > 16)
    throw std::invalid_argument("render: anisotropy must be in 1..16, got " + std::to_string(options.anisotropy));
  for (float c : options.background)
    if (!(c >= 0.0f) || !std::isfinite(c)) throw std::invalid_argument("render: background must be finite and >= 0");
  for (float c : options.ambient)
    if (!(c >= 0.0f) || !std::isfinite(c)) throw std::invalid_argument("render: ambient must be finite and >= 0");
  if (!std::isfinite(options.exposure)) throw std::invalid_argument("render: exposure must be finite");
  if (camera.type == Camera::Type::perspective && !(camera.yfov_deg > 0.0 && camera.yfov_deg < 180.0))
    throw std::invalid_argument("render: the camera's yfov must be in (0, 180) degrees");
  if (!(camera.znear > 0.0) || !(camera.zfar > camera.znear))
    throw std::invalid_argument("render: the camera needs 0 < znear < zfar");
  const int W = options.width, H = options.height;
  const CameraRays cam(camera, W, H);
  max_anisotropy = options.anisotropy;

  FrameContext f;
  f.options = &options;
  f.camera = &cam;
  f.trace = options.mode != RenderMode::raster;
  f.light_count = int(scene.lights.size());
  f.background = Vector3f{options.background[0], options.background[1], options.background[2]};
  f.ambient = Vector3f{options.ambient[0], options.ambient[1], options.ambient[2]};
  const int L = f.light_count;

  Frame frame;
  frame.width = W, frame.height = H;
  const std::size_t npix = std::size_t(W) * std::size_t(H);
  std::vector<float> hdr(npix * 3, 0.0f);
  frame.instance.assign(npix, -1);
  frame.triangle.assign(npix, -1);
  RenderStats& st = frame.stats;

  // Primary visibility from the rasterizer (raster, hybrid).
  const bool rasterize = options.mode != RenderMode::raytrace;
  if (rasterize) {
    const double t0 = now();
    if (!raster || raster->width() != W || raster->height() != H)
      raster = std::make_unique<Rasterizer>(W, H, pool.threads());
    raster->clear(1.0f);
    for (const Instance& inst : scene.instances) {
      const Mesh& mesh = scene.meshes[inst.mesh];
      const Material& m = mesh.material >= 0 ? scene.materials[std::size_t(mesh.material)] : default_material;
      const InstanceInfo& info = instances[std::size_t(&inst - scene.instances.data())];
      const Mat4 mvp = cam.view_projection * inst.transform;
      DrawCall call;
      call.positions = {mesh.positions.data(), mesh.positions.size()};
      call.mvp = &mvp;
      call.triangles = {reinterpret_cast<const Triangle*>(mesh.triangles.data()), mesh.triangles.size()};
      // A negative determinant turns the winding (glTF): cull the other side.
      call.cull = m.double_sided ? CullMode::none : info.det_sign < 0 ? CullMode::front : CullMode::back;
      call.cancel = options.cancel;
      raster->draw(call);
    }
    st.triangles_drawn = triangles;
    st.raster_seconds = now() - t0;
  }
  if (options.progress) options.progress(rasterize ? 0.05 : 0.0);

  // The visibility buffer, read per pixel below (each accessor call locks the rasterizer).
  const std::int32_t* vis_draw = rasterize ? raster->draw_id() : nullptr;
  const std::int32_t* vis_triangle = rasterize ? raster->triangle_id() : nullptr;
  const float* vis_bary = rasterize ? raster->barycentrics() : nullptr;
  const int band_rows = std::max(1, std::min(H, 65536 / W));
  std::vector<Path> paths, next;
  std::vector<HitRecord> records;
  std::vector<Vector3f> emitted;
  std::vector<float> coverage;
  std::vector<ShadowRay> shadows;
  std::vector<Path> children;
  Hits hits;

  for (int y0 = 0; y0 < H; y0 += band_rows) {
    check_cancel(options.cancel, "render");
    const int y1 = std::min(H, y0 + band_rows);
    const double ts = now();
    paths.clear();
    records.clear();
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < W; ++x) {
        const std::int32_t pixel = y * W + x;
        if (rasterize && vis_triangle[pixel] < 0) {
          for (int c = 0; c < 3; ++c) hdr[std::size_t(pixel) * 3 + c] = f.background[c];
          continue;
        }
        Path p{};
        cam.ray(float(x) + 0.5f, float(y) + 0.5f, p.o, p.d);
        p.tnear = cam.znear;
        p.tfar = cam.zfar;
        p.weight = splat(1.0f);
        p.pixel = pixel;
        p.camera = 1;
        paths.push_back(p);
        if (rasterize) {
          HitRecord r;
          r.inst = vis_draw[pixel];
          r.prim = vis_triangle[pixel];
          r.u = vis_bary[2 * std::size_t(pixel)];
          r.v = vis_bary[2 * std::size_t(pixel) + 1];
          r.rasterized = true;
          records.push_back(r);
        }
      }
    if (!rasterize) st.primary_rays += paths.size();
    st.shade_seconds += now() - ts;

    bool first = true;
    while (!paths.empty()) {
      const std::size_t n = paths.size();
      // Hits: the visibility buffer's for the first wave of raster / hybrid, else rays.
      if (!(first && rasterize)) {
        const double tt = now();
        RayBatch batch;
        for (int k = 0; k < 3; ++k) {
          batch.org[k] = StridedView<const float>(&paths[0].o.x + k, n, sizeof(Path));
          batch.dir[k] = StridedView<const float>(&paths[0].d.x + k, n, sizeof(Path));
        }
        batch.tnear = StridedView<const float>(&paths[0].tnear, n, sizeof(Path));
        batch.tfar = StridedView<const float>(&paths[0].tfar, n, sizeof(Path));
        accel.intersect(batch, hits, options.cancel);
        st.trace_seconds += now() - tt;
        records.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          records[i].inst = hits.inst_id[i];
          records[i].prim = hits.prim_id[i];
          records[i].u = hits.u[i];
          records[i].v = hits.v[i];
          records[i].t = hits.t[i];
        }
      }
      first = false;
      const double ts2 = now();
      emitted.assign(n, Vector3f{});
      coverage.assign(n, 0.0f);
      shadows.resize(n * std::size_t(L));
      children.resize(n * 3);
      pool.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
          check_cancel(options.cancel, "render");
          for (std::size_t i = r.begin(); i < r.end(); ++i) {
            const HitRecord& h = records[i];
            if (h.inst < 0) {
              emitted[i] = paths[i].weight * f.background;
              for (int k = 0; k < L; ++k) shadows[i * std::size_t(L) + std::size_t(k)].pixel = -1;
              for (int k = 0; k < 3; ++k) children[i * 3 + std::size_t(k)].pixel = -1;
              continue;
            }
            coverage[i] = shade(f, paths[i], h, emitted[i], shadows.data() + i * std::size_t(L), &children[i * 3]);
          }
        });
      });
      // Gather in path order: deterministic for any thread count.
      next.clear();
      std::size_t shadow_count = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const Path& p = paths[i];
        float* px = &hdr[std::size_t(p.pixel) * 3];
        px[0] += emitted[i].x, px[1] += emitted[i].y, px[2] += emitted[i].z;
        const HitRecord& h = records[i];
        if (p.camera && h.inst >= 0 && coverage[i] > 0.0f && frame.instance[std::size_t(p.pixel)] < 0) {
          frame.instance[std::size_t(p.pixel)] = h.inst;
          frame.triangle[std::size_t(p.pixel)] = h.prim;
        }
        for (int k = 0; k < L; ++k) {
          const ShadowRay& s = shadows[i * std::size_t(L) + std::size_t(k)];
          if (s.pixel >= 0) shadows[shadow_count++] = s;
        }
        for (int k = 0; k < 3; ++k) {
          const Path& c = children[i * 3 + std::size_t(k)];
          if (c.pixel >= 0) next.push_back(c);
        }
      }
      shadows.resize(shadow_count);
      st.shade_seconds += now() - ts2;

      if (shadow_count > 0) {
        if (!f.trace || !options.shadows) {
          for (const ShadowRay& s : shadows) {
            float* px = &hdr[std::size_t(s.pixel) * 3];
            px[0] += s.radiance.x, px[1] += s.radiance.y, px[2] += s.radiance.z;
          }
        } else {
          if (!clear_accel) {
            occlude(accel, shadows, st, options.cancel);
          } else {
            if (opaque_accel) occlude(*opaque_accel, shadows, st, options.cancel);
            transmit_shadows(f, shadows, st);
          }
          for (const ShadowRay& s : shadows) {
            if (s.pixel < 0) continue;
            float* px = &hdr[std::size_t(s.pixel) * 3];
            px[0] += s.radiance.x, px[1] += s.radiance.y, px[2] += s.radiance.z;
          }
        }
      }
      for (const Path& c : next) (c.camera ? st.primary_rays : st.secondary_rays) += 1;
      std::swap(paths, next);
    }
    if (options.progress) options.progress((rasterize ? 0.05 : 0.0) + (rasterize ? 0.95 : 1.0) * double(y1) / H);
  }

  // Exposure, tone mapping, encoding.
  const double te = now();
  const Encoder encoder(options.tone_map, options.transfer);
  const float scale = std::exp2(options.exposure);
  frame.color.resize(npix * 3);
  pool.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, npix, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i)
        for (int c = 0; c < 3; ++c) {
          float& v = hdr[i * 3 + std::size_t(c)];
          v *= scale;
          frame.color[i * 3 + std::size_t(c)] = encoder(v);
        }
    });
  });
  frame.hdr = std::move(hdr);
  for (std::int32_t id : frame.instance) st.pixels_covered += id >= 0;
  st.shade_seconds += now() - te;
  st.seconds = now() - t_start;
  return frame;
}

// ---------------------------------------------------------------------------------------
const char* render_mode_name(RenderMode m) noexcept {
  switch (m) {
    case RenderMode::raster: return "raster";
    case RenderMode::raytrace: return "raytrace";
    case RenderMode::hybrid: return "hybrid";
  }
  return "?";
}

RenderMode parse_render_mode(const char* name) {
  const std::string s = name ? name : "";
  if (s == "raster") return RenderMode::raster;
  if (s == "raytrace") return RenderMode::raytrace;
  if (s == "hybrid") return RenderMode::hybrid;
  throw std::invalid_argument("render mode must be 'raster', 'raytrace' or 'hybrid', got '" + s + "'");
}

Camera default_camera(const RenderScene& scene) {
  const auto b = scene.bounds();
  Camera c;
  c.yfov_deg = 45.0;
  if (!(b[0].x <= b[1].x)) return c;
  const double cx = 0.5 * (double(b[0].x) + b[1].x), cy = 0.5 * (double(b[0].y) + b[1].y),
               cz = 0.5 * (double(b[0].z) + b[1].z);
  const double dx = double(b[1].x) - b[0].x, dy = double(b[1].y) - b[0].y, dz = double(b[1].z) - b[0].z;
  const double radius = std::max(1e-6, 0.5 * std::sqrt(dx * dx + dy * dy + dz * dz));
  // Far enough that the bounding sphere fits the vertical field of view, slightly above.
  const double dist = radius / std::sin(c.yfov_deg * kPi / 360.0);
  const double dir[3] = {0.0, 0.25, 1.0};
  const double dl = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  c.camera_to_world = inverse_affine(
      look_at({cx + dist * dir[0] / dl, cy + dist * dir[1] / dl, cz + dist * dir[2] / dl}, {cx, cy, cz}, {0, 1, 0}));
  c.znear = std::max(1e-4, (dist - radius) * 0.5);
  c.zfar = kInf;
  return c;
}

Renderer::Renderer(RenderScene scene, Backend backend, int threads)
    : m_impl(std::make_unique<RendererImpl>(std::move(scene), backend, detail::check_threads(threads, "Renderer"))) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Frame Renderer::render(const Camera& camera, const RenderOptions& options) const {
  return m_impl->render(camera, options);
}
double Renderer::build_seconds() const { return m_impl->build_seconds; }
std::uint64_t Renderer::triangle_count() const { return m_impl->triangles; }
Backend Renderer::backend() const { return m_impl->accel.backend(); }
int Renderer::threads() const { return m_impl->pool.threads(); }

}  // namespace gfxcore
