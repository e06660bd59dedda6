// Binned SAH builder (Wald, "On fast Construction of SAH-based Bounding Volume
// Hierarchies", IRT 2007): per node, the centroids are binned into `bins` equal
// buckets along each axis of the centroid bounds, and the bins - 1 planes between
// buckets are scored with the SAH from prefix and suffix sweeps over the bins. Subtrees
// of at most kExactNode primitives are not binned: each of their nodes takes the best of
// all splits of its set in two (build_exact).
//
// Layout for speed (the structure of Wald's builder and of Embree's): each primitive is
// a 32-byte reference (its box, with its id in the box's fourth lane), and the
// references are partitioned in place, so a node's primitives are one contiguous run
// that every pass streams through; nothing is followed through an index. A node costs
// two passes over its run: one bins every reference on all three axes at once (4-lane
// vector arithmetic), one partitions the run at the chosen plane and accumulates the
// children's boxes and centroid boxes on the way, so no child rescans its run. The top
// levels bin in parallel chunks (merged exactly: min, max and counts do not depend on
// the order), subtrees above kParallelThreshold run as parallel tasks, and nothing is
// allocated per node. The tree is a function of the input alone: the split is chosen
// exactly as a serial triangle-by-triangle binning would choose it.
#include "bvh/aabb_ops.h"
#include "bvh/build.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <vector>

namespace gfxcore::detail {
namespace {

// Four float lanes in the GCC/Clang vector extension: SSE on x86-64 (part of its
// baseline), NEON on ARM, plain code elsewhere. Lanes 0-2 are x, y, z.
using V4 = float __attribute__((vector_size(16)));
using V4i = std::int32_t __attribute__((vector_size(16)));

constexpr float kInf = std::numeric_limits<float>::infinity();
inline V4 splat(float x) { return V4{x, x, x, x}; }
inline V4 vmin(V4 a, V4 b) { return a < b ? a : b; }  // minps: exact, order-independent
inline V4 vmax(V4 a, V4 b) { return a > b ? a : b; }

// A primitive's box; lane 3 of lo holds the primitive id's bits, lane 3 of hi is 0.
struct alignas(32) PrimRef {
  V4 lo, hi;
  std::uint32_t id() const {
    std::uint32_t i;
    std::memcpy(&i, reinterpret_cast<const char*>(&lo) + 12, sizeof i);
    return i;
  }
  // lo with lane 3 cleared, so no id bits ever enter arithmetic (no denormal operands).
  V4 lo3() const { return reinterpret_cast<V4>(reinterpret_cast<V4i>(lo) & V4i{-1, -1, -1, 0}); }
  // The box center as center() computes it, 0.5 (lo + hi) per axis; lane 3 is 0.
  V4 centroid() const { return (lo3() + hi) * splat(0.5f); }
};
static_assert(sizeof(PrimRef) == 32, "a reference is half a cache line");

// The largest bin count BuildOptions accepts (checked in bvh.cpp).
constexpr int kMaxBins = 256;

// A run's box and the box of its centroids.
struct Bounds {
  V4 lo = splat(kInf), hi = splat(-kInf), clo = splat(kInf), chi = splat(-kInf);
  void add(V4 l, V4 h, V4 c) { lo = vmin(lo, l), hi = vmax(hi, h), clo = vmin(clo, c), chi = vmax(chi, c); }
  void add(const PrimRef& r) { add(r.lo3(), r.hi, r.centroid()); }
  void merge(const Bounds& o) { lo = vmin(lo, o.lo), hi = vmax(hi, o.hi), clo = vmin(clo, o.clo), chi = vmax(chi, o.chi); }
  Aabb box() const { return {{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}}; }
};

// Half the surface area of a non-empty box in float, for comparing the planes of one
// node (lane 3 of both corners is 0).
inline float half_area_f(V4 lo, V4 hi) {
  const V4 d = hi - lo;
  const V4 p = d * __builtin_shufflevector(d, d, 1, 2, 0, 3);  // dx dy, dy dz, dz dx, 0
  return p[0] + p[1] + p[2];
}

// Half the surface area in double, as half_area(), of a non-empty box.
inline double half_area(V4 lo, V4 hi) {
  const double dx = double(hi[0]) - lo[0], dy = double(hi[1]) - lo[1], dz = double(hi[2]) - lo[2];
  return dx * dy + dy * dz + dz * dx;
}

// bin = clamp(int((c - lo) * scale), 0, bins - 1) on each axis at once; an axis whose
// centroids all coincide has scale 0 (every centroid in bin 0) and is not split.
struct BinMap {
  V4 lo, scale, top;
  BinMap(const Bounds& b, int bins) : lo(b.clo), scale(splat(0.0f)), top(splat(float(bins - 1))) {
    for (int a = 0; a < 3; ++a) {
      const float extent = b.chi[a] - b.clo[a];
      if (extent > 0) scale[a] = float(bins) / extent;
    }
    lo[3] = 0;
  }
  bool splits(int axis) const { return scale[axis] > 0; }
  // Truncating the clamped float equals clamping the truncated integer (top is whole).
  // Only the node's own centroids are binned: c >= lo exactly (lo is their minimum), so
  // (c - lo) scale >= 0 and only the top needs a clamp.
  V4i bin(V4 c) const { return __builtin_convertvector(vmin((c - lo) * scale, top), V4i); }
};

// Per axis, Cap bins (the first `bins` used) and the set of non-empty ones as a bit mask
// (kept only by small nodes, which clear just the bins they use). A bin's counts of
// the three axes are one vector (lane = axis), for the sweep of all axes at once.
template <int Cap>
struct Bins {
  static constexpr int kWords = Cap / 64;
  V4 lo[3][Cap], hi[3][Cap];
  std::uint32_t count[Cap][4];
  std::uint64_t used[3][kWords];

  V4i counts(int k) const {
    V4i c;
    std::memcpy(&c, count[k], sizeof c);
    return c;
  }
  void clear_bin(int a, int k) { lo[a][k] = splat(kInf), hi[a][k] = splat(-kInf), count[k][a] = 0; }
  void clear(int bins) {
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < bins; ++k) clear_bin(a, k);
    for (int k = 0; k < bins; ++k) count[k][3] = 0;  // the unused lane of counts(k)
  }
  void add(V4i b, V4 l, V4 h) {
    const V4i offset = b << 4;  // bytes from bin 0, for all axes at once (16 = sizeof(V4) = sizeof count[0])
    for (int a = 0; a < 3; ++a) {  // one address, this + offset, and constant displacements
      char* const cell = reinterpret_cast<char*>(this) + std::uint32_t(offset[a]);
      V4& bin_lo = *reinterpret_cast<V4*>(cell + offsetof(Bins, lo) + a * sizeof lo[0]);
      V4& bin_hi = *reinterpret_cast<V4*>(cell + offsetof(Bins, hi) + a * sizeof hi[0]);
      bin_lo = vmin(bin_lo, l), bin_hi = vmax(bin_hi, h);
      ++*reinterpret_cast<std::uint32_t*>(cell + offsetof(Bins, count) + 4 * a);
    }
  }
  // 1 + Others sets taking references in turn, so that runs of neighbours falling into
  // the same bins do not chain every update through the previous one's store.
  template <int Others>
  void add_interleaved(const PrimRef* refs, std::size_t n, const BinMap& map, Bins (&other)[Others], int bins) {
    for (Bins& o : other) o.clear(bins);
    std::size_t i = 0;
    for (; i + Others < n; i += Others + 1) {
      add(map.bin(refs[i].centroid()), refs[i].lo3(), refs[i].hi);
      for (int j = 0; j < Others; ++j)
        other[j].add(map.bin(refs[i + 1 + j].centroid()), refs[i + 1 + j].lo3(), refs[i + 1 + j].hi);
    }
    for (; i < n; ++i) add(map.bin(refs[i].centroid()), refs[i].lo3(), refs[i].hi);
    for (const Bins& o : other) merge(o, bins);
  }
  void merge(const Bins& o, int bins) {
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < bins; ++k)
        lo[a][k] = vmin(lo[a][k], o.lo[a][k]), hi[a][k] = vmax(hi[a][k], o.hi[a][k]), count[k][a] += o.count[k][a];
  }
  // The non-empty bins of `axis`, ascending; returns how many.
  int used_bins(int axis, std::uint8_t* out) const {
    int m = 0;
    for (int w = 0; w < kWords; ++w)
      for (std::uint64_t bits = used[axis][w]; bits != 0; bits &= bits - 1) out[m++] = std::uint8_t(64 * w + __builtin_ctzll(bits));
    return m;
  }
};

// Nodes this small bin without clearing every bin first: only the bins they fall into.
constexpr std::uint32_t kSmallNode = 16;
// Subtrees of at most this many references score every split of their set instead of
// binning (build_exact): 2^(n-1) - 1 splits from 2^n - 1 subset boxes. On S1 nearly half
// of the interior nodes hold 3 or 4 triangles; callgrind counts for the whole build when
// this was introduced: 3.96 G instructions binning them all, 3.73 G with this at 4,
// 3.76 G at 5, 3.79 G at 6 (benchmarks/RESULTS.md, branch build).
constexpr std::uint32_t kExactNode = 4;

struct Split {
  int axis = -1;
  int plane = 0;                                    // left: bin < plane
  float metric = kInf;                              // A_L N_L + A_R N_R
  // C_trav A + C_isect (A_L N_L + A_R N_R): the seed formula multiplied by the node's
  // area A (no division by a zero area).
  double cost = std::numeric_limits<double>::infinity();
};

// Runs at least this long bin into four sets in turn instead of two.
constexpr std::size_t kManySets = 1024;
// Runs at least this long are binned in parallel chunks of at least half of it.
constexpr std::size_t kParallelBinning = std::size_t(1) << 16;

class BinnedBuilder {
 public:
  BinnedBuilder(BuildState& s, std::vector<std::uint32_t>& prims) : m_s(s), m_prims(prims) {}

  void run() {
    const std::size_t n = m_s.boxes.size();
    if (m_s.refs_in_place != nullptr) {
      m_refs = static_cast<PrimRef*>(m_s.refs_in_place);  // each box becomes its reference
    } else {
      m_own_refs.reset(new PrimRef[n]);  // default-initialised: written once below, never zeroed
      m_refs = m_own_refs.get();
      advise_huge_pages(m_refs, n * sizeof(PrimRef));
    }
    const RootScan root = make_refs();
    m_s.first_bad = root.first_bad;
    m_s.first_bad_box = root.bad_box;
    if (root.first_bad < n) return;  // the caller throws
    recurse(0, 0, std::uint32_t(n), root.bounds, 1);
    m_prims.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) m_prims[i] = m_refs[i].id();
    });
  }

 private:
  struct RootScan {
    Bounds bounds;
    std::size_t first_bad;  // lowest index of an empty or non-finite box, or N
    Aabb bad_box;           // that box
  };

  // The references in input order, the root's bounds, and the check of every box
  // (in the same pass: lo <= hi and x - x == 0 on every axis fail for NaN and +-inf).
  RootScan make_refs() {
    const std::size_t n = m_s.boxes.size();
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), RootScan{Bounds{}, n, Aabb{}},
        [&](const tbb::blocked_range<std::size_t>& r, RootScan scan) {
          for (std::size_t i = r.begin(); i < r.end(); ++i) {
            Aabb box;  // a copy (bytes: it may alias the reference written below, in place)
            std::memcpy(&box, &m_s.boxes[i], sizeof box);
            PrimRef ref;
            ref.lo = V4{box.lo.x, box.lo.y, box.lo.z, 0.0f};
            ref.hi = V4{box.hi.x, box.hi.y, box.hi.z, 0.0f};
            const V4i good = (ref.lo <= ref.hi) & (ref.lo - ref.lo == splat(0.0f)) & (ref.hi - ref.hi == splat(0.0f));
            if (__builtin_expect(!(good[0] & good[1] & good[2]), 0) && i < scan.first_bad) scan.first_bad = i, scan.bad_box = box;
            const std::uint32_t id = std::uint32_t(i);
            std::memcpy(reinterpret_cast<char*>(&ref.lo) + 12, &id, sizeof id);
            ::new (&m_refs[i]) PrimRef(ref);  // in place: ends the caller's box there
            scan.bounds.add(ref);
          }
          return scan;
        },
        [](RootScan a, const RootScan& b) {
          a.bounds.merge(b.bounds);
          if (b.first_bad < a.first_bad) a.first_bad = b.first_bad, a.bad_box = b.bad_box;
          return a;
        });
  }

  template <int Cap>
  void bin(std::uint32_t begin, std::uint32_t end, const BinMap& map, Bins<Cap>& bins) const {
    const int nb = m_s.options.bins;
    const PrimRef* refs = m_refs + begin;
    const std::size_t n = end - begin;
    if (Cap == 64 && n <= kSmallNode) {  // clear only the bins used, marking them
      V4i ids[kSmallNode];
      std::memset(bins.used, 0, sizeof bins.used);
      for (std::size_t i = 0; i < n; ++i) {
        ids[i] = map.bin(refs[i].centroid());
        for (int a = 0; a < 3; ++a) bins.clear_bin(a, ids[i][a]), bins.used[a][0] |= std::uint64_t(1) << ids[i][a];
      }
      for (std::size_t i = 0; i < n; ++i) bins.add(ids[i], refs[i].lo3(), refs[i].hi);
      return;
    }
    bins.clear(nb);
    if (n < kParallelBinning) {
      if (n < kManySets) {
        Bins<Cap> other[1];
        bins.add_interleaved(refs, n, map, other, nb);
      } else {
        Bins<Cap> other[3];
        bins.add_interleaved(refs, n, map, other, nb);
      }
    } else {
      const std::size_t chunks = std::min<std::size_t>(n / (kParallelBinning / 2),
                                                       4 * std::size_t(tbb::this_task_arena::max_concurrency()));
      std::vector<Bins<Cap>> part(chunks);
      tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
        part[c].clear(nb);
        const std::size_t first = n * c / chunks, last = n * (c + 1) / chunks;
        Bins<Cap> other[3];
        part[c].add_interleaved(refs + first, last - first, map, other, nb);
      });
      for (const Bins<Cap>& p : part) bins.merge(p, nb);
    }
  }

  // The best plane of one axis by A_L N_L + A_R N_R (in float: it only ranks the planes
  // of one node; find_split_in turns the winner into the seed's cost). Planes are only
  // scored after a non-empty bin: a plane after an empty one splits the run as its
  // predecessor does, at the same cost, and the first of equal costs wins.
  template <int Cap>
  void sweep_axis(const Bins<Cap>& bins, int axis, Split& best) const {
    std::uint8_t e[Cap];
    const int m = bins.used_bins(axis, e);
    float right_area[Cap], right_count[Cap];
    V4 lo = splat(kInf), hi = splat(-kInf);
    std::uint32_t cnt = 0;
    for (int j = m - 1; j > 0; --j) {  // right side: bins e[j] ..
      lo = vmin(lo, bins.lo[axis][e[j]]), hi = vmax(hi, bins.hi[axis][e[j]]);
      cnt += bins.count[e[j]][axis];
      right_area[j] = half_area_f(lo, hi), right_count[j] = float(cnt);
    }
    lo = splat(kInf), hi = splat(-kInf), cnt = 0;
    for (int j = 0; j + 1 < m; ++j) {  // left side: bins .. e[j], the plane e[j] + 1
      lo = vmin(lo, bins.lo[axis][e[j]]), hi = vmax(hi, bins.hi[axis][e[j]]);
      cnt += bins.count[e[j]][axis];
      const float metric = half_area_f(lo, hi) * float(cnt) + right_area[j + 1] * right_count[j + 1];
      if (metric < best.metric) best = {axis, e[j] + 1, metric};
    }
  }

  // The same choice as sweep_axis on each axis, with the three axes in the lanes of one
  // vector and every plane scored, for nodes that clear and fill all bins: a plane after
  // an empty bin repeats its predecessor's metric (not taken: the first of equal ones
  // wins), a plane with an empty side scores inf * 0 = NaN (never taken), and each
  // lane's arithmetic is half_area_f's, so the metrics are bit for bit sweep_axis'.
  template <int Cap>
  void sweep_all_axes(const Bins<Cap>& bins, const BinMap& map, Split& best) const {
    const int nb = m_s.options.bins;
    V4 right_area[Cap], right_count[Cap];
    V4 lo[3], hi[3];
    auto areas = [&]() {  // half_area_f of the boxes (lo[a], hi[a]) in lane a
      V4 p[3];
      for (int a = 0; a < 3; ++a) {
        const V4 d = hi[a] - lo[a];
        p[a] = d * __builtin_shufflevector(d, d, 1, 2, 0, 3);
      }
      const V4 xy = __builtin_shufflevector(p[0], p[1], 0, 4, 1, 5), z = __builtin_shufflevector(p[0], p[1], 2, 6, 2, 6);
      return (__builtin_shufflevector(xy, p[2], 0, 1, 4, 4) + __builtin_shufflevector(xy, p[2], 2, 3, 5, 5)) +
             __builtin_shufflevector(z, p[2], 0, 1, 6, 6);
    };
    for (int a = 0; a < 3; ++a) lo[a] = splat(kInf), hi[a] = splat(-kInf);
    V4i cnt = V4i{0, 0, 0, 0};
    for (int k = nb - 1; k > 0; --k) {  // right side: bins k ..
      for (int a = 0; a < 3; ++a) lo[a] = vmin(lo[a], bins.lo[a][k]), hi[a] = vmax(hi[a], bins.hi[a][k]);
      cnt += bins.counts(k);
      right_area[k] = areas(), right_count[k] = __builtin_convertvector(cnt, V4);
    }
    for (int a = 0; a < 3; ++a) lo[a] = splat(kInf), hi[a] = splat(-kInf);
    cnt = V4i{0, 0, 0, 0};
    V4 best_metric = splat(kInf);
    V4i best_plane = V4i{0, 0, 0, 0};
    for (int k = 1; k < nb; ++k) {  // left side: bins .. k - 1, the plane k
      for (int a = 0; a < 3; ++a) lo[a] = vmin(lo[a], bins.lo[a][k - 1]), hi[a] = vmax(hi[a], bins.hi[a][k - 1]);
      cnt += bins.counts(k - 1);
      const V4 metric = areas() * __builtin_convertvector(cnt, V4) + right_area[k] * right_count[k];
      const V4i better = metric < best_metric;
      best_metric = better ? metric : best_metric;
      best_plane = better ? V4i{k, k, k, k} : best_plane;
    }
    for (int axis = 0; axis < 3; ++axis)
      if (map.splits(axis) && best_metric[axis] < best.metric) best = {axis, best_plane[axis], best_metric[axis]};
  }

  template <int Cap>
  Split find_split_in(Bins<Cap>& bins, std::uint32_t begin, std::uint32_t end, const Bounds& b,
                      const BinMap& map) const {
    bin(begin, end, map, bins);
    Split best;
    if (Cap == 64 && end - begin <= kSmallNode) {
      for (int axis = 0; axis < 3; ++axis)
        if (map.splits(axis)) sweep_axis(bins, axis, best);
    } else {
      sweep_all_axes(bins, map, best);
    }
    const BuildOptions& o = m_s.options;
    best.cost = o.traversal_cost * half_area(b.lo, b.hi) + o.intersection_cost * double(best.metric);
    return best;
  }

  // The best SAH plane over all axes (not inlined: the bins live in this frame only, not
  // in every level of the recursion; more than 64 bins are rare and go to the heap).
  __attribute__((noinline)) Split find_split(std::uint32_t begin, std::uint32_t end, const Bounds& b,
                                             const BinMap& map) const {
    if (m_s.options.bins > 64) {
      const auto bins = std::make_unique<Bins<kMaxBins>>();
      return find_split_in(*bins, begin, end, b, map);
    }
    Bins<64> bins;
    return find_split_in(bins, begin, end, b, map);
  }

  // Moves the references left of the plane to the front (Hoare's scheme: each one is
  // classified once) and accumulates both sides' bounds. Returns the first on the right.
  std::uint32_t partition(std::uint32_t begin, std::uint32_t end, const BinMap& map, const Split& s,
                          Bounds& left, Bounds& right) {
    switch (s.axis) {
      case 0: return partition_on<0>(begin, end, map, s.plane, left, right);
      case 1: return partition_on<1>(begin, end, map, s.plane, left, right);
      default: return partition_on<2>(begin, end, map, s.plane, left, right);
    }
  }
  // The axis as a constant, so that its lane is taken in a register; the bounds are
  // accumulated in locals, which the swaps through m_refs cannot alias. The side test
  // is map.bin(c)[Axis] < plane without the clamps and the conversion: for v = (c - lo)
  // scale on that axis, trunc(clamp(v, 0, bins - 1)) < plane exactly when v < plane
  // (plane is whole, 1 <= plane <= bins - 1; a NaN v goes right in both).
  template <int Axis>
  std::uint32_t partition_on(std::uint32_t begin, std::uint32_t end, const BinMap& map, int plane, Bounds& left_out,
                             Bounds& right_out) {
    PrimRef* l = m_refs + begin;
    PrimRef* r = m_refs + end;
    Bounds left, right;
    const float lo = map.lo[Axis], scale = map.scale[Axis], limit = float(plane);
    auto goes_left = [&](const PrimRef& p) { return (p.centroid()[Axis] - lo) * scale < limit; };
    for (;;) {
      while (l < r && goes_left(*l)) left.add(*l++);
      while (l < r && !goes_left(r[-1])) right.add(*--r);
      if (l == r) break;
      std::swap(*l, *--r);  // *l belonged right, *r left
      left.add(*l++);
      right.add(*r);
    }
    left_out = left, right_out = right;
    return std::uint32_t(l - m_refs);
  }

  Bounds scan(std::uint32_t begin, std::uint32_t end) const {
    Bounds b;
    for (std::uint32_t i = begin; i < end; ++i) b.add(m_refs[i]);
    return b;
  }

  // Object median of the widest centroid axis (ties broken by primitive index).
  std::uint32_t median_split(std::uint32_t begin, std::uint32_t end, const Bounds& b) {
    int axis = 0;
    float w = -1;
    for (int a = 0; a < 3; ++a)
      if (b.chi[a] - b.clo[a] > w) w = b.chi[a] - b.clo[a], axis = a;
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(m_refs + begin, m_refs + mid, m_refs + end,
                     [axis](const PrimRef& p, const PrimRef& q) {
                       const float cp = p.centroid()[axis], cq = q.centroid()[axis];
                       return cp < cq || (cp == cq && p.id() < q.id());
                     });
    return mid;
  }

  void recurse(std::uint32_t node, std::uint32_t begin, std::uint32_t end, const Bounds& b, int depth) {
    const std::uint32_t n = end - begin;
    const BuildOptions& o = m_s.options;
    if (n == 1) return make_leaf(node, begin, end, b);
    if (n <= kExactNode && depth + int(n) <= kMaxSahDepth) return build_exact(node, begin, n, b.lo, b.hi);
    Bounds left, right;
    std::uint32_t mid = 0;
    if (depth < kMaxSahDepth) {
      const BinMap map(b, o.bins);
      const Split split = find_split(begin, end, b, map);
      const double leaf_cost = o.intersection_cost * double(n) * half_area(b.lo, b.hi);
      const bool fits = n <= static_cast<std::uint32_t>(o.max_leaf_size);
      if (split.axis >= 0 && (!fits || split.cost < leaf_cost)) {
        mid = partition(begin, end, map, split, left, right);
      } else {
        if (fits) return make_leaf(node, begin, end, b);
        mid = begin + n / 2;  // every centroid equal: any halving is as good
      }
    } else {
      mid = median_split(begin, end, b);
    }
    if (left.lo[0] > left.hi[0]) left = scan(begin, mid), right = scan(mid, end);  // not partitioned
    const std::uint32_t child = m_s.allocate_pair();
    m_s.nodes[node] = BvhNode{b.box(), child, 0};
    if (n > kParallelThreshold) {
      tbb::parallel_invoke([&] { recurse(child, begin, mid, left, depth + 1); },
                           [&] { recurse(child + 1, mid, end, right, depth + 1); });
    } else {
      recurse(child, begin, mid, left, depth + 1);
      recurse(child + 1, mid, end, right, depth + 1);
    }
  }

  // A subtree of at most kExactNode references, whose box is (lo, hi): each node takes
  // the best of all 2^(n-1) - 1 ways to split its set in two (no bins, no sweep, no
  // partition pass), by the same A_L N_L + A_R N_R and the same leaf rule as the binned
  // nodes. The boxes of every subset are built once per node from smaller ones.
  void build_exact(std::uint32_t node, std::uint32_t begin, std::uint32_t n, V4 lo, V4 hi) {
    const BuildOptions& o = m_s.options;
    const Aabb box{{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
    if (n == 1) {
      m_s.nodes[node] = BvhNode{box, begin, 1};
      return;
    }
    PrimRef* p = m_refs + begin;
    constexpr std::uint32_t kSubsets = 1u << kExactNode;
    constexpr float kCount[kSubsets] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};  // members
    V4 sub_lo[kSubsets], sub_hi[kSubsets];
    float area[kSubsets];
    const std::uint32_t all = (1u << n) - 1;
    sub_lo[0] = splat(kInf), sub_hi[0] = splat(-kInf);
    for (std::uint32_t set = 1; set <= all; ++set) {  // a set = a smaller set + its lowest member
      const PrimRef& r = p[__builtin_ctz(set)];
      sub_lo[set] = vmin(sub_lo[set & (set - 1)], r.lo3()), sub_hi[set] = vmax(sub_hi[set & (set - 1)], r.hi);
      area[set] = half_area_f(sub_lo[set], sub_hi[set]);
    }
    float best = kInf;
    std::uint32_t left = 0;
    for (std::uint32_t set = 1; set < (1u << (n - 1)); ++set) {  // the last member always goes right
      const float metric = area[set] * kCount[set] + area[all ^ set] * kCount[all ^ set];
      if (metric < best) best = metric, left = set;
    }
    const double a = half_area(lo, hi);
    const bool fits = n <= static_cast<std::uint32_t>(o.max_leaf_size);
    if (fits && !(o.traversal_cost * a + o.intersection_cost * double(best) < o.intersection_cost * double(n) * a)) {
      m_s.nodes[node] = BvhNode{box, begin, n};
      return;
    }
    PrimRef sorted[kExactNode];  // the left set first, each side in its current order
    std::uint32_t k = 0;
    for (std::uint32_t i = 0; i < n; ++i)
      if (left >> i & 1) sorted[k++] = p[i];
    for (std::uint32_t i = 0, j = k; i < n; ++i)
      if (!(left >> i & 1)) sorted[j++] = p[i];
    std::copy(sorted, sorted + n, p);
    const std::uint32_t child = m_s.allocate_pair();
    m_s.nodes[node] = BvhNode{box, child, 0};
    build_exact(child, begin, k, sub_lo[left], sub_hi[left]);
    build_exact(child + 1, begin + k, n - k, sub_lo[all ^ left], sub_hi[all ^ left]);
  }

  void make_leaf(std::uint32_t node, std::uint32_t begin, std::uint32_t end, const Bounds& b) {
    m_s.nodes[node] = BvhNode{b.box(), begin, end - begin};
  }

  BuildState& m_s;
  std::vector<std::uint32_t>& m_prims;
  std::unique_ptr<PrimRef[]> m_own_refs;  // unless built in place
  PrimRef* m_refs = nullptr;
};

}  // namespace

void build_binned(BuildState& state, std::vector<std::uint32_t>& prims) { BinnedBuilder(state, prims).run(); }

}  // namespace gfxcore::detail
