// gfxcore/bvh.h: bounding volume hierarchies (BVH) and the ray-primitive tests they serve.
//
// Conventions:
// - Units are whatever the caller's coordinates are; all quantities are float32 except
//   where a function says otherwise. Right-handed world (gfxcore/math.h); a ray is
//   o + t d, t in [tnear, tfar]; d need not be unit length (t is in units of |d|).
// - Triangles (v0, v1, v2) are two-sided; the geometric normal (v1 - v0) x (v2 - v0)
//   faces the side from which v0, v1, v2 appear counter-clockwise. Barycentrics follow
//   Moller-Trumbore: the hit point is (1 - u - v) v0 + u v1 + v v2 (u weights v1, v
//   weights v2).
// - A Bvh is a binary tree over primitive bounding boxes, built with the surface area
//   heuristic (SAH, Goldsmith-Salmon 1987, MacDonald-Booth 1990):
//     C_split = C_trav + (A_L / A) N_L C_isect + (A_R / A) N_R C_isect,  C_leaf = N C_isect.
//   A node becomes a leaf when no split is cheaper than the leaf and it holds at most
//   max_leaf_size primitives. Two builders: binned (Wald 2007: centroids binned into
//   `bins` buckets per axis) and a full sweep over every sorted centroid (the quality
//   reference, O(N log N) with presorted axes).
// Thread safety: a built Bvh is immutable and may be read from any number of threads;
// refit() must not race with readers. Builds run on oneTBB inside the caller's arena
// (subtrees in parallel); the resulting tree does not depend on the thread count.
// Lifetime: a Bvh owns its nodes and primitive order; it keeps no pointer to the input.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/math.h>
#include <gfxcore/view.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <utility>
#include <vector>

namespace gfxcore {

// Axis-aligned box; empty (lo > hi) by default.
struct Aabb {
  Point3f lo{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
             std::numeric_limits<float>::infinity()};
  Point3f hi{-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
             -std::numeric_limits<float>::infinity()};
};

// Surface area of `box` in double precision; 0 for an empty box.
GFXCORE_API double surface_area(const Aabb& box);

enum class BuildMethod : int {
  binned = 0,  // binned SAH
  sweep = 1,   // full-sweep SAH (reference quality, slower)
};

// Number of bins per axis of the binned builder. Wald (2007) found 16 bins lose a few
// percent of SAH quality against a full sweep; 32 close most of the rest at twice the
// binning cost. 16 keeps the build fast; tests/cpp/test_bvh.cpp measures the gap.
inline constexpr int kDefaultBins = 16;
// Largest leaf. 8 triangles is where the leaf's linear scan costs about as much as two
// more levels of box tests; the SAH keeps most leaves far smaller.
inline constexpr int kDefaultMaxLeafSize = 8;

struct BuildOptions {
  BuildMethod method = BuildMethod::binned;
  int bins = kDefaultBins;               // binned builder only; 2..256
  float traversal_cost = 1.0f;           // C_trav, > 0
  float intersection_cost = 1.0f;        // C_isect, > 0
  int max_leaf_size = kDefaultMaxLeafSize;  // 1..64
};

// One node, 32 bytes. A leaf (count > 0) holds primitives prim_indices()[first ..
// first + count); an interior node (count == 0) has children first and first + 1.
struct BvhNode {
  Aabb bounds;
  std::uint32_t first = 0;
  std::uint32_t count = 0;
  bool is_leaf() const { return count != 0; }
};

// The allocator of a Bvh's node array: std::allocator, except that a node made without
// arguments (resize) is left as the storage holds it. The builders size the array for the
// worst case, 2N - 1 nodes, write every node they make straight into it and then shrink
// it to the nodes made: no scratch array, no copy, and pages never written are never
// paid for (BvhNode is an aggregate with a trivial destructor, so raw storage holds one).
template <class T>
struct BvhNodeAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = BvhNodeAllocator<U>;
  };
  BvhNodeAllocator() = default;
  template <class U>
  BvhNodeAllocator(const BvhNodeAllocator<U>&) noexcept {}
  template <class U>
  void construct(U*) noexcept {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using BvhNodeVector = std::vector<BvhNode, BvhNodeAllocator<BvhNode>>;

struct BvhStats {
  std::size_t primitive_count = 0;
  std::size_t node_count = 0;
  std::size_t leaf_count = 0;
  std::size_t depth = 0;            // levels, a single leaf has depth 1
  std::size_t max_leaf_size = 0;    // largest leaf actually built
  // Sum over interior nodes of (A_n / A_root) C_trav plus over leaves of
  // (A_l / A_root) N_l C_isect, with the costs the tree was built with.
  double sah_cost = 0.0;
};

// SAH costs of the seed formula (for tests and tools), with the options' C_trav, C_isect.
GFXCORE_API double sah_split_cost(const Aabb& parent, const Aabb& left, std::size_t n_left,
                                  const Aabb& right, std::size_t n_right,
                                  const BuildOptions& options = {});
GFXCORE_API double sah_leaf_cost(std::size_t n, const BuildOptions& options = {});

class GFXCORE_API Bvh {
 public:
  Bvh() = default;
  Bvh(Bvh&&) noexcept = default;
  Bvh& operator=(Bvh&&) noexcept = default;
  Bvh(const Bvh&) = delete;
  Bvh& operator=(const Bvh&) = delete;

  // Builds over primitive i's bounding box prim_bounds[i] (its centroid is the box
  // center). Preconditions: at least one primitive, every box non-empty with finite
  // coordinates, valid options; throws std::invalid_argument naming the bad value.
  // Cost: binned O(N log N) with small constants; sweep O(N log N) with a sort first.
  static Bvh build(StridedView<const Aabb> prim_bounds, const BuildOptions& options = {});
  // As build(), over boxes the caller is done with: `prim_bounds` must have a stride of
  // kInPlaceStride bytes on a 32-byte boundary (room after each box), and the binned
  // builder turns its storage into its working array of primitive references in place
  // (no array of its own: 32 bytes less fresh memory per primitive), so the boxes'
  // contents are unspecified afterwards (the sweep builder only reads them). Same tree as
  // build() on the same boxes, same exceptions (the bad box named as it was given).
  static constexpr std::size_t kInPlaceStride = 32;
  static Bvh build_in_place(StridedView<Aabb> prim_bounds, const BuildOptions& options = {});

  // Recomputes every node's box bottom-up from new primitive boxes, keeping the tree
  // (O(N)). Valid whenever the primitive count is unchanged (throws
  // std::invalid_argument otherwise); the SAH quality may degrade as primitives move,
  // which a rebuild restores.
  void refit(StridedView<const Aabb> prim_bounds);

  const BvhNodeVector& nodes() const { return m_nodes; }  // root is nodes()[0]
  const std::vector<std::uint32_t>& prim_indices() const { return m_prims; }
  const BuildOptions& options() const { return m_options; }
  bool empty() const { return m_nodes.empty(); }
  Aabb bounds() const { return m_nodes.empty() ? Aabb{} : m_nodes[0].bounds; }
  BvhStats stats() const;

 private:
  static Bvh build_impl(StridedView<const Aabb> prim_bounds, void* in_place, const BuildOptions& options);

  BvhNodeVector m_nodes;
  std::vector<std::uint32_t> m_prims;
  BuildOptions m_options;
};

struct TriangleHit {
  float t, u, v;  // hit point o + t d = (1 - u - v) v0 + u v1 + v v2
};

// Watertight ray-triangle test of Woop, Benthin and Wald, "Watertight Ray/Triangle
// Intersection", JCGT 2(1), 2013: the ray is permuted and sheared so that it runs along
// +z from the origin, and the 2D edge functions U, V, W of the transformed vertices
// decide the hit; when any of them is exactly 0 the three are recomputed in double
// precision. Rays through a shared edge or vertex hit at least one of the triangles
// that share it (no ray slips through a closed mesh). Two-sided; returns the hit when
// tnear <= t <= tfar, else nothing (also for a zero or NaN direction or a degenerate
// triangle). This is the test the native backend traces with.
GFXCORE_API std::optional<TriangleHit> intersect_triangle(
    Point3f o, Vector3f d, Point3f v0, Point3f v1, Point3f v2, float tnear = 0.0f,
    float tfar = std::numeric_limits<float>::infinity());

}  // namespace gfxcore
