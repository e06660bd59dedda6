// Binned SAH builder (Wald, "On fast Construction of SAH-based Bounding Volume
// Hierarchies", IRT 2007): per node, the centroids are binned into `bins` equal
// buckets along each axis of the centroid bounds, and the bins - 1 planes between
// buckets are scored with the SAH from prefix and suffix sweeps over the bins.
#include "bvh/aabb_ops.h"
#include "bvh/build.h"

#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <limits>
#include <vector>

namespace gfxcore::detail {
namespace {

struct Split {
  int axis = -1;
  int plane = 0;                                            // left: bin < plane
  double cost = std::numeric_limits<double>::infinity();   // scaled by the node's area
  float lo = 0, scale = 0;                                  // bin mapping of the axis
};

class BinnedBuilder {
 public:
  BinnedBuilder(BuildState& s, std::vector<std::uint32_t>& prims) : m_s(s), m_prims(prims) {}

  void run() {
    const std::uint32_t n = static_cast<std::uint32_t>(m_s.boxes.size());
    m_prims.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) m_prims[i] = i;
    recurse(0, 0, n, 1);
  }

 private:
  int bin_of(float c, float lo, float scale, int bins) const {
    const int b = static_cast<int>((c - lo) * scale);
    return std::min(std::max(b, 0), bins - 1);
  }

  // The best SAH plane over all axes; the cost is C_trav A + C_isect (A_L N_L + A_R N_R),
  // the seed formula multiplied by the node's area A (no division by a zero area).
  Split find_split(std::uint32_t begin, std::uint32_t end, const Aabb& node_box, const Aabb& cbox) const {
    const BuildOptions& o = m_s.options;
    const int bins = o.bins;
    Split best;
    struct Bin {
      Aabb box;
      std::uint32_t count = 0;
    };
    std::vector<Bin> bin(static_cast<std::size_t>(bins));
    std::vector<double> right_area(static_cast<std::size_t>(bins));
    std::vector<std::uint32_t> right_count(static_cast<std::size_t>(bins));
    const double area = half_area(node_box);
    for (int axis = 0; axis < 3; ++axis) {
      const float lo = get(cbox.lo, axis), extent = get(cbox.hi, axis) - lo;
      if (!(extent > 0)) continue;
      const float scale = float(bins) / extent;
      std::fill(bin.begin(), bin.end(), Bin{});
      for (std::uint32_t i = begin; i < end; ++i) {
        const std::uint32_t p = m_prims[i];
        Bin& b = bin[static_cast<std::size_t>(bin_of(get(m_s.centroids[p], axis), lo, scale, bins))];
        extend(b.box, m_s.boxes[p]);
        ++b.count;
      }
      Aabb acc;
      std::uint32_t cnt = 0;
      for (int k = bins - 1; k > 0; --k) {  // right side of plane k: bins k .. bins-1
        extend(acc, bin[k].box);
        cnt += bin[k].count;
        right_area[k] = half_area(acc);
        right_count[k] = cnt;
      }
      acc = Aabb{};
      cnt = 0;
      for (int k = 1; k < bins; ++k) {  // left side of plane k: bins 0 .. k-1
        extend(acc, bin[k - 1].box);
        cnt += bin[k - 1].count;
        if (cnt == 0 || right_count[k] == 0) continue;
        const double cost = o.traversal_cost * area +
                            o.intersection_cost * (half_area(acc) * cnt + right_area[k] * right_count[k]);
        if (cost < best.cost) best = {axis, k, cost, lo, scale};
      }
    }
    return best;
  }

  void make_leaf(std::uint32_t node, std::uint32_t begin, std::uint32_t end, const Aabb& box) {
    m_s.nodes[node] = BvhNode{box, begin, end - begin};
  }

  // Object median of the widest centroid axis (ties broken by primitive index).
  std::uint32_t median_split(std::uint32_t begin, std::uint32_t end, const Aabb& cbox) {
    int axis = 0;
    float w = -1;
    for (int a = 0; a < 3; ++a)
      if (get(cbox.hi, a) - get(cbox.lo, a) > w) w = get(cbox.hi, a) - get(cbox.lo, a), axis = a;
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(m_prims.begin() + begin, m_prims.begin() + mid, m_prims.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) {
                       const float ca = get(m_s.centroids[a], axis), cb = get(m_s.centroids[b], axis);
                       return ca < cb || (ca == cb && a < b);
                     });
    return mid;
  }

  void recurse(std::uint32_t node, std::uint32_t begin, std::uint32_t end, int depth) {
    Aabb box, cbox;
    for (std::uint32_t i = begin; i < end; ++i) {
      extend(box, m_s.boxes[m_prims[i]]);
      extend(cbox, m_s.centroids[m_prims[i]]);
    }
    const std::uint32_t n = end - begin;
    const BuildOptions& o = m_s.options;
    if (n == 1) return make_leaf(node, begin, end, box);
    std::uint32_t mid = begin;
    if (depth < kMaxSahDepth) {
      const Split split = find_split(begin, end, box, cbox);
      const double leaf_cost = o.intersection_cost * double(n) * half_area(box);
      const bool fits = n <= static_cast<std::uint32_t>(o.max_leaf_size);
      if (split.axis < 0 || (fits && !(split.cost < leaf_cost))) {
        if (fits) return make_leaf(node, begin, end, box);
        mid = begin + n / 2;  // every centroid equal: any halving is as good
      } else {
        const auto first_right = std::partition(
            m_prims.begin() + begin, m_prims.begin() + end, [&](std::uint32_t p) {
              return bin_of(get(m_s.centroids[p], split.axis), split.lo, split.scale, o.bins) < split.plane;
            });
        mid = static_cast<std::uint32_t>(first_right - m_prims.begin());
      }
    } else {
      mid = median_split(begin, end, cbox);
    }
    const std::uint32_t child = m_s.allocate_pair();
    m_s.nodes[node] = BvhNode{box, child, 0};
    if (n > kParallelThreshold) {
      tbb::parallel_invoke([&] { recurse(child, begin, mid, depth + 1); },
                           [&] { recurse(child + 1, mid, end, depth + 1); });
    } else {
      recurse(child, begin, mid, depth + 1);
      recurse(child + 1, mid, end, depth + 1);
    }
  }

  BuildState& m_s;
  std::vector<std::uint32_t>& m_prims;
};

}  // namespace

void build_binned(BuildState& state, std::vector<std::uint32_t>& prims) { BinnedBuilder(state, prims).run(); }

}  // namespace gfxcore::detail
