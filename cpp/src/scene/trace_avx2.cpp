#include "scene/trace.h"
#include "scene/trace_packet_kernel.h"

namespace gfxcore::avx2 {

void trace_intersect(const detail::TraceScene& s, const detail::Ray* rays, detail::Hit* hits, std::size_t n) {
  trace_intersect_packets<8>(s, rays, hits, n);
}
void trace_occluded(const detail::TraceScene& s, const detail::Ray* rays, bool* out, std::size_t n) {
  trace_occluded_packets<8>(s, rays, out, n);
}
bool coherent_groups(const detail::Ray* rays, std::size_t n) { return coherent_groups<8>(rays, n); }

}  // namespace gfxcore::avx2
