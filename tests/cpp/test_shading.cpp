// BRDFs in C++: the seed's Problem 6 through the scalar API and the batched kernels of
// every ISA, and broadcast (stride 0) inputs.
#include <gfxcore/cpu.h>
#include <gfxcore/shading.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

using namespace gfxcore;

TEST(Shading, SeedProblem6) {
  const float s2 = 1.0f / std::sqrt(2.0f);
  for (Isa isa : {Isa::scalar, Isa::avx2}) {
    set_max_isa(isa);
    const shading::CookTorrance c = shading::cook_torrance({0, 0, 1}, {-s2, 0, s2}, {s2, 0, s2}, 0.5f, 0.04f);
    EXPECT_NEAR(c.D, 5.093, 5e-4);
    EXPECT_NEAR(c.F, 0.04207, 5e-6);
    EXPECT_NEAR(c.G, 0.8022, 5e-5);
    EXPECT_NEAR(c.f_r, 0.08594, 5e-6);
  }
  set_max_isa(Isa::avx512);
  EXPECT_NEAR(shading::f0_from_ior(1.5f), 0.04f, 1e-7);
}

TEST(Shading, BatchedEqualsScalarAndIsaVariantsAgree) {
  std::mt19937 rng(5);
  std::normal_distribution<float> g;
  const std::size_t n = 37;  // not a multiple of 8
  std::vector<Vector3f> l(n), v(n);
  std::vector<float> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto unit = [&] {
      Vector3f d{g(rng), g(rng), std::fabs(g(rng))};
      const float len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      return Vector3f{d.x / len, d.y / len, d.z / len};
    };
    l[i] = unit();
    v[i] = unit();
    r[i] = 0.05f + 0.9f * float(i) / n;
  }
  const Vector3f normal{0, 0, 1};
  const float f0 = 0.04f;
  std::vector<float> out[2];
  for (int k = 0; k < 2; ++k) {
    if (k == 1 && supported_isa() < Isa::avx2) continue;
    set_max_isa(k == 0 ? Isa::scalar : Isa::avx2);
    out[k].resize(n);
    // The normal and f0 are broadcast: one element for all samples.
    shading::cook_torrance(n, {&normal, 1}, {l.data(), n}, {v.data(), n}, {r.data(), n}, {&f0, 1}, nullptr, nullptr,
                           nullptr, out[k].data());
  }
  set_max_isa(Isa::avx512);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(out[0][i], shading::cook_torrance(normal, l[i], v[i], r[i], f0).f_r) << i;
    if (!out[1].empty()) EXPECT_EQ(std::memcmp(&out[0][i], &out[1][i], 4), 0) << i;
  }
  EXPECT_THROW(shading::cook_torrance(n, {&normal, 1}, {l.data(), 2}, {v.data(), n}, {r.data(), n}, {&f0, 1}, nullptr,
                                      nullptr, nullptr, out[0].data()),
               std::invalid_argument);
}

TEST(Shading, ToneMapping) {
  EXPECT_NEAR(shading::srgb_encode(0.5f), 0.735357f, 1e-6f);
  EXPECT_NEAR(shading::srgb_decode(shading::srgb_encode(0.2f)), 0.2f, 1e-6f);
  EXPECT_FLOAT_EQ(shading::reinhard(1.0f), 0.5f);
  EXPECT_FLOAT_EQ(shading::exposure(1.0f, 2.0f), 4.0f);
  EXPECT_NEAR(shading::gamma_encode(0.5f), std::pow(0.5f, 1 / 2.2f), 1e-7f);
  EXPECT_FLOAT_EQ(shading::lambert(1.0f), 1.0f / shading::kPi);
}
