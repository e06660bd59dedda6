"""Frame times of gfxcore's renderers (raster, hybrid, raytrace) at 1280x720 on the default
scene and on a large glTF sample, native and Embree backends, 1 and 2 threads.

    python benchmarks/render_frames.py [--size 1280x720] [--repeat 3] [--large PATH] [--results OUT]

Each printed figure is the best of --repeat frames after one warm-up frame, rendered by one
gfxcore.Renderer (its acceleration structure is built once, and its build time is
reported separately). Rays/s counts every ray (primary, shadow, secondary) over the time
spent inside intersect/occluded; the frame time includes everything: rasterization,
surface reconstruction, shading, ray generation and encoding. --results writes every
frame's rate (frames/s) in the benchmark result format (benchmarks/results.py), the
Embree backend's with native / Embree of the medians.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import gfxcore as gc

sys.path.insert(0, str(Path(__file__).resolve().parent))
import results  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LARGE = ROOT / "tests" / "data" / "gltf" / "MetalRoughSpheresNoTextures" / "glTF-Binary" / "MetalRoughSpheresNoTextures.glb"


def size(text: str) -> tuple[int, int]:
    w, h = (int(p) for p in text.lower().split("x"))
    return w, h


def scenes(large: Path) -> list[tuple[str, gc.RenderScene, gc.Camera]]:
    out = []
    scene, camera = gc.default_scene()
    out.append(("default", scene, camera))
    if large.exists():
        big = gc.load_gltf(large)
        if not big.lights:
            lo, hi = big.bounds()
            extent = float(max(hi - lo))
            big.add_light("point", position=(0.5 * (lo + hi) + extent * 1.5).tolist(), intensity=10.0 * extent * extent)
            big.add_light("directional", direction=(0.3, -0.6, -0.7), intensity=1.0)
        out.append((large.stem, big, gc.default_camera(big) if not big.cameras else big.cameras[0]))
    else:
        print(f"render_frames: {large} not found; only the default scene", file=sys.stderr)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=size, default=(1280, 720))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--large", type=Path, default=LARGE)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--results", type=Path, default=None)
    args = ap.parse_args()
    width, height = args.size
    backends = ["native", "embree"] if gc.build_info()["embree"] else ["native"]
    rates: dict[tuple[str, str, int, str], list[float]] = {}
    print(f"{'scene':<28} {'tris':>9} {'backend':<7} {'thr':>3} {'build ms':>9} {'mode':<9} {'frame ms':>9} "
          f"{'raster ms':>9} {'trace ms':>9} {'shade ms':>9} {'Mrays':>6} {'Mrays/s':>8}")
    for name, scene, camera in scenes(args.large):
        for backend in backends:
            for threads in args.threads:
                renderer = gc.Renderer(scene, backend=backend, threads=threads)
                for mode in ("raster", "hybrid", "raytrace"):
                    renderer.render(camera, width=width, height=height, mode=mode)  # warm-up
                    frames = [renderer.render(camera, width=width, height=height, mode=mode).stats
                              for _ in range(args.repeat)]
                    best = min(frames, key=lambda st: st["seconds"])
                    rates[name, backend, renderer.threads, mode] = [1 / st["seconds"] for st in frames]
                    rate = best["rays"] / best["trace_seconds"] if best["trace_seconds"] > 0 else 0.0
                    print(f"{name:<28} {renderer.triangle_count:>9} {backend:<7} {renderer.threads:>3} "
                          f"{renderer.build_seconds * 1e3:>9.1f} {mode:<9} {best['seconds'] * 1e3:>9.1f} "
                          f"{best['raster_seconds'] * 1e3:>9.1f} {best['trace_seconds'] * 1e3:>9.1f} "
                          f"{best['shade_seconds'] * 1e3:>9.1f} {best['rays'] / 1e6:>6.2f} {rate / 1e6:>8.2f}",
                          flush=True)
    if args.results:
        results.write_results(args.results, frame_results(rates, f"{width}x{height}"))
    return 0


def frame_results(rates: dict[tuple[str, str, int, str], list[float]], size: str) -> list[dict]:
    out = []
    for (scene, backend, threads, mode), values in rates.items():
        workload = f"{scene}_{mode}_{size}"
        if backend == "native":
            out.append(results.result("renderers", workload, "gfxcore", "frames/s", threads, values,
                                      source="render_frames.py"))
            continue
        native = rates.get((scene, "native", threads, mode))
        ratio = [statistics.median(native) / statistics.median(values)] if native else None
        out.append(results.result("renderers", workload, backend, "frames/s", threads, values,
                                  ratio=ratio, source="render_frames.py"))
    return out


if __name__ == "__main__":
    sys.exit(main())
