// The two SAH builders behind Bvh::build (build_binned.cpp, build_sweep.cpp) and what
// they share. Both write nodes into storage sized for the worst case (2N - 1) through
// an atomic pair allocator: children always get larger indices than their parent, so
// a reverse pass over the nodes visits children before parents (Bvh::refit relies on
// it). Which indices a subtree gets depends on scheduling; the tree itself does not.
#pragma once

#include <gfxcore/bvh.h>

#include "core/huge_pages.h"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gfxcore::detail {

// Below this depth splits follow the SAH; deeper nodes split at the object median of
// their widest centroid axis, so a tree is at most kMaxSahDepth + 32 levels deep
// (median splits halve the count; N < 2^32). Traversal stacks are sized from this.
inline constexpr int kMaxSahDepth = 48;
inline constexpr int kMaxDepth = kMaxSahDepth + 33;
// Subtrees with more primitives than this are built as parallel tasks.
inline constexpr std::size_t kParallelThreshold = 4096;

struct BuildState {
  const BuildOptions& options;
  StridedView<const Aabb> boxes;        // per primitive (the caller's)
  BvhNode* nodes;                       // room for 2N - 1
  std::atomic<std::uint32_t> next_node{1};
  // build_binned checks the boxes as it copies them: the lowest index of an empty or
  // non-finite one (nothing is built then), else N, and that box as it was given.
  // build_sweep expects checked boxes.
  std::size_t first_bad;
  Aabb first_bad_box;
  // build_binned: if set, the storage of `boxes` (stride 32, on a 32-byte boundary),
  // which it may overwrite with its references instead of allocating them.
  void* refs_in_place = nullptr;

  BuildState(const BuildOptions& o, StridedView<const Aabb> b, BvhNode* n)
      : options(o), boxes(b), nodes(n), first_bad(b.size()) {}
  std::uint32_t allocate_pair() { return next_node.fetch_add(2, std::memory_order_relaxed); }
};

// Each fills state.nodes[0 .. next_node) and `prims` (the leaf order, size N).
void build_binned(BuildState& state, std::vector<std::uint32_t>& prims);
void build_sweep(BuildState& state, std::vector<std::uint32_t>& prims);

}  // namespace gfxcore::detail
