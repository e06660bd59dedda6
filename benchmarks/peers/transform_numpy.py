"""Vertex stage, side by side in one process: gfxcore.project against the NumPy
expression a user would write instead (float32 matmul, divide, viewport).

Both run on the same arrays, interleaved, best of several repeats; the figure that
matters is the ratio, which the shared machine's noise affects far less than the
absolute times. Usage: python benchmarks/peers/transform_numpy.py [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import gfxcore as gc
import numpy as np


def numpy_project(points: np.ndarray, mvp: np.ndarray, width: int, height: int) -> np.ndarray:
    m = mvp.astype(np.float32)
    clip = points @ m[:, :3].T + m[:, 3]
    w = clip[:, 3:4]
    ndc = clip[:, :3] / w
    out = np.empty_like(points)
    out[:, 0] = (ndc[:, 0] + 1) * (0.5 * width)
    out[:, 1] = (1 - ndc[:, 1]) * (0.5 * height)
    out[:, 2] = (ndc[:, 2] + 1) * 0.5
    return out


def best_time(fn, repeats: int, inner: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t0) / inner)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    mvp = gc.perspective(60, 16 / 9, 0.1, 100) @ gc.look_at([0, 0, 3], [0, 0, 0], [0, 1, 0])
    rows = []
    for n in (4096, 1 << 20):
        pts = np.random.default_rng(42).uniform(-1, 1, (n, 3)).astype(np.float32)
        out = np.empty_like(pts)
        ref = numpy_project(pts, mvp, 1920, 1080)
        got = gc.project(pts, mvp, 1920, 1080, out=out)
        assert np.allclose(got, ref, rtol=1e-4, atol=1e-3), "implementations disagree"
        inner = max(1, (1 << 22) // n)
        for isa in ("scalar", "avx2"):  # (the vertex stage has no AVX-512 variant)
            if isa == "avx2" and gc.supported_isa() == "scalar":
                continue
            gc.set_max_isa(isa)
            t_gc = best_time(lambda: gc.project(pts, mvp, 1920, 1080, out=out), 7, inner)
            t_np = best_time(lambda: numpy_project(pts, mvp, 1920, 1080), 7, inner)
            rows.append({"n": n, "isa": isa, "gfxcore_vertices_per_s": n / t_gc,
                         "numpy_vertices_per_s": n / t_np, "speedup": t_np / t_gc})
        gc.set_max_isa("avx512")
    if args.json:
        print(json.dumps({"machine": platform.processor() or platform.machine(), "rows": rows}, indent=2))
        return
    print(f"{'N':>9} {'isa':>7} {'gfxcore Mvert/s':>16} {'numpy Mvert/s':>14} {'speedup':>8}")
    for r in rows:
        print(f"{r['n']:>9} {r['isa']:>7} {r['gfxcore_vertices_per_s'] / 1e6:>16.1f} "
              f"{r['numpy_vertices_per_s'] / 1e6:>14.1f} {r['speedup']:>7.1f}x")


if __name__ == "__main__":
    main()
