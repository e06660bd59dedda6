// Bvh: validation, dispatch to the builders, refit, statistics and the SAH formulas.
#include <gfxcore/bvh.h>

#include "bvh/aabb_ops.h"
#include "bvh/build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace gfxcore {

using detail::half_area;

double surface_area(const Aabb& box) { return 2.0 * half_area(box); }

double sah_split_cost(const Aabb& parent, const Aabb& left, std::size_t n_left, const Aabb& right,
                      std::size_t n_right, const BuildOptions& o) {
  const double a = half_area(parent);
  if (!(a > 0)) throw std::invalid_argument("sah_split_cost: the parent box has zero area");
  return o.traversal_cost + (half_area(left) / a) * double(n_left) * o.intersection_cost +
         (half_area(right) / a) * double(n_right) * o.intersection_cost;
}

double sah_leaf_cost(std::size_t n, const BuildOptions& o) { return double(n) * o.intersection_cost; }

namespace {

void check_options(const BuildOptions& o) {
  if (o.method != BuildMethod::binned && o.method != BuildMethod::sweep)
    throw std::invalid_argument("BuildOptions: unknown method " + std::to_string(int(o.method)));
  if (o.bins < 2 || o.bins > 256)
    throw std::invalid_argument("BuildOptions: bins must be in [2, 256], got " + std::to_string(o.bins));
  if (!(o.traversal_cost > 0) || !(o.intersection_cost > 0) || !std::isfinite(o.traversal_cost) ||
      !std::isfinite(o.intersection_cost))
    throw std::invalid_argument("BuildOptions: traversal_cost and intersection_cost must be finite and > 0, got " +
                                std::to_string(o.traversal_cost) + " and " + std::to_string(o.intersection_cost));
  if (o.max_leaf_size < 1 || o.max_leaf_size > 64)
    throw std::invalid_argument("BuildOptions: max_leaf_size must be in [1, 64], got " +
                                std::to_string(o.max_leaf_size));
}

std::string box_text(const Aabb& b) {
  return "[(" + std::to_string(b.lo.x) + ", " + std::to_string(b.lo.y) + ", " + std::to_string(b.lo.z) + "), (" +
         std::to_string(b.hi.x) + ", " + std::to_string(b.hi.y) + ", " + std::to_string(b.hi.z) + ")]";
}

[[noreturn]] void throw_bad_box(const Aabb& box, std::size_t bad, const char* fn) {
  throw std::invalid_argument(std::string(fn) + ": primitive " + std::to_string(bad) +
                              " has an empty or non-finite box " + box_text(box));
}

// In parallel; the first bad box (lowest index) is the one reported.
void check_boxes(StridedView<const Aabb> boxes, const char* fn) {
  const std::size_t bad = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, boxes.size(), 8192), boxes.size(),
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t first) {
        for (std::size_t i = r.begin(); i < r.end() && i < first; ++i)
          if (!detail::is_finite(boxes[i]) || detail::is_empty(boxes[i])) return i;
        return first;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
  if (bad < boxes.size()) throw_bad_box(boxes[bad], bad, fn);
}

}  // namespace

Bvh Bvh::build(StridedView<const Aabb> prim_bounds, const BuildOptions& options) {
  return build_impl(prim_bounds, nullptr, options);
}

Bvh Bvh::build_in_place(StridedView<Aabb> prim_bounds, const BuildOptions& options) {
  if (prim_bounds.stride_bytes() != kInPlaceStride || reinterpret_cast<std::uintptr_t>(prim_bounds.data()) % 32 != 0)
    throw std::invalid_argument("Bvh::build_in_place: the boxes need a stride of " + std::to_string(kInPlaceStride) +
                                " bytes on a 32-byte boundary, got a stride of " +
                                std::to_string(prim_bounds.stride_bytes()));
  return build_impl(prim_bounds, prim_bounds.data(), options);
}

Bvh Bvh::build_impl(StridedView<const Aabb> prim_bounds, void* in_place, const BuildOptions& options) {
  const char* fn = in_place != nullptr ? "Bvh::build_in_place" : "Bvh::build";
  check_options(options);
  const std::size_t n = prim_bounds.size();
  if (n == 0) throw std::invalid_argument(std::string(fn) + ": no primitives");
  if (n > 0x7fffffffu) throw std::invalid_argument(std::string(fn) + ": too many primitives (" + std::to_string(n) + ")");
  if (options.method == BuildMethod::sweep) check_boxes(prim_bounds, fn);  // binned: as it copies them

  Bvh bvh;
  bvh.m_options = options;
  // The worst case, 2N - 1 nodes, reserved but not initialised (BvhNodeAllocator): only
  // the nodes built are ever written (pages never touched are never paid for); the array
  // is then shrunk to them in place.
  bvh.m_nodes.reserve(2 * n - 1);
  detail::advise_huge_pages(bvh.m_nodes.data(), (2 * n - 1) * sizeof(BvhNode));
  bvh.m_nodes.resize(2 * n - 1);
  detail::BuildState state(options, prim_bounds, bvh.m_nodes.data());
  if (options.method == BuildMethod::sweep) {
    detail::build_sweep(state, bvh.m_prims);
  } else {
    state.refs_in_place = in_place;
    detail::build_binned(state, bvh.m_prims);
  }
  if (state.first_bad < n) throw_bad_box(state.first_bad_box, state.first_bad, fn);
  bvh.m_nodes.resize(state.next_node.load());
  return bvh;
}

void Bvh::refit(StridedView<const Aabb> prim_bounds) {
  if (prim_bounds.size() != m_prims.size())
    throw std::invalid_argument("Bvh::refit: the tree has " + std::to_string(m_prims.size()) +
                                " primitives, got " + std::to_string(prim_bounds.size()) + " boxes");
  check_boxes(prim_bounds, "Bvh::refit");
  // Children have larger indices than their parent: one reverse pass is bottom-up.
  for (std::size_t i = m_nodes.size(); i-- > 0;) {
    BvhNode& node = m_nodes[i];
    Aabb box;
    if (node.is_leaf()) {
      for (std::uint32_t k = 0; k < node.count; ++k) detail::extend(box, prim_bounds[m_prims[node.first + k]]);
    } else {
      box = detail::merge(m_nodes[node.first].bounds, m_nodes[node.first + 1].bounds);
    }
    node.bounds = box;
  }
}

BvhStats Bvh::stats() const {
  BvhStats s;
  s.primitive_count = m_prims.size();
  s.node_count = m_nodes.size();
  if (m_nodes.empty()) return s;
  const double root = half_area(m_nodes[0].bounds);
  struct Item {
    std::uint32_t node;
    std::size_t depth;
  };
  std::vector<Item> stack{{0, 1}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const BvhNode& node = m_nodes[it.node];
    const double rel = root > 0 ? half_area(node.bounds) / root : 1.0;
    s.depth = std::max(s.depth, it.depth);
    if (node.is_leaf()) {
      ++s.leaf_count;
      s.max_leaf_size = std::max<std::size_t>(s.max_leaf_size, node.count);
      s.sah_cost += rel * node.count * m_options.intersection_cost;
    } else {
      s.sah_cost += rel * m_options.traversal_cost;
      stack.push_back({node.first, it.depth + 1});
      stack.push_back({node.first + 1, it.depth + 1});
    }
  }
  return s;
}

}  // namespace gfxcore
