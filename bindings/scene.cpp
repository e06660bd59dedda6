// Ray tracing scenes and the single-ray triangle test (gfxcore/scene.h, gfxcore/bvh.h).
#include "arrays.h"
#include "interrupt.h"

#include <gfxcore/bvh.h>
#include <gfxcore/scene.h>

#include <nanobind/stl/string.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore::py {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// tnear / tfar: a number (broadcast) or a C-contiguous float32 (N,) array read in place.
struct RangeArg {
  float value = 0.0f;
  nb::ndarray<nb::ro, nb::device::cpu> array;
  bool is_array = false;

  StridedView<const float> view(std::size_t n) const {
    return is_array ? StridedView<const float>(static_cast<const float*>(array.data()), n)
                    : RayBatch::uniform(value, n);
  }
};

RangeArg range_arg(nb::handle obj, std::size_t n, const char* fn, const char* arg) {
  RangeArg r;
  nb::ndarray<nb::ro> probe;
  if (nb::ndarray_check(obj) && nb::try_cast(obj, probe, false) && probe.ndim() > 0) {
    r.array = as_input(obj, {fn, arg, nb::dtype<float>(), "float32", 1, -1});
    if (r.array.shape(0) != n)
      throw std::invalid_argument(std::string(fn) + "(): " + arg + " has " + std::to_string(r.array.shape(0)) +
                                  " values, origins " + std::to_string(n) + " rows");
    r.is_array = true;
    return r;
  }
  double v = 0;
  if (!nb::try_cast(obj, v, true)) {
    const std::string msg = std::string(fn) + "(): " + arg + " must be a number or a float32 array of shape (N,) (got " +
                            describe(obj) + ")";
    PyErr_SetString(PyExc_TypeError, msg.c_str());
    throw nb::python_error();
  }
  r.value = static_cast<float>(v);
  return r;
}

struct RayArgs {
  nb::ndarray<nb::ro, nb::device::cpu> o, d;
  RangeArg tnear, tfar;
  std::size_t n = 0;
  RayBatch batch() const {
    return RayBatch::from_rows({static_cast<const Point3f*>(o.data()), n}, {static_cast<const Vector3f*>(d.data()), n},
                               tnear.view(n), tfar.view(n));
  }
};

RayArgs ray_args(nb::handle origins, nb::handle directions, nb::handle tnear, nb::handle tfar, const char* fn) {
  RayArgs r;
  r.o = as_input(origins, float32_rows(fn, "origins", 3));
  r.d = as_input(directions, float32_rows(fn, "directions", 3));
  r.n = r.o.shape(0);
  if (r.d.shape(0) != r.n)
    throw std::invalid_argument(std::string(fn) + "(): directions has " + std::to_string(r.d.shape(0)) +
                                " rows, origins " + std::to_string(r.n));
  r.tnear = range_arg(tnear, r.n, fn, "tnear");
  r.tfar = range_arg(tfar, r.n, fn, "tfar");
  return r;
}

StridedView<const Point3f> points(nb::handle obj, const char* fn, const char* arg,
                                  nb::ndarray<nb::ro, nb::device::cpu>& keep) {
  keep = as_input(obj, float32_rows(fn, arg, 3));
  return {static_cast<const Point3f*>(keep.data()), keep.shape(0)};
}

std::uint32_t add_mesh(Scene& s, nb::handle vertices, nb::handle indices) {
  nb::ndarray<nb::ro, nb::device::cpu> v, f;
  const auto verts = points(vertices, "add_mesh", "vertices", v);
  nb::ndarray<nb::ro> probe;
  const bool is_signed = nb::try_cast(indices, probe, false) && probe.dtype() == nb::dtype<std::int32_t>();
  f = as_input(indices, {"add_mesh", "indices", is_signed ? nb::dtype<std::int32_t>() : nb::dtype<std::uint32_t>(),
                         "int32 or uint32", 2, 3});
  const std::size_t m = f.shape(0);
  if (is_signed) {
    const auto* p = static_cast<const std::int32_t*>(f.data());
    for (std::size_t i = 0; i < 3 * m; ++i)
      if (p[i] < 0)
        throw std::out_of_range("add_mesh(): indices must be >= 0; triangle " + std::to_string(i / 3) + " has " +
                                std::to_string(p[i]));
  }
  const StridedView<const std::array<std::uint32_t, 3>> tris(
      static_cast<const std::array<std::uint32_t, 3>*>(f.data()), m);
  nb::gil_scoped_release release;
  return s.add_mesh(verts, tris);
}

nb::dict level_dict(const SceneStats::Level& l) {
  nb::dict d;
  d["geom_id"] = l.geom_id;
  d["spheres"] = l.spheres;
  d["primitives"] = l.bvh.primitive_count;
  d["node_count"] = l.bvh.node_count;
  d["leaf_count"] = l.bvh.leaf_count;
  d["depth"] = l.bvh.depth;
  d["max_leaf_size"] = l.bvh.max_leaf_size;
  d["sah_cost"] = l.bvh.sah_cost;
  d["wide_node_count"] = l.wide_node_count;
  return d;
}

template <class T>
nb::ndarray<nb::numpy, T> view_of(nb::handle owner, std::vector<T>& data, std::size_t rows, std::size_t cols) {
  const std::size_t shape[2] = {rows, cols};
  return nb::ndarray<nb::numpy, T>(data.data(), cols == 0 ? 1 : 2, shape, owner);
}

}  // namespace

void bind_scene(nb::module_& m) {
  nb::class_<Hits>(m, "Hits", "Closest hits of a ray batch (views of memory this object owns).")
      .def_prop_ro("t", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.t, h.size(), 0); },
                   "(N,) float32 hit distance in units of |d|; inf on a miss.")
      .def_prop_ro("u", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.u, h.size(), 0); },
                   "(N,) float32 barycentric weight of v1 (0 for spheres and misses).")
      .def_prop_ro("v", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.v, h.size(), 0); },
                   "(N,) float32 barycentric weight of v2 (0 for spheres and misses).")
      .def_prop_ro("prim_id", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.prim_id, h.size(), 0); },
                   "(N,) int32 triangle or sphere index; -1 on a miss.")
      .def_prop_ro("geom_id", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.geom_id, h.size(), 0); },
                   "(N,) int32 geometry; -1 on a miss.")
      .def_prop_ro("inst_id", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.inst_id, h.size(), 0); },
                   "(N,) int32 instance; -1 on a miss or for a geometry traced in place.")
      .def_prop_ro("normal", [](nb::handle self) { auto& h = nb::cast<Hits&>(self); return view_of(self, h.normal, h.size(), 3); },
                   "(N, 3) float32 unit world-space geometric normal; zeros on a miss.")
      .def("__len__", [](const Hits& h) { return h.size(); });

  nb::class_<Scene>(m, "Scene",
                    "A two-level ray tracing scene (meshes and spheres, instances of them) on the "
                    "'native' backend (SAH BVHs, watertight triangle test) or 'embree'. See "
                    "gfxcore/scene.h for the conventions.")
      .def(
          "__init__",
          [](Scene* self, const std::string& backend, int threads, const std::string& build, int bins,
             int max_leaf_size, const std::string& embree_config) {
            SceneOptions o;
            o.backend = parse_backend(backend.c_str());
            o.threads = threads;
            if (build == "binned") o.build.method = BuildMethod::binned;
            else if (build == "sweep") o.build.method = BuildMethod::sweep;
            else throw std::invalid_argument("Scene(): build must be 'binned' or 'sweep', got '" + build + "'");
            o.build.bins = bins;
            o.build.max_leaf_size = max_leaf_size;
            o.embree_config = embree_config;
            new (self) Scene(o);
          },
          nb::arg("backend") = "native", nb::arg("threads") = 0, nb::kw_only(), nb::arg("build") = "binned",
          nb::arg("bins") = kDefaultBins, nb::arg("max_leaf_size") = kDefaultMaxLeafSize,
          nb::arg("embree_config") = "",
          "backend: 'native' or 'embree'; threads: worker threads (0: all cores; results do "
          "not depend on it); build, bins, max_leaf_size: the native BVH builder; "
          "embree_config: extra rtcNewDevice settings such as 'isa=avx2'.")
      .def("add_mesh", &add_mesh, nb::arg("vertices"), nb::arg("indices"),
           nb::sig("def add_mesh(self, vertices: numpy.typing.NDArray[numpy.float32], indices: numpy.typing.NDArray[numpy.int32] | numpy.typing.NDArray[numpy.uint32]) -> int"),
           "Adds a triangle mesh: vertices (N, 3) float32, indices (M, 3) int32 or uint32, both "
           "C-contiguous (read in place, then copied into the scene). Returns the geom_id. "
           "IndexError for an index outside [0, N).")
      .def(
          "add_spheres",
          [](Scene& s, nb::handle centers, nb::handle radii) {
            nb::ndarray<nb::ro, nb::device::cpu> c;
            const auto cv = points(centers, "add_spheres", "centers", c);
            const auto r = as_input(radii, {"add_spheres", "radii", nb::dtype<float>(), "float32", 1, -1});
            const StridedView<const float> rv(static_cast<const float*>(r.data()), r.shape(0));
            nb::gil_scoped_release release;
            return s.add_spheres(cv, rv);
          },
          nb::arg("centers"), nb::arg("radii"),
          nb::sig("def add_spheres(self, centers: numpy.typing.NDArray[numpy.float32], radii: numpy.typing.NDArray[numpy.float32]) -> int"),
          "Adds spheres: centers (N, 3) float32, radii (N,) float32 > 0. Returns the geom_id.")
      .def(
          "add_instance",
          [](Scene& s, std::uint32_t geom, nb::handle t) {
            const Mat4 m = as_mat4(t, "add_instance", "transform");
            nb::gil_scoped_release release;  // it may wait for queries on other threads
            return s.add_instance(geom, m);
          },
          nb::arg("geom"), nb::arg("transform"),
          nb::sig("def add_instance(self, geom: int, transform: numpy.typing.ArrayLike) -> int"),
          "Places geometry geom by an affine, invertible (4, 4) object-to-world matrix. Once a "
          "geometry has instances, only they are traced. Returns the inst_id.")
      .def(
          "set_transform",
          [](Scene& s, std::uint32_t inst, nb::handle t) {
            const Mat4 m = as_mat4(t, "set_transform", "transform");
            nb::gil_scoped_release release;
            s.set_transform(inst, m);
          },
          nb::arg("inst"), nb::arg("transform"),
          nb::sig("def set_transform(self, inst: int, transform: numpy.typing.ArrayLike) -> None"),
          "Moves an instance; the next commit() rebuilds only the top level.")
      .def(
          "update_vertices",
          [](Scene& s, std::uint32_t geom, nb::handle vertices) {
            nb::ndarray<nb::ro, nb::device::cpu> keep;
            const auto v = points(vertices, "update_vertices", "vertices", keep);
            nb::gil_scoped_release release;
            s.update_vertices(geom, v);
          },
          nb::arg("geom"), nb::arg("vertices"),
          nb::sig("def update_vertices(self, geom: int, vertices: numpy.typing.NDArray[numpy.float32]) -> None"),
          "Replaces a mesh's vertices (same count); the next commit() refits its BVH (O(N)).")
      .def("rebuild", &Scene::rebuild, nb::arg("geom"), nb::call_guard<nb::gil_scoped_release>(),
           "Requests a full rebuild of geom at the next commit().")
      .def(
          "commit",
          [](Scene& s) {
            nb::gil_scoped_release release;
            s.commit();
          },
          "Builds what changed. Queries need a committed scene. Releases the GIL.")
      .def(
          "intersect",
          [](const Scene& s, nb::handle origins, nb::handle directions, nb::handle tnear, nb::handle tfar) {
            const RayArgs r = ray_args(origins, directions, tnear, tfar, "intersect");
            Hits hits;
            interruptible([&](const CancelToken* cancel) { s.intersect(r.batch(), hits, cancel); });
            return hits;
          },
          nb::arg("origins"), nb::arg("directions"), nb::arg("tnear") = 0.0f, nb::arg("tfar") = kInf,
          nb::sig("def intersect(self, origins: numpy.typing.NDArray[numpy.float32], directions: numpy.typing.NDArray[numpy.float32], tnear: float | numpy.typing.NDArray[numpy.float32] = 0.0, tfar: float | numpy.typing.NDArray[numpy.float32] = math.inf) -> Hits"),
          "Closest hit of each ray o + t d, t in [tnear, tfar]: origins and directions (N, 3) "
          "float32, tnear / tfar numbers or (N,) float32 arrays (all read in place). Rays with "
          "NaN, a zero direction or tnear > tfar miss. Releases the GIL; multithreaded; Ctrl-C "
          "interrupts it (KeyboardInterrupt).")
      .def(
          "occluded",
          [](const Scene& s, nb::handle origins, nb::handle directions, nb::handle tnear, nb::handle tfar) {
            const RayArgs r = ray_args(origins, directions, tnear, tfar, "occluded");
            auto out = new_array<bool, 1>({r.n});
            interruptible([&](const CancelToken* cancel) { s.occluded(r.batch(), StridedView<bool>(out.data(), r.n), cancel); });
            return out;
          },
          nb::arg("origins"), nb::arg("directions"), nb::arg("tnear") = 0.0f, nb::arg("tfar") = kInf,
          nb::sig("def occluded(self, origins: numpy.typing.NDArray[numpy.float32], directions: numpy.typing.NDArray[numpy.float32], tnear: float | numpy.typing.NDArray[numpy.float32] = 0.0, tfar: float | numpy.typing.NDArray[numpy.float32] = math.inf) -> numpy.typing.NDArray[numpy.bool_]"),
          "Whether anything is hit in [tnear, tfar] (any hit, early exit): (N,) bool.")
      .def(
          "stats",
          [](const Scene& s) {
            SceneStats st;
            {
              nb::gil_scoped_release release;
              st = s.stats();
            }
            nb::dict d;
            d["backend"] = backend_name(st.backend);
            d["threads"] = s.threads();
            d["geometries"] = st.geometry_count;
            d["instances"] = st.instance_count;
            d["traced_instances"] = st.traced_instances;
            nb::list bottom;
            for (const auto& l : st.bottom) bottom.append(level_dict(l));
            d["bottom"] = bottom;
            d["top"] = level_dict(st.top);
            return d;
          },
          nb::sig("def stats(self) -> dict[str, typing.Any]"),
          "Counts and, on the native backend, per-BVH node/leaf counts, depth and SAH cost "
          "(normalized by the root's area).")
      .def_prop_ro("backend", [](const Scene& s) { return std::string(backend_name(s.backend())); })
      .def_prop_ro("threads", &Scene::threads);

  m.def(
      "intersect_triangle",
      [](nb::handle o, nb::handle d, nb::handle v0, nb::handle v1, nb::handle v2, float tnear, float tfar) -> nb::object {
        auto p = [](nb::handle h, const char* arg) {
          const auto a = as_doubles<3>(h, "intersect_triangle", arg);
          return Point3f{float(a[0]), float(a[1]), float(a[2])};
        };
        const Point3f dd = p(d, "d");
        const auto h = intersect_triangle(p(o, "o"), {dd.x, dd.y, dd.z}, p(v0, "v0"), p(v1, "v1"), p(v2, "v2"), tnear, tfar);
        if (!h) return nb::none();
        return nb::make_tuple(h->t, h->u, h->v);
      },
      nb::arg("o"), nb::arg("d"), nb::arg("v0"), nb::arg("v1"), nb::arg("v2"), nb::arg("tnear") = 0.0f,
      nb::arg("tfar") = kInf,
      nb::sig("def intersect_triangle(o: numpy.typing.ArrayLike, d: numpy.typing.ArrayLike, v0: numpy.typing.ArrayLike, v1: numpy.typing.ArrayLike, v2: numpy.typing.ArrayLike, tnear: float = 0.0, tfar: float = math.inf) -> tuple[float, float, float] | None"),
      "One ray against one triangle with the watertight test of Woop, Benthin and Wald (2013), "
      "in float32: (t, u, v) with u the weight of v1 and v of v2, or None on a miss.");
}

}  // namespace gfxcore::py
