"""The ray tracing issue's workloads on all its scenes, from Python, native and Embree backends
in the same process: S1 the 1,310,720-triangle icosphere, S2 1M random small triangles in a
unit cube, S3 the Stanford armadillo and the conference room (tests/data).

    python benchmarks/bvh_scenes.py [--threads 1 2] [--repeat 3] [--scenes S1 S2 S3a S3b] [--results OUT]

R1: 1920x1080 pinhole camera outside the bounds looking at the center (closest hit); R2: 2M
rays, origins uniform in the bounds, directions uniform on the sphere (closest hit); R3: the
R2 rays with tfar = half the bounds' diagonal (any hit). Build: Scene.commit. Each printed
figure is the best of --repeat calls of gc.Scene.intersect / occluded (the Python call
included, so S1's figures against bench_bvh's give the Python overhead); --results writes
every call's rate in the benchmark result format (benchmarks/results.py), the Embree
backend's with native / Embree of the medians.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import gfxcore as gc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import mesh_data  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import results  # noqa: E402

WORKLOADS = {"build Mtri/s": "build", "R1 Mrays/s": "R1_primary", "R2 Mrays/s": "R2_incoherent",
             "R3 Mrays/s": "R3_occlusion"}


def scenes(names: list[str], tmp: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out = {}
    if "S1" in names:
        out["S1"] = mesh_data.icosphere(8)
    if "S2" in names:
        rng = np.random.default_rng(2)
        n = 1_000_000
        centers = rng.random((n, 1, 3))
        v = (centers + 0.005 * rng.standard_normal((n, 3, 3))).reshape(-1, 3).astype(np.float32)
        out["S2"] = v, np.arange(3 * n, dtype=np.int32).reshape(n, 3)
    if "S3a" in names:
        out["S3a"] = mesh_data.armadillo(tmp)
    if "S3b" in names:
        out["S3b"] = mesh_data.conference()
    return {k: (np.ascontiguousarray(v, np.float32), np.ascontiguousarray(f, np.int32)) for k, (v, f) in out.items()}


def rays(v: np.ndarray, width: int = 1920, height: int = 1080, n: int = 2_000_000):
    lo, hi = v.min(axis=0).astype(np.float64), v.max(axis=0).astype(np.float64)
    center, diag = 0.5 * (lo + hi), float(np.linalg.norm(hi - lo))
    eye = center + np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0]) * diag * 1.2
    f = center - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(30.0))
    x = (2 * (np.arange(width) + 0.5) / width - 1) * t * width / height
    y = (1 - 2 * (np.arange(height) + 0.5) / height) * t
    X, Y = np.meshgrid(x, y)
    d1 = (f + X[..., None] * r + Y[..., None] * u).reshape(-1, 3).astype(np.float32)
    o1 = np.broadcast_to(eye.astype(np.float32), d1.shape).copy()
    rng = np.random.default_rng(7)
    o2 = (lo + rng.random((n, 3)) * (hi - lo)).astype(np.float32)
    d2 = rng.standard_normal((n, 3)).astype(np.float32)
    return (o1, d1), (o2, d2), 0.5 * diag


def times(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenes", nargs="+", default=["S1", "S2", "S3a", "S3b"])
    ap.add_argument("--results", type=Path, default=None)
    args = ap.parse_args()
    out_results = []
    backends = ["native", "embree"] if gc.build_info()["embree"] else ["native"]
    with tempfile.TemporaryDirectory() as tmp:
        meshes = scenes(args.scenes, Path(tmp))
    print(f"{'scene':<5} {'tris':>9} {'thr':>3} {'workload':<8} " + " ".join(f"{b:>12}" for b in backends) +
          "  native/embree")
    for name, (v, f) in meshes.items():
        (o1, d1), (o2, d2), half = rays(v)
        for threads in args.threads:
            rates: dict[str, dict[str, list[float]]] = {}
            for backend in backends:
                s = gc.Scene(backend=backend, threads=threads)
                s.add_mesh(v, f)
                t = time.perf_counter()
                s.commit()
                build = time.perf_counter() - t
                rates[backend] = {
                    "build Mtri/s": [len(f) / build],
                    "R1 Mrays/s": [len(o1) / x for x in times(lambda: s.intersect(o1, d1), args.repeat)],
                    "R2 Mrays/s": [len(o2) / x for x in times(lambda: s.intersect(o2, d2), args.repeat)],
                    "R3 Mrays/s": [len(o2) / x for x in times(lambda: s.occluded(o2, d2, 0.0, half), args.repeat)],
                }
            out_results += scene_results(name, threads, rates)
            for key in rates[backends[0]]:
                vals = [max(rates[b][key]) / 1e6 for b in backends]
                ratio = f"{vals[0] / vals[1]:.2f}" if len(vals) > 1 else "-"
                print(f"{name:<5} {len(f):>9} {threads:>3} {key:<8} " + " ".join(f"{x:>12.2f}" for x in vals) +
                      f"  {ratio}", flush=True)
    if args.results:
        results.write_results(args.results, out_results)
    return 0


def scene_results(scene: str, threads: int, rates: dict[str, dict[str, list[float]]]) -> list[dict]:
    out = []
    for key, workload in WORKLOADS.items():
        unit = "triangles/s" if workload == "build" else "rays/s"
        native = rates["native"][key]
        out.append(results.result("ray tracing", f"{scene}_{workload}", "gfxcore", unit, threads, native,
                                  source="bvh_scenes.py"))
        if "embree" in rates:
            ratio = statistics.median(native) / statistics.median(rates["embree"][key])
            out.append(results.result("ray tracing", f"{scene}_{workload}", "embree", unit, threads,
                                      rates["embree"][key], ratio=[ratio], source="bvh_scenes.py",
                                      version=gc.embree_runtime_version()))
    return out


if __name__ == "__main__":
    sys.exit(main())
