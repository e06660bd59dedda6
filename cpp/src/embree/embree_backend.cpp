// The Embree backend: each geometry is its own Embree scene holding one triangle or
// sphere-point geometry over the Scene's copies of the data (shared buffers, no
// copy); the top-level Embree scene holds one instance per traced instance (geometries
// traced in place get an identity instance, which Embree applies exactly), so the top
// level's geomID is the index into SceneData::traced. Both levels use
// RTC_SCENE_FLAG_ROBUST. Device errors are recorded by the error callback and thrown
// as std::runtime_error after the call that raised them.
#include "embree/embree_api.h"
#include "scene/scene_data.h"

#include <tbb/parallel_for.h>

#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace gfxcore::detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Rays per Embree call: the Scene front's chunk (64 rays), so one chunk is one call.
constexpr std::size_t kBatch = 64;

// Embree expects flush-to-zero and denormals-are-zero (its documentation's advice for
// performance); set for the duration of a batch on the calling thread, then restored.
class FlushDenormals {
 public:
  FlushDenormals() : m_csr(_mm_getcsr()) { _mm_setcsr(m_csr | 0x8040); }
  ~FlushDenormals() { _mm_setcsr(m_csr); }
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;

 private:
  unsigned m_csr;
};

const char* error_name(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "RTC_ERROR_NONE";
    case RTC_ERROR_INVALID_ARGUMENT: return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION: return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY: return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU: return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED: return "RTC_ERROR_CANCELLED";
    default: return "RTC_ERROR_UNKNOWN";
  }
}

class EmbreeBackend final : public SceneBackend {
 public:
  explicit EmbreeBackend(const SceneOptions& o) {
    std::string config = "verbose=0";
    if (!o.embree_config.empty()) config += "," + o.embree_config;
    m_device = rtcNewDevice(config.c_str());
    if (m_device == nullptr)
      throw std::runtime_error("Embree could not create a device with config '" + config + "' (" +
                               error_name(rtcGetDeviceError(nullptr)) + ")");
    rtcSetDeviceErrorFunction(m_device, &EmbreeBackend::on_error, this);
  }
  ~EmbreeBackend() override {
    release_top();
    for (auto& b : m_bottom) {
      if (b.geometry) rtcReleaseGeometry(b.geometry);
      if (b.scene) rtcReleaseScene(b.scene);
    }
    rtcReleaseDevice(m_device);
  }
  EmbreeBackend(const EmbreeBackend&) = delete;
  EmbreeBackend& operator=(const EmbreeBackend&) = delete;

  void commit(const SceneData& data) override {
    FlushDenormals ftz;
    m_data = &data;
    for (std::size_t g = 0; g < data.geoms.size(); ++g) {
      if (g >= m_bottom.size()) m_bottom.push_back(create_bottom(*data.geoms[g]));
      else if (data.geoms[g]->change != Change::none) update_bottom(m_bottom[g]);
    }
    if (data.top_dirty) build_top();
  }

  // Rays go to Embree kBatch at a time (embree::intersect_batch: the stream API or
  // packets), not one call per ray; a batch whose every group of 8 rays passes
  // coherent_packet (the native packet path's rule; coherent_groups tests it in SIMD) is
  // flagged coherent, which lets Embree trace it with its packet kernels.
  void intersect(const Ray* rays, Hit* hits, std::size_t n) const override {
    FlushDenormals ftz;
    RTCRayHit rh[kBatch];
    for (std::size_t first = 0; first < n; first += kBatch) {
      const unsigned m = unsigned(std::min<std::size_t>(kBatch, n - first));
      for (unsigned i = 0; i < m; ++i) {
        rh[i] = {};
        fill(rh[i].ray, rays[first + i]);
        rh[i].hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh[i].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      }
      embree::intersect_batch(m_top, rh, m, coherent_groups(rays + first, m));
      for (unsigned i = 0; i < m; ++i) {
        if (rh[i].hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        const TracedInstance& ti = m_data->traced[rh[i].hit.instID[0]];
        const bool mesh = m_data->geoms[ti.geom]->kind == GeomKind::mesh;
        hits[first + i] = {rh[i].ray.tfar, mesh ? rh[i].hit.u : 0.0f, mesh ? rh[i].hit.v : 0.0f,
                           std::int32_t(rh[i].hit.primID), std::int32_t(ti.geom), ti.inst_id};
      }
    }
  }

  void occluded(const Ray* rays, bool* out, std::size_t n) const override {
    FlushDenormals ftz;
    RTCRay r[kBatch];
    for (std::size_t first = 0; first < n; first += kBatch) {
      const unsigned m = unsigned(std::min<std::size_t>(kBatch, n - first));
      for (unsigned i = 0; i < m; ++i) {
        r[i] = {};
        fill(r[i], rays[first + i]);
      }
      embree::occluded_batch(m_top, r, m, coherent_groups(rays + first, m));
      for (unsigned i = 0; i < m; ++i) out[first + i] = r[i].tfar == -kInf;
    }
  }

  void stats(SceneStats& s) const override {
    s.bottom.clear();
    for (std::size_t g = 0; g < m_bottom.size(); ++g)
      s.bottom.push_back({std::int32_t(g), m_data->geoms[g]->kind == GeomKind::spheres, {}});
    s.top = {};
  }

 private:
  struct Bottom {
    RTCScene scene = nullptr;
    RTCGeometry geometry = nullptr;
  };

  static void on_error(void* self, RTCError code, const char* message) {
    auto* b = static_cast<EmbreeBackend*>(self);
    std::lock_guard<std::mutex> lock(b->m_error_mutex);
    b->m_error = std::string(error_name(code)) + ": " + (message ? message : "");
  }
  // Throws when the last Embree call on this thread failed.
  void check(const char* what) const {
    const RTCError e = rtcGetDeviceError(m_device);
    if (e == RTC_ERROR_NONE) return;
    std::lock_guard<std::mutex> lock(m_error_mutex);
    throw std::runtime_error(std::string("Embree: ") + what + " failed: " + (m_error.empty() ? error_name(e) : m_error));
  }

  static void fill(RTCRay& r, const Ray& ray) {
    r.org_x = ray.o[0], r.org_y = ray.o[1], r.org_z = ray.o[2];
    r.dir_x = ray.d[0], r.dir_y = ray.d[1], r.dir_z = ray.d[2];
    r.tnear = ray.tnear;
    r.tfar = ray.tfar;
    r.time = 0.0f;
    r.mask = 0xffffffffu;
    r.id = 0;
    r.flags = 0;
  }

  Bottom create_bottom(const GeometryData& g) {
    Bottom b;
    b.scene = rtcNewScene(m_device);
    check("rtcNewScene");
    rtcSetSceneFlags(b.scene, RTC_SCENE_FLAG_ROBUST);
    if (g.kind == GeomKind::mesh) {
      b.geometry = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_TRIANGLE);
      check("rtcNewGeometry(TRIANGLE)");
      // The vertex array carries one padding float: Embree may read 16 bytes at the last vertex.
      rtcSetSharedGeometryBuffer(b.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, g.vertices.data(), 0,
                                 3 * sizeof(float), g.vertex_count);
      rtcSetSharedGeometryBuffer(b.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, g.indices.data(), 0,
                                 3 * sizeof(std::uint32_t), g.prim_count);
      rtcSetGeometryBuildQuality(b.geometry, RTC_BUILD_QUALITY_REFIT);  // update_vertices refits
    } else {
      b.geometry = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
      check("rtcNewGeometry(SPHERE_POINT)");
      rtcSetSharedGeometryBuffer(b.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, g.spheres.data(), 0,
                                 4 * sizeof(float), g.prim_count);
    }
    check("rtcSetSharedGeometryBuffer");
    rtcCommitGeometry(b.geometry);
    rtcAttachGeometryByID(b.scene, b.geometry, 0);
    rtcCommitScene(b.scene);
    check("rtcCommitScene (bottom level)");
    return b;
  }

  void update_bottom(Bottom& b) {
    rtcUpdateGeometryBuffer(b.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(b.geometry);
    rtcCommitScene(b.scene);
    check("rtcCommitScene (refit)");
  }

  void release_top() {
    if (m_top) rtcReleaseScene(m_top);
    m_top = nullptr;
  }

  void build_top() {
    release_top();
    m_top = rtcNewScene(m_device);
    check("rtcNewScene");
    rtcSetSceneFlags(m_top, RTC_SCENE_FLAG_ROBUST);
    const auto& traced = m_data->traced;
    for (std::size_t i = 0; i < traced.size(); ++i) {
      RTCGeometry inst = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_INSTANCE);
      check("rtcNewGeometry(INSTANCE)");
      rtcSetGeometryInstancedScene(inst, m_bottom[traced[i].geom].scene);
      float xfm[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
      if (!traced[i].identity) std::copy(traced[i].to_world.m, traced[i].to_world.m + 12, xfm);
      rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xfm);
      rtcCommitGeometry(inst);
      rtcAttachGeometryByID(m_top, inst, static_cast<unsigned>(i));
      rtcReleaseGeometry(inst);  // the scene holds it
      check("instance setup");
    }
    rtcCommitScene(m_top);
    check("rtcCommitScene (top level)");
  }

  RTCDevice m_device = nullptr;
  RTCScene m_top = nullptr;
  std::vector<Bottom> m_bottom;
  const SceneData* m_data = nullptr;
  mutable std::mutex m_error_mutex;
  std::string m_error;
};

}  // namespace

std::unique_ptr<SceneBackend> make_embree_backend(const SceneOptions& options) {
  return std::make_unique<EmbreeBackend>(options);
}

}  // namespace gfxcore::detail
