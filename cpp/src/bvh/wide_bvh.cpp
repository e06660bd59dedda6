// WideBvh: collapse of a binary Bvh into 8-wide nodes, and refit from it.
#include "bvh/wide_bvh.h"

#include "bvh/aabb_ops.h"

#include <algorithm>
#include <limits>

namespace gfxcore::detail {

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
}

void WideBvh::set_slot(std::size_t node, int slot, const Aabb& b) {
  WideNode& n = m_nodes[node];
  n.lo[0][slot] = b.lo.x, n.lo[1][slot] = b.lo.y, n.lo[2][slot] = b.lo.z;
  n.hi[0][slot] = b.hi.x, n.hi[1][slot] = b.hi.y, n.hi[2][slot] = b.hi.z;
}

bool WideBvh::is_wide_leaf(std::uint32_t b) const { return m_spans[b].wide_leaf; }

// Emits the wide node standing for binary node `index` (its children, opened up to
// kWide slots) and, depth first, the wide nodes of its interior slots.
std::uint32_t WideBvh::emit(const std::vector<BvhNode>& binary, std::uint32_t index) {
  std::uint32_t slots[kWide];
  int size = 0;
  const BvhNode& root = binary[index];
  if (is_wide_leaf(index)) {
    slots[size++] = index;
  } else {
    slots[size++] = root.first;
    slots[size++] = root.first + 1;
  }
  while (size < kWide) {
    int widest = -1;
    double widest_area = -1;
    for (int i = 0; i < size; ++i) {
      const BvhNode& n = binary[slots[i]];
      const double a = half_area(n.bounds);
      if (!is_wide_leaf(slots[i]) && a > widest_area) widest = i, widest_area = a;
    }
    if (widest < 0) break;
    const std::uint32_t first = binary[slots[widest]].first;
    slots[widest] = first;
    slots[size++] = first + 1;
  }

  const std::uint32_t w = static_cast<std::uint32_t>(m_nodes.size());
  m_nodes.emplace_back();
  m_source.resize(m_nodes.size() * kWide, 0);
  Aabb empty;
  empty.lo = {kInf, kInf, kInf};
  empty.hi = {-kInf, -kInf, -kInf};
  for (int i = 0; i < kWide; ++i) {
    set_slot(w, i, i < size ? binary[slots[i]].bounds : empty);
    m_nodes[w].child[i] = 0;
    m_nodes[w].count[i] = 0;
  }
  for (int i = 0; i < size; ++i) {
    const Span span = m_spans[slots[i]];
    const bool leaf = is_wide_leaf(slots[i]);
    m_source[std::size_t(w) * kWide + i] = slots[i];
    const std::uint32_t child = leaf ? span.first : emit(binary, slots[i]);
    m_nodes[w].child[i] = child;  // after emit: m_nodes may have moved
    m_nodes[w].count[i] = leaf ? span.count : 0;
  }
  return w;
}

void WideBvh::collapse(const Bvh& bvh, std::uint32_t max_leaf) {
  m_nodes.clear();
  m_source.clear();
  if (bvh.empty()) return;
  const std::vector<BvhNode>& binary = bvh.nodes();
  // Children have larger indices than their parent: one reverse pass is bottom-up.
  m_spans.resize(binary.size());
  for (std::size_t i = binary.size(); i-- > 0;) {
    const BvhNode& n = binary[i];
    if (n.is_leaf()) {
      m_spans[i] = {n.first, n.count, true, true};
      continue;
    }
    const Span l = m_spans[n.first], r = m_spans[n.first + 1];
    const bool adjacent = l.first + l.count == r.first || r.first + r.count == l.first;
    const bool contiguous = l.contiguous && r.contiguous && adjacent;
    const std::uint32_t count = l.count + r.count;
    m_spans[i] = {std::min(l.first, r.first), count, contiguous, contiguous && count <= max_leaf};
  }
  emit(binary, 0);
  m_spans = {};
  m_nodes.shrink_to_fit();
  m_source.shrink_to_fit();
}

void WideBvh::refit(const Bvh& bvh) {
  const std::vector<BvhNode>& binary = bvh.nodes();
  for (std::size_t w = 0; w < m_nodes.size(); ++w)
    for (int i = 0; i < kWide && !m_nodes[w].empty_slot(i); ++i) set_slot(w, i, binary[m_source[w * kWide + i]].bounds);
}

}  // namespace gfxcore::detail
