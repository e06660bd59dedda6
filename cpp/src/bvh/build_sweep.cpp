// Full-sweep SAH builder, the quality reference: every node scores all N - 1 splits
// between consecutive centroids on each axis (MacDonald and Booth 1990). The three
// axes are sorted once (centroid, then primitive index) and each split stably
// partitions the two other orders, so the whole build costs O(N log N) after the sort.
#include "bvh/aabb_ops.h"
#include "bvh/build.h"

#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <limits>
#include <vector>

namespace gfxcore::detail {
namespace {

class SweepBuilder {
 public:
  SweepBuilder(BuildState& s, std::vector<std::uint32_t>& prims) : m_s(s), m_prims(prims) {}

  void run() {
    const std::uint32_t n = static_cast<std::uint32_t>(m_s.boxes.size());
    m_centroids.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) m_centroids[i] = center(m_s.boxes[i]);
    for (int axis = 0; axis < 3; ++axis) {
      auto& order = m_order[axis];
      order.resize(n);
      for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
      tbb::parallel_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        const float ca = get(m_centroids[a], axis), cb = get(m_centroids[b], axis);
        return ca < cb || (ca == cb && a < b);
      });
    }
    m_left.assign(n, 0);
    m_tmp.resize(n);
    Aabb box;
    for (std::uint32_t i = 0; i < n; ++i) extend(box, m_s.boxes[i]);
    recurse(0, 0, n, box, 1);
    m_prims = std::move(m_order[0]);
  }

 private:
  struct Split {
    int axis = -1;
    std::uint32_t count = 0;  // primitives on the left, in that axis' order
    double cost = std::numeric_limits<double>::infinity();
  };

  // Cost scaled by the node's area, as in the binned builder.
  Split find_split(std::uint32_t begin, std::uint32_t end, const Aabb& box) const {
    const BuildOptions& o = m_s.options;
    const std::uint32_t n = end - begin;
    const double area = half_area(box);
    std::vector<double> right(n);
    Split best;
    for (int axis = 0; axis < 3; ++axis) {
      const auto& order = m_order[axis];
      Aabb acc;
      for (std::uint32_t k = n; k-- > 1;) {  // right side holds order[begin + k ..]
        extend(acc, m_s.boxes[order[begin + k]]);
        right[k] = half_area(acc);
      }
      acc = Aabb{};
      for (std::uint32_t k = 1; k < n; ++k) {  // left side holds k primitives
        extend(acc, m_s.boxes[order[begin + k - 1]]);
        const double cost = o.traversal_cost * area +
                            o.intersection_cost * (half_area(acc) * k + right[k] * double(n - k));
        if (cost < best.cost) best = {axis, k, cost};
      }
    }
    return best;
  }

  // Moves order[axis][begin .. end) so that primitives flagged left come first,
  // each side keeping its sorted order.
  void stable_partition(int axis, std::uint32_t begin, std::uint32_t end) {
    auto& order = m_order[axis];
    std::uint32_t l = begin, r = 0;
    for (std::uint32_t i = begin; i < end; ++i) {
      const std::uint32_t p = order[i];
      if (m_left[p]) order[l++] = p;
      else m_tmp[begin + r++] = p;
    }
    std::copy(m_tmp.begin() + begin, m_tmp.begin() + begin + r, order.begin() + l);
  }

  void recurse(std::uint32_t node, std::uint32_t begin, std::uint32_t end, const Aabb& box, int depth) {
    const BuildOptions& o = m_s.options;
    const std::uint32_t n = end - begin;
    const bool fits = n <= static_cast<std::uint32_t>(o.max_leaf_size);
    if (n == 1) {
      m_s.nodes[node] = BvhNode{box, begin, n};
      return;
    }
    Split split;
    if (depth < kMaxSahDepth) {
      split = find_split(begin, end, box);
      const double leaf_cost = o.intersection_cost * double(n) * half_area(box);
      if (fits && !(split.cost < leaf_cost)) {
        m_s.nodes[node] = BvhNode{box, begin, n};
        return;
      }
    } else {  // object median of the widest centroid axis
      Aabb cbox;
      for (std::uint32_t i = begin; i < end; ++i) extend(cbox, m_centroids[m_order[0][i]]);
      float w = -1;
      for (int a = 0; a < 3; ++a)
        if (get(cbox.hi, a) - get(cbox.lo, a) > w) w = get(cbox.hi, a) - get(cbox.lo, a), split.axis = a;
      split.count = n / 2;
    }
    const std::uint32_t mid = begin + split.count;
    const auto& chosen = m_order[split.axis];
    Aabb lbox, rbox;
    for (std::uint32_t i = begin; i < end; ++i) {
      const std::uint32_t p = chosen[i];
      const bool left = i < mid;
      m_left[p] = left ? 1 : 0;
      extend(left ? lbox : rbox, m_s.boxes[p]);
    }
    for (int axis = 0; axis < 3; ++axis)
      if (axis != split.axis) stable_partition(axis, begin, end);
    const std::uint32_t child = m_s.allocate_pair();
    m_s.nodes[node] = BvhNode{box, child, 0};
    if (n > kParallelThreshold) {
      tbb::parallel_invoke([&] { recurse(child, begin, mid, lbox, depth + 1); },
                           [&] { recurse(child + 1, mid, end, rbox, depth + 1); });
    } else {
      recurse(child, begin, mid, lbox, depth + 1);
      recurse(child + 1, mid, end, rbox, depth + 1);
    }
  }

  BuildState& m_s;
  std::vector<std::uint32_t>& m_prims;
  std::vector<Point3f> m_centroids;  // per primitive
  std::array<std::vector<std::uint32_t>, 3> m_order;
  std::vector<std::uint8_t> m_left;
  std::vector<std::uint32_t> m_tmp;
};

}  // namespace

void build_sweep(BuildState& state, std::vector<std::uint32_t>& prims) { SweepBuilder(state, prims).run(); }

}  // namespace gfxcore::detail
