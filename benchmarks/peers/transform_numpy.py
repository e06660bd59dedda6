"""Vertex stage, side by side in one process: gfxcore.project against the NumPy
expression a user would write instead (float32 matmul, divide, viewport).

Both run on the same arrays in alternating rounds (gfxcore, NumPy, gfxcore, ...), each
round a timed loop of calls; the figure that matters is each round's ratio, which the
shared machine's noise affects far less than the absolute times. Usage:

    python benchmarks/peers/transform_numpy.py [--rounds 7] [--results OUT]

--results writes the figures in the benchmark result format (benchmarks/results.py).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import gfxcore as gc
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import results  # noqa: E402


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


def loop_time(fn, inner: int) -> float:
    t0 = time.perf_counter()
    for _ in range(inner):
        fn()
    return (time.perf_counter() - t0) / inner


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--results", type=Path, default=None)
    args = ap.parse_args()
    mvp = gc.perspective(60, 16 / 9, 0.1, 100) @ gc.look_at([0, 0, 3], [0, 0, 0], [0, 1, 0])
    rows = []
    out_results = []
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
            t_gc, t_np = [], []
            for _ in range(args.rounds):
                t_gc.append(loop_time(lambda: gc.project(pts, mvp, 1920, 1080, out=out), inner))
                t_np.append(loop_time(lambda: numpy_project(pts, mvp, 1920, 1080), inner))
            ratios = [b / a for a, b in zip(t_gc, t_np)]
            rows.append({"n": n, "isa": isa, "gfxcore": n / statistics.median(t_gc),
                         "numpy": n / statistics.median(t_np), "speedup": statistics.median(ratios)})
            workload = f"project_{n}"
            out_results += [
                results.result("vertex stage", workload, "gfxcore", "vertices/s", 1, [n / t for t in t_gc], isa=isa,
                               source="transform_numpy.py"),
                results.result("vertex stage", workload, "numpy", "vertices/s", 1, [n / t for t in t_np], isa=isa,
                               ratio=ratios, source="transform_numpy.py"),
            ]
        gc.set_max_isa("avx512")
    if args.results:
        results.write_results(args.results, out_results)
    print(f"{'N':>9} {'isa':>7} {'gfxcore Mvert/s':>16} {'numpy Mvert/s':>14} {'speedup':>8}")
    for r in rows:
        print(f"{r['n']:>9} {r['isa']:>7} {r['gfxcore'] / 1e6:>16.1f} {r['numpy'] / 1e6:>14.1f} {r['speedup']:>7.1f}x")
    print(f"# medians over {args.rounds} alternating rounds")


if __name__ == "__main__":
    main()
