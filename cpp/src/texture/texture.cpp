// Textures: construction, the mip pyramid and filtered sampling (gfxcore/texture.h).
#include <gfxcore/shading.h>
#include <gfxcore/texture.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gfxcore {
namespace {

constexpr int kMaxSize = 1 << 15;

int wrap_index(int i, int n, Wrap w) {
  if (static_cast<unsigned>(i) < static_cast<unsigned>(n)) return i;  // inside: every mode agrees
  switch (w) {
    case Wrap::clamp: return std::min(std::max(i, 0), n - 1);
    case Wrap::mirror: {
      const int p = 2 * n, m = ((i % p) + p) % p;
      return m < n ? m : p - 1 - m;
    }
    case Wrap::repeat: break;
  }
  return ((i % n) + n) % n;
}

// Source texels and weights of destination texel i when halving a size-n axis.
int taps(int i, int n, int out_n, std::array<int, 3>& idx, std::array<float, 3>& wt) {
  if (n == 1) {
    idx[0] = 0;
    wt[0] = 1.0f;
    return 1;
  }
  if (i == out_n - 1 && n % 2 == 1) {  // the last of an odd axis takes three
    idx = {2 * i, 2 * i + 1, 2 * i + 2};
    wt = {1.0f / 3, 1.0f / 3, 1.0f / 3};
    return 3;
  }
  idx[0] = 2 * i;
  idx[1] = 2 * i + 1;
  wt[0] = wt[1] = 0.5f;
  return 2;
}

float length(float x, float y) { return std::sqrt(x * x + y * y); }

// floor(x) as an int; coordinates beyond +-2^30 texels (meaningless in float anyway) are
// clamped there, so the conversion is always defined. (Without SSE4.1, std::floor is a
// library call; truncation and a correction are not.)
float clamp_coordinate(float x) { return std::min(std::max(x, -1073741824.0f), 1073741824.0f); }
int floor_index(float x) {
  x = clamp_coordinate(x);
  const int t = static_cast<int>(x);  // truncates toward zero
  return t - (x < static_cast<float>(t) ? 1 : 0);
}

}  // namespace

Texture::Texture(const float* texels, int width, int height, int channels, Wrap wrap, bool mipmaps)
    : Texture(texels, width, height, channels, wrap, wrap, mipmaps) {}

Texture::Texture(const float* texels, int width, int height, int channels, Wrap wrap_u, Wrap wrap_v, bool mipmaps) {
  if (texels == nullptr) throw std::invalid_argument("Texture: texels is null");
  float* level0 = allocate(width, height, channels, wrap_u, wrap_v, mipmaps);
  const std::size_t n = std::size_t(width) * height * channels;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(texels[i])) throw std::invalid_argument("Texture: texels must be finite");
    level0[i] = texels[i];
  }
  build();
}

Texture Texture::from_u8(const std::uint8_t* texels, int width, int height, int channels, bool srgb, Wrap wrap,
                         bool mipmaps) {
  return from_u8(texels, width, height, channels, srgb, wrap, wrap, mipmaps);
}

Texture Texture::from_u8(const std::uint8_t* texels, int width, int height, int channels, bool srgb, Wrap wrap_u,
                         Wrap wrap_v, bool mipmaps) {
  if (texels == nullptr) throw std::invalid_argument("Texture: texels is null");
  Texture t;
  float* out = t.allocate(width, height, channels, wrap_u, wrap_v, mipmaps);
  float lut[2][256];
  for (int i = 0; i < 256; ++i) {
    lut[0][i] = float(i) / 255.0f;
    lut[1][i] = srgb ? shading::srgb_decode(float(i) / 255.0f) : lut[0][i];
  }
  // Per channel: color channels through the transfer function, a fourth (alpha) linear.
  const float* table[4] = {lut[1], lut[1], lut[1], lut[0]};
  const std::size_t pixels = std::size_t(width) * height;
  for (std::size_t p = 0; p < pixels; ++p)
    for (int c = 0; c < channels; ++c) out[p * channels + c] = table[c][texels[p * channels + c]];
  t.build();
  return t;
}

float* Texture::allocate(int width, int height, int channels, Wrap wrap_u, Wrap wrap_v, bool mipmaps) {
  if (width < 1 || height < 1 || width > kMaxSize || height > kMaxSize)
    throw std::invalid_argument("Texture: width and height must be in 1.." + std::to_string(kMaxSize) + ", got " +
                                std::to_string(width) + "x" + std::to_string(height));
  if (channels < 1 || channels > 4)
    throw std::invalid_argument("Texture: channels must be 1 to 4, got " + std::to_string(channels));
  m_channels = channels;
  m_wrap_u = wrap_u;
  m_wrap_v = wrap_v;
  m_levels.clear();
  m_levels.push_back({width, height, 0, nullptr});  // (not `= {{...}}`: GCC 14 warns falsely)
  std::size_t total = std::size_t(width) * height * channels;
  if (mipmaps)
    for (int w = width, h = height; w > 1 || h > 1;) {
      w = std::max(1, w / 2);
      h = std::max(1, h / 2);
      m_levels.push_back({w, h, total, nullptr});
      total += std::size_t(w) * h * channels;
    }
  // kTexelPad floats after the pyramid: the shading kernels read a texel's channels as
  // four floats from any channel (simd::gather3_padded).
  m_texels = std::make_shared<std::vector<float>>(total + kTexelPad);
  return m_texels->data();
}

void Texture::build() {
  float* data = m_texels->data();
  const int c = m_channels;
  for (std::size_t k = 1; k < m_levels.size(); ++k) {
    const Level& src = m_levels[k - 1];
    const Level& dst = m_levels[k];
    for (int j = 0; j < dst.height; ++j) {
      std::array<int, 3> yi, xi;
      std::array<float, 3> yw, xw;
      const int ny = taps(j, src.height, dst.height, yi, yw);
      for (int i = 0; i < dst.width; ++i) {
        const int nx = taps(i, src.width, dst.width, xi, xw);
        float acc[4] = {0, 0, 0, 0};
        for (int b = 0; b < ny; ++b)
          for (int a = 0; a < nx; ++a) {
            const float* t = data + src.offset + (std::size_t(yi[b]) * src.width + xi[a]) * c;
            for (int ch = 0; ch < c; ++ch) acc[ch] += yw[b] * xw[a] * t[ch];
          }
        float* o = data + dst.offset + (std::size_t(j) * dst.width + i) * c;
        for (int ch = 0; ch < c; ++ch) o[ch] = acc[ch];
      }
    }
  }
  for (Level& l : m_levels) l.data = data + l.offset;
}

int Texture::width() const { return m_levels[0].width; }
int Texture::height() const { return m_levels[0].height; }
int Texture::channels() const { return m_channels; }
Wrap Texture::wrap() const { return m_wrap_u; }
Wrap Texture::wrap_u() const { return m_wrap_u; }
Wrap Texture::wrap_v() const { return m_wrap_v; }
int Texture::levels() const { return int(m_levels.size()); }

int Texture::level_width(int level) const {
  if (level < 0 || level >= levels()) throw std::out_of_range("Texture: no level " + std::to_string(level));
  return m_levels[std::size_t(level)].width;
}
int Texture::level_height(int level) const {
  if (level < 0 || level >= levels()) throw std::out_of_range("Texture: no level " + std::to_string(level));
  return m_levels[std::size_t(level)].height;
}
const float* Texture::level_data(int level) const {
  if (level < 0 || level >= levels()) throw std::out_of_range("Texture: no level " + std::to_string(level));
  return m_levels[std::size_t(level)].data;
}

float Texture::mip_level(Vec2f dx, Vec2f dy) const {
  const float w = float(width()), h = float(height());
  const float rho = std::max(length(w * dx.x, h * dx.y), length(w * dy.x, h * dy.y));
  return std::log2(rho);
}

// Sampling over the texture's levels (constructing one costs a few loads).
struct TextureSampler {
  const Texture::Level* level;
  int channels;
  Wrap wrap_u, wrap_v;
  int count;
  float width0, height0;

  explicit TextureSampler(const Texture& t)
      : level(t.m_levels.data()), channels(t.m_channels), wrap_u(t.m_wrap_u), wrap_v(t.m_wrap_v), count(int(t.m_levels.size())),
        width0(float(t.m_levels[0].width)), height0(float(t.m_levels[0].height)) {}

  float mip_level(Vec2f dx, Vec2f dy) const {
    return std::log2(std::max(length(width0 * dx.x, height0 * dx.y), length(width0 * dy.x, height0 * dy.y)));
  }

  void nearest(int k, float u, float v, float* out) const {
    const int w = level[k].width, h = level[k].height;
    const int i = wrap_index(floor_index(u * float(w)), w, wrap_u);
    const int j = wrap_index(floor_index(v * float(h)), h, wrap_v);
    const float* t = level[k].data + (std::size_t(j) * w + i) * channels;
    for (int c = 0; c < channels; ++c) out[c] = t[c];
  }

  void bilinear(int k, float u, float v, float* out) const {
    const int w = level[k].width, h = level[k].height;
    const float x = u * float(w) - 0.5f, y = v * float(h) - 0.5f;
    const int x0 = floor_index(x), y0 = floor_index(y);
    // The weights from the clamped coordinates, so that they stay in [0, 1].
    const float ax = clamp_coordinate(x) - static_cast<float>(x0), ay = clamp_coordinate(y) - static_cast<float>(y0);
    const int i0 = wrap_index(x0, w, wrap_u), i1 = wrap_index(x0 + 1, w, wrap_u);
    const int j0 = wrap_index(y0, h, wrap_v), j1 = wrap_index(y0 + 1, h, wrap_v);
    const float* base = level[k].data;
    const float* t00 = base + (std::size_t(j0) * w + i0) * channels;
    const float* t10 = base + (std::size_t(j0) * w + i1) * channels;
    const float* t01 = base + (std::size_t(j1) * w + i0) * channels;
    const float* t11 = base + (std::size_t(j1) * w + i1) * channels;
    for (int c = 0; c < channels; ++c) {
      const float top = t00[c] + ax * (t10[c] - t00[c]), bottom = t01[c] + ax * (t11[c] - t01[c]);
      out[c] = top + ay * (bottom - top);
    }
  }

  void trilinear(float u, float v, float lambda, float* out) const {
    const int last = count - 1;
    if (!(lambda > 0.0f) || last == 0) return bilinear(0, u, v, out);
    if (lambda >= float(last)) return bilinear(last, u, v, out);
    const int l0 = int(std::floor(lambda));
    const float t = lambda - float(l0);
    float a[4], b[4];
    bilinear(l0, u, v, a);
    bilinear(l0 + 1, u, v, b);
    for (int c = 0; c < channels; ++c) out[c] = a[c] + t * (b[c] - a[c]);
  }

  void anisotropic(float u, float v, Vec2f dx, Vec2f dy, int max_aniso, float* out) const {
    const float lx = length(width0 * dx.x, height0 * dx.y), ly = length(width0 * dy.x, height0 * dy.y);
    const float major = std::max(lx, ly), minor = std::min(lx, ly);
    const Vec2f axis = lx >= ly ? dx : dy;
    // The ratio may be infinite or NaN (degenerate derivatives): compare before converting.
    const float ratio = minor > 0.0f ? major / minor : float(max_aniso);
    const int n = ratio < float(max_aniso) ? std::max(1, int(std::ceil(ratio))) : max_aniso;
    const float lambda = std::log2(major / float(n));
    float acc[4] = {0, 0, 0, 0}, s[4];
    for (int k = 0; k < n; ++k) {
      const float o = (float(k) + 0.5f) / float(n) - 0.5f;
      trilinear(u + o * axis.x, v + o * axis.y, lambda, s);
      for (int c = 0; c < channels; ++c) acc[c] += s[c];
    }
    for (int c = 0; c < channels; ++c) out[c] = acc[c] / float(n);
  }
};

namespace {

template <class T>
void check_view(std::size_t count, StridedView<T> view, const char* name, bool required) {
  if (view.empty() && !required) return;
  if (view.size() != count && view.size() != 1)
    throw std::invalid_argument(std::string("Texture::sample: ") + name + " has " + std::to_string(view.size()) +
                                " elements; expected " + std::to_string(count) + " or 1");
}

}  // namespace

void Texture::sample(std::size_t count, StridedView<const Vec2f> uv, StridedView<const Vec2f> duv_dx,
                     StridedView<const Vec2f> duv_dy, Filter filter, int max_anisotropy, float* out) const {
  if (count == 0) return;
  if (out == nullptr) throw std::invalid_argument("Texture::sample: out is null");
  check_view(count, uv, "uv", true);
  const bool needs_derivatives = filter == Filter::trilinear || filter == Filter::anisotropic;
  check_view(count, duv_dx, "duv_dx", needs_derivatives);
  check_view(count, duv_dy, "duv_dy", needs_derivatives);
  if (needs_derivatives && (duv_dx.empty() || duv_dy.empty()))
    throw std::invalid_argument("Texture::sample: trilinear and anisotropic filtering need duv_dx and duv_dy");
  if (max_anisotropy < 1 || max_anisotropy > 16)
    throw std::invalid_argument("Texture::sample: max_anisotropy must be in 1..16, got " + std::to_string(max_anisotropy));
  const TextureSampler s(*this);
  auto at = [](const StridedView<const Vec2f>& v, std::size_t i) { return v.size() == 1 ? v[0] : v[i]; };
  auto run = [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Vec2f p = at(uv, i);
      float* o = out + i * std::size_t(m_channels);
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
        for (int c = 0; c < m_channels; ++c) o[c] = std::nanf("");
        continue;
      }
      switch (filter) {
        case Filter::nearest: s.nearest(0, p.x, p.y, o); break;
        case Filter::bilinear: s.bilinear(0, p.x, p.y, o); break;
        case Filter::trilinear: s.trilinear(p.x, p.y, s.mip_level(at(duv_dx, i), at(duv_dy, i)), o); break;
        case Filter::anisotropic: s.anisotropic(p.x, p.y, at(duv_dx, i), at(duv_dy, i), max_anisotropy, o); break;
      }
    }
  };
  // Small batches (the shading pass samples one point at a time) run on the caller's thread.
  constexpr std::size_t kGrain = 4096;
  if (count <= kGrain) return run(tbb::blocked_range<std::size_t>(0, count));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kGrain), run);
}

}  // namespace gfxcore
