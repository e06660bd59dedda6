// WideBvh: collapse of a binary Bvh into 8-wide nodes, and refit from it.
#include "bvh/wide_bvh.h"

#include "bvh/aabb_ops.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <utility>

namespace gfxcore::detail {

namespace {

void set_slot(WideNode& n, int slot, const Aabb& b) {
  n.lo[0][slot] = b.lo.x, n.lo[1][slot] = b.lo.y, n.lo[2][slot] = b.lo.z;
  n.hi[0][slot] = b.hi.x, n.hi[1][slot] = b.hi.y, n.hi[2][slot] = b.hi.z;
}

}  // namespace

bool WideBvh::is_wide_leaf(std::uint32_t b) const { return m_spans[b].wide_leaf; }

// The slots of the wide node standing for binary node `index`: its two children,
// opened (the interior one of largest area first) up to kWide slots. Returns how many.
int WideBvh::open(const BvhNodeVector& binary, std::uint32_t index, std::uint32_t (&slots)[kWide]) const {
  if (is_wide_leaf(index)) {
    slots[0] = index;
    return 1;
  }
  // Per slot the area it is opened by, -1 for a wide leaf (never opened), computed once
  // when it becomes a slot. Its children are fetched then too, before the loop decides
  // whether to open it: the openings do not wait on one cache miss after another (the
  // parallel build spreads a subtree's binary nodes over the array).
  double area[kWide];
  int size = 0;
  auto add = [&](std::uint32_t b, int at) {
    const BvhNode& n = binary[b];
    slots[at] = b;
    area[at] = is_wide_leaf(b) ? -1.0 : half_area(n.bounds);
    if (!n.is_leaf()) __builtin_prefetch(&binary[n.first]), __builtin_prefetch(&m_spans[n.first]);
  };
  const std::uint32_t first = binary[index].first;
  add(first, size++);
  add(first + 1, size++);
  while (size < kWide) {
    int widest = -1;
    double widest_area = -1;
    for (int i = 0; i < size; ++i)
      if (area[i] > widest_area) widest = i, widest_area = area[i];
    if (widest < 0) break;
    const std::uint32_t child = binary[slots[widest]].first;
    add(child, widest);
    add(child + 1, size++);
  }
  return size;
}

// Writes wide node `w` of `out` for these slots; a wide leaf slot gets its span, an
// interior slot child[i] = 0 (set by the caller). Unused slots are empty.
void WideBvh::write_node(const BvhNodeVector& binary, const std::uint32_t (&slots)[kWide], int size, Nodes& out,
                         std::size_t w) const {
  WideNode& n = out.nodes[w];
  for (int i = 0; i < kWide; ++i) {
    set_slot(n, i, i < size ? binary[slots[i]].bounds : Aabb{});  // Aabb{} is empty
    const bool leaf = i < size && is_wide_leaf(slots[i]);
    n.child[i] = leaf ? m_spans[slots[i]].first : 0;
    n.count[i] = leaf ? m_spans[slots[i]].count : 0;
    out.source[w * kWide + i] = i < size ? slots[i] : 0;
  }
}

// Emits into `out` the wide node standing for binary node `index` and, depth first,
// the wide nodes of its interior slots; returns the node's index in `out`.
std::uint32_t WideBvh::emit(const BvhNodeVector& binary, std::uint32_t index, Nodes& out) const {
  std::uint32_t slots[kWide];
  const int size = open(binary, index, slots);
  const std::uint32_t w = static_cast<std::uint32_t>(out.nodes.size());
  out.nodes.emplace_back();  // default-initialised (HugePageAllocator), written in full below
  out.source.resize(out.nodes.size() * kWide);
  write_node(binary, slots, size, out, w);
  for (int i = 0; i < size; ++i)
    if (!is_wide_leaf(slots[i])) {
      const std::uint32_t child = emit(binary, slots[i], out);
      out.nodes[w].child[i] = child;  // after emit: out.nodes may have moved
    }
  return w;
}

// The wide nodes above every subtree of at most kCollapseTask primitives, depth first:
// each is one item, and so is each such subtree (a task). Records in `top` the item of
// every interior slot of the top nodes.
void WideBvh::plan(const BvhNodeVector& binary, std::uint32_t index, std::vector<Item>& items) const {
  if (m_spans[index].count <= kCollapseTask) {
    items.push_back({index, true, {}, 0});
    return;
  }
  Item item{index, false, {}, 0};
  item.size = open(binary, index, item.slots);
  const std::size_t at = items.size();
  items.push_back(item);
  for (int i = 0; i < item.size; ++i)
    if (!is_wide_leaf(item.slots[i])) {
      items[at].child_item[i] = std::uint32_t(items.size());
      plan(binary, item.slots[i], items);
    }
}

void WideBvh::collapse(const Bvh& bvh, std::uint32_t max_leaf, void* scratch, std::size_t scratch_bytes) {
  m_nodes.clear();
  m_source.clear();
  if (bvh.empty()) return;
  const BvhNodeVector& binary = bvh.nodes();
  std::unique_ptr<UninitArray<Span>> own;
  const bool fits = scratch_bytes >= binary.size() * sizeof(Span) &&
                    reinterpret_cast<std::uintptr_t>(scratch) % alignof(Span) == 0;
  if (fits) {
    m_spans = static_cast<Span*>(scratch);  // each span made there with placement new
  } else {
    own = std::make_unique<UninitArray<Span>>(binary.size());
    m_spans = own->data();
  }
  if (binary[0].is_leaf()) ::new (&m_spans[0]) Span{binary[0].first, binary[0].count, true, true};
  else make_spans(binary.data(), 0, max_leaf, 0);
  emit_all(binary);
  m_spans = nullptr;
}

// The spans of binary node `index` (interior) and of every node below it, bottom-up by
// recursion (children first; leaf children without a call, they are half the nodes);
// the top kSpanTaskDepth levels as parallel tasks.
void WideBvh::make_spans(const BvhNode* binary, std::uint32_t index, std::uint32_t max_leaf, int depth) {
  constexpr int kSpanTaskDepth = 6;  // 64 subtrees for the threads to share
  const std::uint32_t first = binary[index].first;
  auto child = [&](std::uint32_t c) {
    const BvhNode& n = binary[c];
    if (n.is_leaf()) ::new (&m_spans[c]) Span{n.first, n.count, true, true};
    else make_spans(binary, c, max_leaf, depth + 1);
  };
  if (depth < kSpanTaskDepth) {
    tbb::parallel_invoke([&] { child(first); }, [&] { child(first + 1); });
  } else {
    child(first);
    child(first + 1);
  }
  const Span l = m_spans[first], r = m_spans[first + 1];
  const bool adjacent = l.first + l.count == r.first || r.first + r.count == l.first;
  const bool contiguous = l.contiguous && r.contiguous && adjacent;
  const std::uint32_t count = l.count + r.count;
  ::new (&m_spans[index]) Span{std::min(l.first, r.first), count, contiguous, contiguous && count <= max_leaf};
}

// The top items one after another, then the tasks in parallel, each into its own
// buffer; then every item's place in depth-first order (the order one serial emit()
// from the root gives, node for node) and one parallel copy into storage of the exact
// size, shifting the tasks' interior child indices by their offset.
void WideBvh::emit_all(const BvhNodeVector& binary) {
  std::vector<Item> items;
  plan(binary, 0, items);
  std::vector<Nodes> tasks(items.size());
  tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t k) {
    if (!items[k].task) return;
    // About one wide node per 28 primitives on S1; a guess, the vectors grow past it.
    const std::size_t guess = m_spans[items[k].binary].count / 16 + 1;
    tasks[k].nodes.reserve(guess), tasks[k].source.reserve(guess * kWide);
    emit(binary, items[k].binary, tasks[k]);
  }, tbb::simple_partitioner{});
  std::vector<std::uint32_t> offset(items.size() + 1, 0);
  for (std::size_t k = 0; k < items.size(); ++k)
    offset[k + 1] = offset[k] + std::uint32_t(items[k].task ? tasks[k].nodes.size() : 1);
  m_nodes.resize(offset.back());  // default-initialised, written in full below
  m_source.resize(m_nodes.size() * kWide);
  Nodes all{std::move(m_nodes), std::move(m_source)};
  tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t k) {
    const Item& item = items[k];
    if (!item.task) {
      write_node(binary, item.slots, item.size, all, offset[k]);
      for (int i = 0; i < item.size; ++i)
        if (!is_wide_leaf(item.slots[i])) all.nodes[offset[k]].child[i] = offset[item.child_item[i]];
      return;
    }
    const Nodes& t = tasks[k];
    for (std::size_t w = 0; w < t.nodes.size(); ++w) {
      WideNode& n = all.nodes[offset[k] + w];
      n = t.nodes[w];
      for (int i = 0; i < kWide; ++i)
        if (n.count[i] == 0 && n.child[i] != 0) n.child[i] += offset[k];  // interior (0: an empty slot)
    }
    std::copy(t.source.begin(), t.source.end(), all.source.begin() + std::ptrdiff_t(offset[k]) * kWide);
  });
  m_nodes = std::move(all.nodes);
  m_source = std::move(all.source);
}

void WideBvh::refit(const Bvh& bvh) {
  const BvhNodeVector& binary = bvh.nodes();
  for (std::size_t w = 0; w < m_nodes.size(); ++w)
    for (int i = 0; i < kWide && !m_nodes[w].empty_slot(i); ++i) set_slot(m_nodes[w], i, binary[m_source[w * kWide + i]].bounds);
}

}  // namespace gfxcore::detail
