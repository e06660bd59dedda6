// Shared by the BVH and scene tests (test_bvh.cpp, test_bvh_build.cpp): boxes, random
// triangle soups and rays, and the binary tree's invariants.
#pragma once

#include <gfxcore/bvh.h>
#include <gfxcore/scene.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace gfxcore::bvh_test {

inline constexpr float kInf = std::numeric_limits<float>::infinity();
using Tri = std::array<std::uint32_t, 3>;

inline Aabb box(float x0, float y0, float z0, float x1, float y1, float z1) {
  Aabb b;
  b.lo = {x0, y0, z0};
  b.hi = {x1, y1, z1};
  return b;
}

inline bool contains(const Aabb& o, const Aabb& i) {
  return o.lo.x <= i.lo.x && o.lo.y <= i.lo.y && o.lo.z <= i.lo.z && o.hi.x >= i.hi.x && o.hi.y >= i.hi.y &&
         o.hi.z >= i.hi.z;
}
inline bool same(const Aabb& a, const Aabb& b) {
  return a.lo.x == b.lo.x && a.lo.y == b.lo.y && a.lo.z == b.lo.z && a.hi.x == b.hi.x && a.hi.y == b.hi.y &&
         a.hi.z == b.hi.z;
}
inline Aabb merge(Aabb a, const Aabb& b) {
  a.lo = {std::min(a.lo.x, b.lo.x), std::min(a.lo.y, b.lo.y), std::min(a.lo.z, b.lo.z)};
  a.hi = {std::max(a.hi.x, b.hi.x), std::max(a.hi.y, b.hi.y), std::max(a.hi.z, b.hi.z)};
  return a;
}

struct Soup {
  std::vector<Point3f> v;
  std::vector<Tri> f;
  std::vector<Aabb> boxes() const {
    std::vector<Aabb> b;
    for (const Tri& t : f) {
      Aabb x;
      for (auto i : t) x = merge(x, box(v[i].x, v[i].y, v[i].z, v[i].x, v[i].y, v[i].z));
      b.push_back(x);
    }
    return b;
  }
};

// Small random triangles in a cube (seeded).
inline Soup random_soup(std::size_t n, unsigned seed, float extent = 10.0f, float size = 0.5f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-extent, extent), off(-size, size);
  Soup s;
  for (std::size_t i = 0; i < n; ++i) {
    const Point3f c{pos(rng), pos(rng), pos(rng)};
    for (int k = 0; k < 3; ++k) s.v.push_back({c.x + off(rng), c.y + off(rng), c.z + off(rng)});
    s.f.push_back({std::uint32_t(3 * i), std::uint32_t(3 * i + 1), std::uint32_t(3 * i + 2)});
  }
  return s;
}

// Checks that every node bounds what is under it and every primitive is in one leaf.
inline void check_invariants(const Bvh& bvh, const std::vector<Aabb>& boxes, int max_leaf) {
  const auto& nodes = bvh.nodes();
  std::vector<int> seen(boxes.size(), 0);
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const BvhNode& n = nodes[stack.back()];
    stack.pop_back();
    if (n.is_leaf()) {
      EXPECT_LE(n.count, std::uint32_t(max_leaf));
      for (std::uint32_t k = 0; k < n.count; ++k) {
        const std::uint32_t p = bvh.prim_indices()[n.first + k];
        ++seen[p];
        EXPECT_TRUE(contains(n.bounds, boxes[p]));
      }
    } else {
      ASSERT_LT(n.first + 1, nodes.size());
      EXPECT_TRUE(contains(n.bounds, nodes[n.first].bounds));
      EXPECT_TRUE(contains(n.bounds, nodes[n.first + 1].bounds));
      stack.push_back(n.first);
      stack.push_back(n.first + 1);
    }
  }
  for (int s : seen) EXPECT_EQ(s, 1);
}

inline RayBatch rows(const std::vector<Point3f>& o, const std::vector<Vector3f>& d, const float& tnear, const float& tfar) {
  return RayBatch::from_rows({o.data(), o.size()}, {d.data(), d.size()}, RayBatch::uniform(tnear, o.size()),
                             RayBatch::uniform(tfar, o.size()));
}

inline void random_rays(std::size_t n, unsigned seed, float extent, std::vector<Point3f>& o, std::vector<Vector3f>& d) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-extent, extent);
  std::normal_distribution<float> g;
  o.resize(n);
  d.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    o[i] = {pos(rng), pos(rng), pos(rng)};
    d[i] = {g(rng), g(rng), g(rng)};
  }
}

}  // namespace gfxcore::bvh_test
