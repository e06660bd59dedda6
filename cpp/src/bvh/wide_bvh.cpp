// WideBvh: collapse of a binary Bvh into 8-wide nodes, and refit from it.
#include "bvh/wide_bvh.h"

#include "bvh/aabb_ops.h"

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

// Emits the wide node standing for binary node `index` (its children, opened up to
// kWide slots) and, depth first, the wide nodes of its interior slots.
std::uint32_t WideBvh::emit(const std::vector<BvhNode>& binary, std::uint32_t index) {
  std::uint32_t slots[kWide];
  int size = 0;
  const BvhNode& root = binary[index];
  if (root.is_leaf()) {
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
      if (!n.is_leaf() && a > widest_area) widest = i, widest_area = a;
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
    const BvhNode& n = binary[slots[i]];
    m_source[std::size_t(w) * kWide + i] = slots[i];
    const std::uint32_t child = n.is_leaf() ? n.first : emit(binary, slots[i]);
    m_nodes[w].child[i] = child;  // after emit: m_nodes may have moved
    m_nodes[w].count[i] = n.count;
  }
  return w;
}

void WideBvh::collapse(const Bvh& bvh) {
  m_nodes.clear();
  m_source.clear();
  if (bvh.empty()) return;
  emit(bvh.nodes(), 0);
  m_nodes.shrink_to_fit();
  m_source.shrink_to_fit();
}

void WideBvh::refit(const Bvh& bvh) {
  const std::vector<BvhNode>& binary = bvh.nodes();
  for (std::size_t w = 0; w < m_nodes.size(); ++w)
    for (int i = 0; i < kWide && !m_nodes[w].empty_slot(i); ++i) set_slot(w, i, binary[m_source[w * kWide + i]].bounds);
}

}  // namespace gfxcore::detail
