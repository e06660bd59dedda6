// An 8-wide BVH collapsed from a binary Bvh, for box tests of all children of a node in
// one AVX2 step (Wald, Benthin and Boulos, "Getting Rid of Packets", 2008; Embree's BVH8).
// The binary tree stays the source of truth: the SAH build decides the tree, refit
// updates the binary boxes and then copies them into the wide nodes, so build quality
// and refit semantics are those of Bvh. Internal: never reached from a public header.
#pragma once

#include <gfxcore/bvh.h>

#include "core/huge_pages.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gfxcore::detail {

// Children per wide node: one AVX2 register of floats per box coordinate.
inline constexpr int kWide = 8;

// A binary subtree of at most this many primitives (whose leaves hold one contiguous
// range of prim_indices(), as both builders make them) becomes one leaf of the wide tree;
// binary leaves stay leaves whatever their size (max_leaf_size may exceed this). The AVX2 leaf test takes 8 triangles in one step, about the cost of one
// node's 8 box tests, so opening such a subtree into nodes would only add box tests and
// node fetches (Embree's BVH8 ends in blocks of 4 or 8 triangles for the same reason).
inline constexpr std::uint32_t kWideLeafSize = kWide;

// The collapse emits the wide nodes of each subtree of at most this many primitives as
// one parallel task (S1: some 300 tasks of about 300 wide nodes each); what lies above
// them is a few hundred nodes, planned serially.
inline constexpr std::uint32_t kCollapseTask = 4096;

// One node, structure of arrays, 256 bytes on a cache-line boundary (the boxes take
// three lines, child indices and counts the fourth): child slot i's box is
// (lo[0][i], lo[1][i], lo[2][i]) to (hi[0][i], hi[1][i], hi[2][i]). A slot with
// count[i] > 0 is a leaf holding the primitives at positions [child[i], child[i] +
// count[i]) of the binary tree's prim_indices(); with count[i] == 0 it is the wide node
// child[i]. Unused slots have an empty box (lo = +inf > hi = -inf, which no ray with a
// finite origin enters) and child = count = 0: the root, never anyone's child, so the
// traversal can also recognise them. Children have larger indices than their parent;
// the root is node 0.
struct alignas(64) WideNode {
  float lo[3][kWide];
  float hi[3][kWide];
  std::uint32_t child[kWide];
  std::uint32_t count[kWide];
  bool empty_slot(int i) const { return child[i] == 0 && count[i] == 0; }
};
static_assert(sizeof(WideNode) == 256, "a wide node is four cache lines");

class WideBvh {
 public:
  // Collapses `bvh` top-down: starting from a node's two children, the interior child
  // with the largest surface area is replaced by its two children until kWide slots are
  // filled or only leaves remain (Embree's BVH8 collapse); subtrees of at most
  // max_leaf (1..kWideLeafSize) primitives are leaves. O(N).
  // `scratch` (optional): memory the collapse may use for its per-node spans, 12 bytes per
  // binary node (the builders make at most 2N - 1 nodes, so the N primitive boxes the
  // tree was built from, 24 bytes each, always suffice): the caller's dead build input,
  // so that no fresh pages are touched for them; without it the collapse allocates its own.
  void collapse(const Bvh& bvh, std::uint32_t max_leaf = kWideLeafSize, void* scratch = nullptr,
                std::size_t scratch_bytes = 0);
  // Copies the binary tree's boxes into the wide nodes after Bvh::refit (same tree). O(N).
  void refit(const Bvh& bvh);

  const WideNode* nodes() const { return m_nodes.data(); }
  std::size_t node_count() const { return m_nodes.size(); }

 private:
  // A binary subtree's primitives: positions [first, first + count) when contiguous.
  // wide_leaf: the subtree becomes one wide leaf (a binary leaf of any size, or a
  // contiguous subtree of at most kWideLeafSize primitives).
  struct Span {
    std::uint32_t first, count;
    bool contiguous, wide_leaf;
  };
  // Wide nodes and, kWide per node, the binary node behind each slot (0 if unused).
  struct Nodes {
    std::vector<WideNode, HugePageAllocator<WideNode>> nodes;
    std::vector<std::uint32_t, HugePageAllocator<std::uint32_t>> source;
  };
  // A step of the parallel collapse: a top wide node (its slots, and the item of each
  // interior slot) or a task (the subtree of binary node `binary`, emitted on its own).
  struct Item {
    std::uint32_t binary;
    bool task;
    std::uint32_t slots[kWide];
    int size;
    std::uint32_t child_item[kWide] = {};
  };
  void make_spans(const BvhNode* binary, std::uint32_t index, std::uint32_t max_leaf, int depth);
  bool is_wide_leaf(std::uint32_t binary_index) const;
  int open(const BvhNodeVector& binary, std::uint32_t index, std::uint32_t (&slots)[kWide]) const;
  void write_node(const BvhNodeVector& binary, const std::uint32_t (&slots)[kWide], int size, Nodes& out,
                  std::size_t w) const;
  std::uint32_t emit(const BvhNodeVector& binary, std::uint32_t index, Nodes& out) const;
  void plan(const BvhNodeVector& binary, std::uint32_t index, std::vector<Item>& items) const;
  void emit_all(const BvhNodeVector& binary);

  std::vector<WideNode, HugePageAllocator<WideNode>> m_nodes;
  std::vector<std::uint32_t, HugePageAllocator<std::uint32_t>> m_source;  // kWide per node: the binary node behind each slot
  Span* m_spans = nullptr;  // per binary node, during collapse
};

}  // namespace gfxcore::detail
