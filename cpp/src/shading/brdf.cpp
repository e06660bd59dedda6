// BRDFs and tone mapping (gfxcore/shading.h): validation and ISA dispatch.
#include <gfxcore/cpu.h>
#include <gfxcore/shading.h>

#include "build_config.h"
#include "shading/brdf.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore::shading {
namespace {

template <class T>
void check(std::size_t count, StridedView<T> view, const char* fn, const char* name) {
  if (view.size() != count && view.size() != 1)
    throw std::invalid_argument(std::string(fn) + ": " + name + " has " + std::to_string(view.size()) +
                                " elements; expected " + std::to_string(count) + " or 1");
  if (view.data() == nullptr) throw std::invalid_argument(std::string(fn) + ": " + name + " is null");
}

// One element repeats through stride 0.
template <class T>
std::size_t stride_of(StridedView<T> view) { return view.size() == 1 ? 0 : view.stride_bytes(); }

const std::byte* bytes(const void* p) { return static_cast<const std::byte*>(p); }

detail::Inputs inputs(std::size_t count, StridedView<const Vector3f> n, StridedView<const Vector3f> l,
                      StridedView<const Vector3f> v, StridedView<const float> roughness) {
  detail::Inputs in{};
  in.count = count;
  in.n = bytes(n.data());
  in.l = bytes(l.data());
  in.v = bytes(v.data());
  in.roughness = bytes(roughness.data());
  in.n_stride = stride_of(n);
  in.l_stride = stride_of(l);
  in.v_stride = stride_of(v);
  in.roughness_stride = stride_of(roughness);
  return in;
}

bool gather_ok(const detail::Inputs& in) {
  const std::size_t limit = static_cast<std::size_t>(std::numeric_limits<int>::max()) / 8;
  for (std::size_t s : {in.n_stride, in.l_stride, in.v_stride, in.roughness_stride, in.f0_stride, in.base_stride,
                        in.metalness_stride})
    if (s > limit) return false;
  return true;
}

}  // namespace

void cook_torrance(std::size_t count, StridedView<const Vector3f> n, StridedView<const Vector3f> l,
                   StridedView<const Vector3f> v, StridedView<const float> roughness, StridedView<const float> f0,
                   float* D, float* F, float* G, float* f_r) {
  if (count == 0) return;
  check(count, n, "cook_torrance", "n");
  check(count, l, "cook_torrance", "l");
  check(count, v, "cook_torrance", "v");
  check(count, roughness, "cook_torrance", "roughness");
  check(count, f0, "cook_torrance", "f0");
  detail::Inputs in = inputs(count, n, l, v, roughness);
  in.f0 = bytes(f0.data());
  in.f0_stride = stride_of(f0);
  in.gather_ok = gather_ok(in);
  const detail::TermsOut out{D, F, G, f_r};
#if GFXCORE_HAVE_AVX2
  if (active_isa() >= Isa::avx2) return avx2::cook_torrance(in, out);
#endif
  scalar::cook_torrance(in, out);
}

void metal_rough(std::size_t count, StridedView<const Vector3f> n, StridedView<const Vector3f> l,
                 StridedView<const Vector3f> v, StridedView<const Vector3f> base, StridedView<const float> metalness,
                 StridedView<const float> roughness, float* out) {
  if (count == 0) return;
  check(count, n, "metal_rough", "n");
  check(count, l, "metal_rough", "l");
  check(count, v, "metal_rough", "v");
  check(count, base, "metal_rough", "base");
  check(count, metalness, "metal_rough", "metalness");
  check(count, roughness, "metal_rough", "roughness");
  if (out == nullptr) throw std::invalid_argument("metal_rough: out is null");
  detail::Inputs in = inputs(count, n, l, v, roughness);
  in.base = bytes(base.data());
  in.base_stride = stride_of(base);
  in.metalness = bytes(metalness.data());
  in.metalness_stride = stride_of(metalness);
  in.gather_ok = gather_ok(in);
#if GFXCORE_HAVE_AVX2
  if (active_isa() >= Isa::avx2) return avx2::metal_rough(in, out);
#endif
  scalar::metal_rough(in, out);
}

// One sample: the width-1 kernel directly (every ISA rounds identically, and a single
// sample gains nothing from dispatch or argument checks).
CookTorrance cook_torrance(Vector3f n, Vector3f l, Vector3f v, float roughness, float f0) {
  CookTorrance r{};
  detail::Inputs in = inputs(1, {&n, 1}, {&l, 1}, {&v, 1}, {&roughness, 1});
  in.f0 = bytes(&f0);
  in.f0_stride = 0;
  scalar::cook_torrance(in, {&r.D, &r.F, &r.G, &r.f_r});
  return r;
}

float metal_rough(Vector3f n, Vector3f l, Vector3f v, float base, float metalness, float roughness) {
  const Vector3f b{base, base, base};
  float out[3];
  detail::Inputs in = inputs(1, {&n, 1}, {&l, 1}, {&v, 1}, {&roughness, 1});
  in.base = bytes(&b);
  in.metalness = bytes(&metalness);
  scalar::metal_rough(in, out);
  return out[0];
}

float blinn_phong(Vector3f n, Vector3f l, Vector3f v, float k_s, float shininess) {
  float h[3] = {l.x + v.x, l.y + v.y, l.z + v.z};
  const float len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  if (!(len > 0.0f)) return 0.0f;
  const float ndh = (n.x * h[0] + n.y * h[1] + n.z * h[2]) / len;
  if (!(n.x * l.x + n.y * l.y + n.z * l.z > 0.0f) || !(n.x * v.x + n.y * v.y + n.z * v.z > 0.0f)) return 0.0f;
  return k_s * std::pow(std::fmax(ndh, 0.0f), shininess);
}

float srgb_encode(float x) {
  if (!(x > 0.0031308f)) return 12.92f * std::fmax(x, 0.0f);
  return 1.055f * std::pow(std::fmin(x, 1.0f), 1.0f / 2.4f) - 0.055f;
}

float srgb_decode(float x) {
  if (!(x > 0.04045f)) return std::fmax(x, 0.0f) / 12.92f;
  return std::pow((std::fmin(x, 1.0f) + 0.055f) / 1.055f, 2.4f);
}

float gamma_encode(float x, float gamma) { return std::pow(std::fmax(x, 0.0f), 1.0f / gamma); }

}  // namespace gfxcore::shading
