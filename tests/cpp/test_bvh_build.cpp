// BVH builders and the watertight triangle test against the seed's worked numbers and
// brute-force oracles: SAH costs, bins, leaf sizes, refit, in-place builds, bad input.
#include <gfxcore/bvh.h>
#include <gfxcore/cpu.h>
#include <gfxcore/scene.h>

#include "bvh_test_util.h"
#include "icosphere.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace gfxcore;
using namespace gfxcore::bvh_test;

// ---- seed numbers ------------------------------------------------------------------

TEST(Triangle, SeedMollerTrumboreExample) {
  const auto h = intersect_triangle({0.5f, 0.5f, 0}, {0, 0, -1}, {0, 0, -3}, {2, 0, -4}, {0, 2, -4});
  ASSERT_TRUE(h.has_value());
  EXPECT_FLOAT_EQ(h->t, 3.5f);
  EXPECT_FLOAT_EQ(h->u, 0.25f);
  EXPECT_FLOAT_EQ(h->v, 0.25f);
  // Hit point from barycentrics (1 - u - v, u, v) = (0.5, 0.25, 0.25).
  const float w = 1 - h->u - h->v;
  EXPECT_FLOAT_EQ(w, 0.5f);
  EXPECT_FLOAT_EQ(w * 0 + h->u * 2 + h->v * 0, 0.5f);
  EXPECT_FLOAT_EQ(w * 0 + h->u * 0 + h->v * 2, 0.5f);
  EXPECT_FLOAT_EQ(w * -3 + h->u * -4 + h->v * -4, -3.5f);
  EXPECT_FALSE(intersect_triangle({0.5f, 0.5f, 0}, {0, 0, -1}, {0, 0, -3}, {2, 0, -4}, {0, 2, -4}, 0, 3.4f));
  EXPECT_FALSE(intersect_triangle({0.5f, 0.5f, 0}, {0, 0, 1}, {0, 0, -3}, {2, 0, -4}, {0, 2, -4}));
  EXPECT_FALSE(intersect_triangle({1.5f, 1.5f, 0}, {0, 0, -1}, {0, 0, -3}, {2, 0, -4}, {0, 2, -4}));
  EXPECT_FALSE(intersect_triangle({0.5f, 0.5f, 0}, {0, 0, 0}, {0, 0, -3}, {2, 0, -4}, {0, 2, -4}));
  EXPECT_FALSE(intersect_triangle({0.5f, 0.5f, 0}, {NAN, 0, -1}, {0, 0, -3}, {2, 0, -4}, {0, 2, -4}));
}

TEST(Sah, SeedBoxCosts) {
  const Aabb parent = box(0, 0, 0, 4, 2, 2);  // area 40
  EXPECT_DOUBLE_EQ(surface_area(parent), 40.0);
  EXPECT_NEAR(sah_split_cost(parent, box(0, 0, 0, 2, 2, 2), 6, box(2, 0, 0, 4, 2, 2), 6), 8.2, 1e-12);
  EXPECT_NEAR(sah_split_cost(parent, box(0, 0, 0, 1, 2, 2), 3, box(1, 0, 0, 4, 2, 2), 9), 9.4, 1e-12);
  EXPECT_DOUBLE_EQ(sah_leaf_cost(12), 12.0);
}

TEST(Sah, BuildersPickTheSeedMidpointSplit) {
  // 12 primitives: 6 fill the left 2x2x2 half, 6 the right one.
  std::vector<Aabb> boxes;
  for (int i = 0; i < 6; ++i) boxes.push_back(box(0, 0, 0, 2, 2, 2));
  for (int i = 0; i < 6; ++i) boxes.push_back(box(2, 0, 0, 4, 2, 2));
  for (BuildMethod m : {BuildMethod::binned, BuildMethod::sweep}) {
    BuildOptions o;
    o.method = m;
    const Bvh bvh = Bvh::build({boxes.data(), boxes.size()}, o);
    const BvhStats s = bvh.stats();
    EXPECT_EQ(s.node_count, 3u);
    EXPECT_EQ(s.leaf_count, 2u);
    EXPECT_EQ(s.depth, 2u);
    EXPECT_NEAR(s.sah_cost, 8.2, 1e-9);
    // A leaf would cost 12: with a leaf limit of 12 and a dear traversal it stays one.
    o.max_leaf_size = 12;
    o.traversal_cost = 4.0f;  // 4 + 7.2 = 11.2 < 12: still split
    EXPECT_EQ(Bvh::build({boxes.data(), boxes.size()}, o).stats().node_count, 3u);
    o.traversal_cost = 5.0f;  // 12.2 > 12: leaf
    const BvhStats leaf = Bvh::build({boxes.data(), boxes.size()}, o).stats();
    EXPECT_EQ(leaf.node_count, 1u);
    EXPECT_NEAR(leaf.sah_cost, 12.0, 1e-12);
  }
}

// ---- BVH invariants ----------------------------------------------------------------

TEST(Bvh, InvariantsAndSweepQuality) {
  const Soup soup = random_soup(20000, 7);
  const auto boxes = soup.boxes();
  double cost[2];
  for (BuildMethod m : {BuildMethod::binned, BuildMethod::sweep}) {
    BuildOptions o;
    o.method = m;
    const Bvh bvh = Bvh::build({boxes.data(), boxes.size()}, o);
    check_invariants(bvh, boxes, o.max_leaf_size);
    const BvhStats s = bvh.stats();
    EXPECT_EQ(s.node_count, 2 * s.leaf_count - 1);
    EXPECT_LT(s.depth, 64u);
    cost[int(m)] = s.sah_cost;
  }
  RecordProperty("sah_binned", std::to_string(cost[0]));
  RecordProperty("sah_sweep", std::to_string(cost[1]));
  std::printf("SAH cost, 20000 random triangles: binned(16) %.3f sweep %.3f\n", cost[0], cost[1]);
  EXPECT_LE(cost[1], cost[0] * 1.01);
  EXPECT_GT(cost[1], cost[0] * 0.85);
}

TEST(Bvh, ManyBinsApproachTheSweep) {
  // More than 64 bins take the heap-allocated bin sets; 256 bins land within a small
  // fraction of the full sweep's cost (16 bins: within 1%, InvariantsAndSweepQuality).
  const auto boxes = random_soup(20000, 9).boxes();
  BuildOptions o;
  o.method = BuildMethod::sweep;
  const double sweep = Bvh::build({boxes.data(), boxes.size()}, o).stats().sah_cost;
  o.method = BuildMethod::binned;
  for (int bins : {65, 256}) {
    o.bins = bins;
    const Bvh bvh = Bvh::build({boxes.data(), boxes.size()}, o);
    check_invariants(bvh, boxes, o.max_leaf_size);
    std::printf("SAH cost, 20000 random triangles: binned(%d) %.3f sweep %.3f\n", bins, bvh.stats().sah_cost, sweep);
    EXPECT_LE(bvh.stats().sah_cost, sweep * 1.005);
    EXPECT_GE(bvh.stats().sah_cost, sweep * 0.99);
  }
}

TEST(Bvh, BinCountAndLeafSizeAreHonoured) {
  const auto boxes = random_soup(3000, 3).boxes();
  BuildOptions o;
  o.max_leaf_size = 2;
  o.intersection_cost = 100.0f;  // prefers big leaves, capped at 2
  o.bins = 4;
  const Bvh bvh = Bvh::build({boxes.data(), boxes.size()}, o);
  check_invariants(bvh, boxes, 2);
  EXPECT_LE(bvh.stats().max_leaf_size, 2u);
  // Identical centroids cannot be split by the SAH; a forced split halves them.
  std::vector<Aabb> same_boxes(100, box(0, 0, 0, 1, 1, 1));
  const Bvh b2 = Bvh::build({same_boxes.data(), same_boxes.size()});
  check_invariants(b2, same_boxes, kDefaultMaxLeafSize);
}

// The SAH cost of the tree a top-down builder makes when every node takes the best of
// all splits of its set in two (A_L N_L + A_R N_R, in double), with the seed's leaf rule;
// normalised by the root's area as BvhStats::sah_cost. Brute force over subsets.
double best_split_tree_cost(const std::vector<Aabb>& boxes, const std::vector<int>& set, const BuildOptions& o,
                            double root_area) {
  auto half = [](const Aabb& b) {
    const double dx = double(b.hi.x) - b.lo.x, dy = double(b.hi.y) - b.lo.y, dz = double(b.hi.z) - b.lo.z;
    return dx * dy + dy * dz + dz * dx;
  };
  auto bound = [&](const std::vector<int>& s) {
    Aabb b;
    for (int i : s) b = merge(b, boxes[i]);
    return b;
  };
  const std::size_t n = set.size();
  const double a = half(bound(set));
  const double leaf = a / root_area * double(n) * o.intersection_cost;
  if (n == 1) return leaf;
  double best = kInf;
  std::vector<int> best_l, best_r;
  for (unsigned m = 1; m + 1 < (1u << n); ++m) {
    std::vector<int> l, r;
    for (std::size_t i = 0; i < n; ++i) (m >> i & 1 ? l : r).push_back(set[i]);
    const double metric = half(bound(l)) * double(l.size()) + half(bound(r)) * double(r.size());
    if (metric < best) best = metric, best_l = l, best_r = r;
  }
  const bool fits = n <= std::size_t(o.max_leaf_size);
  if (fits && !(o.traversal_cost * a + o.intersection_cost * best < o.intersection_cost * double(n) * a)) return leaf;
  return a / root_area * o.traversal_cost + best_split_tree_cost(boxes, best_l, o, root_area) +
         best_split_tree_cost(boxes, best_r, o, root_area);
}

TEST(Bvh, SmallSetsTakeTheBestOfAllSplits) {
  // Up to 4 primitives the binned builder scores every split of the set (build_exact).
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> pos(-1, 1), size(0.01f, 3.0f);
  const float traversal[3] = {0.25f, 1.0f, 4.0f};
  std::size_t split_roots = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const std::size_t n = 2 + trial % 3;
    std::vector<Aabb> boxes;
    for (std::size_t i = 0; i < n; ++i) {
      const float x = pos(rng), y = pos(rng), z = pos(rng);
      boxes.push_back(box(x, y, z, x + size(rng), y + size(rng), z + size(rng)));
    }
    BuildOptions o;
    o.max_leaf_size = 1 + trial % 4;
    o.traversal_cost = traversal[trial / 3 % 3];
    const Bvh bvh = Bvh::build({boxes.data(), boxes.size()}, o);
    check_invariants(bvh, boxes, o.max_leaf_size);
    std::vector<int> all(n);
    for (std::size_t i = 0; i < n; ++i) all[i] = int(i);
    Aabb root;
    for (const Aabb& b : boxes) root = merge(root, b);
    const double a = surface_area(root) / 2;
    const double want = best_split_tree_cost(boxes, all, o, a);
    ASSERT_NEAR(bvh.stats().sah_cost, want, 1e-6 * want) << "trial " << trial;
    split_roots += !bvh.nodes()[0].is_leaf();
  }
  std::printf("small sets: %zu of 3000 roots split\n", split_roots);
  EXPECT_GT(split_roots, 1000u);  // both outcomes of the leaf rule are exercised
  EXPECT_LT(split_roots, 2800u);
}

TEST(Bvh, RefitEqualsBruteForceAndRebuildBounds) {
  Soup soup = random_soup(5000, 11);
  BuildOptions o;
  Bvh bvh = Bvh::build({soup.boxes().data(), soup.f.size()}, o);
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0, 0.3f);
  for (auto& p : soup.v) p = {p.x * 1.1f + g(rng), p.y + g(rng), p.z - g(rng)};
  const auto moved = soup.boxes();
  bvh.refit({moved.data(), moved.size()});
  check_invariants(bvh, moved, o.max_leaf_size);
  // Each node's box is exactly the union of its primitives' boxes (brute force).
  const auto& nodes = bvh.nodes();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    Aabb want;
    std::vector<std::uint32_t> stack{std::uint32_t(i)};
    while (!stack.empty()) {
      const BvhNode& n = nodes[stack.back()];
      stack.pop_back();
      if (n.is_leaf())
        for (std::uint32_t k = 0; k < n.count; ++k) want = merge(want, moved[bvh.prim_indices()[n.first + k]]);
      else
        stack.push_back(n.first), stack.push_back(n.first + 1);
    }
    ASSERT_TRUE(same(nodes[i].bounds, want)) << "node " << i;
  }
  EXPECT_TRUE(same(bvh.bounds(), Bvh::build({moved.data(), moved.size()}, o).bounds()));
  EXPECT_THROW(bvh.refit({moved.data(), 10}), std::invalid_argument);
}

TEST(Bvh, TheFirstBadBoxIsReported) {
  // The binned builder checks the boxes while it copies them, in parallel chunks; the
  // sweep checks them first. Both name the lowest bad index.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (BuildMethod m : {BuildMethod::binned, BuildMethod::sweep}) {
    for (int kind = 0; kind < 4; ++kind) {
      std::vector<Aabb> boxes = random_soup(20000, 5).boxes();
      Aabb& bad = boxes[13001];
      if (kind == 0) bad.lo.y = nan;
      if (kind == 1) bad.hi.z = kInf;
      if (kind == 2) bad.lo.x = -kInf;
      if (kind == 3) std::swap(bad.lo.x, bad.hi.x);  // empty
      boxes[17777].hi.x = nan;
      BuildOptions o;
      o.method = m;
      try {
        (void)Bvh::build({boxes.data(), boxes.size()}, o);
        ADD_FAILURE() << "no exception, kind " << kind;
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("primitive 13001 "), std::string::npos) << e.what();
      }
    }
  }
}

// Boxes laid out for Bvh::build_in_place: one per 32 bytes.
struct alignas(32) PaddedBox {
  Aabb box;
  float room[2];
};
StridedView<Aabb> padded_view(std::vector<PaddedBox>& p) { return {&p[0].box, p.size(), sizeof(PaddedBox)}; }
std::vector<PaddedBox> padded(const std::vector<Aabb>& boxes) {
  std::vector<PaddedBox> p(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) p[i].box = boxes[i];
  return p;
}

TEST(Bvh, BuildInPlaceGivesBuildsTree) {
  // The binned builder turns the boxes into its references in place; the tree must be
  // build()'s node for node (nodes are compared in depth-first order: their indices
  // depend on scheduling), and so for the sweep, which only reads them.
  const std::vector<Aabb> boxes = random_soup(30000, 7).boxes();
  for (BuildMethod m : {BuildMethod::binned, BuildMethod::sweep}) {
    BuildOptions o;
    o.method = m;
    const Bvh a = Bvh::build({boxes.data(), boxes.size()}, o);
    std::vector<PaddedBox> p = padded(boxes);
    const Bvh b = Bvh::build_in_place(padded_view(p), o);
    ASSERT_EQ(a.nodes().size(), b.nodes().size());
    EXPECT_EQ(a.prim_indices(), b.prim_indices());
    EXPECT_EQ(a.stats().sah_cost, b.stats().sah_cost);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> stack{{0, 0}};
    while (!stack.empty()) {
      const auto [i, j] = stack.back();
      stack.pop_back();
      const BvhNode &x = a.nodes()[i], &y = b.nodes()[j];
      ASSERT_EQ(x.count, y.count);
      ASSERT_EQ(std::memcmp(&x.bounds, &y.bounds, sizeof(Aabb)), 0);
      if (x.is_leaf()) {
        ASSERT_EQ(x.first, y.first);
      } else {
        stack.push_back({x.first, y.first});
        stack.push_back({x.first + 1, y.first + 1});
      }
    }
  }
}

TEST(Bvh, BuildInPlaceChecksItsInput) {
  std::vector<Aabb> boxes = random_soup(20000, 5).boxes();
  std::vector<Aabb> packed = boxes;
  EXPECT_THROW((void)Bvh::build_in_place({packed.data(), packed.size()}), std::invalid_argument);  // stride 24
  // The bad box is named as it was given, though the builder has overwritten the storage.
  boxes[13001].lo.y = std::numeric_limits<float>::quiet_NaN();
  boxes[17777].hi.x = kInf;
  std::string expected;
  try {
    (void)Bvh::build({boxes.data(), boxes.size()});
  } catch (const std::invalid_argument& e) {
    expected = e.what();
  }
  ASSERT_NE(expected.find("primitive 13001 "), std::string::npos) << expected;
  std::vector<PaddedBox> p = padded(boxes);
  try {
    (void)Bvh::build_in_place(padded_view(p));
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ("Bvh::build_in_place" + expected.substr(std::string("Bvh::build").size()), std::string(e.what()));
  }
}

TEST(Bvh, BadInputsThrow) {
  std::vector<Aabb> boxes = {box(0, 0, 0, 1, 1, 1), box(0, 0, 0, NAN, 1, 1)};
  EXPECT_THROW(Bvh::build({boxes.data(), 0}), std::invalid_argument);
  EXPECT_THROW(Bvh::build({boxes.data(), 2}), std::invalid_argument);
  BuildOptions o;
  o.bins = 1;
  EXPECT_THROW(Bvh::build({boxes.data(), 1}, o), std::invalid_argument);
  o = {};
  o.max_leaf_size = 0;
  EXPECT_THROW(Bvh::build({boxes.data(), 1}, o), std::invalid_argument);
}
