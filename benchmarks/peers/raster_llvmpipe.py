"""gc.Rasterizer side by side with Mesa llvmpipe, on the same triangles in the same run.

  python benchmarks/peers/raster_llvmpipe.py check   coverage equality on random and
                                                     shared-edge triangles (exit 1 on any
                                                     difference)
  python benchmarks/peers/raster_llvmpipe.py bench [--bench-binary PATH] [--threads 1 2]
                                                     [--rounds N] [--results OUT]
                                                     times W1-W4, W2_lambert, W2_ggx
                                                     (benchmarks/raster_workloads.h, dumped by
                                                     bench_raster) on both and prints the ratios;
                                                     W2_*_one_pass: gfxcore's shaded draw against
                                                     the same llvmpipe runs

With --rounds N the two systems are timed N times in turn (gfxcore, llvmpipe, gfxcore, ...)
and each row shows the median over the rounds of each system's time and of the round's
ratio, and the range of the ratios: on a shared machine whose speed moves by tens of
percent within minutes, one round's ratio says little.
--results writes every round's figures in the benchmark result format
(benchmarks/results.py): triangles/s of both systems, llvmpipe's with the rounds' ratios.

Timing: best of 5 after 2 warm-ups, each a clear plus the whole draw. llvmpipe writes a
constant color into RGBA8 with a D32F depth buffer and ends with glFinish; for W2_lambert
and W2_ggx its fragment shader does the shading, while gfxcore draws and then runs
Rasterizer.shade (W2_lambert, W2_ggx) or draws with shade=gc.ShadeParams(...), shading each
tile as it is drawn (W2_lambert_one_pass, W2_ggx_one_pass). llvmpipe runs in a subprocess per thread count, with LP_NUM_THREADS in
its environment from the start (Mesa reads it once, when the first context creates its
screen); gfxcore runs with threads=N in this process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import llvmpipe  # noqa: E402
import results  # noqa: E402

WORKLOADS = ["W1_small", "W2_sphere", "W3_large", "W4_near"]
SHADED = ["W2_lambert", "W2_ggx"]  # W2 plus a shading pass (same light and material on both)
ONE_PASS = {f"{name}_one_pass": name for name in SHADED}  # gfxcore's shaded draw: the same llvmpipe run
LAMBERT = {"direction": (-0.4, -0.5, -0.77), "base": (0.8, 0.6, 0.4)}
GGX = {"eye": (0.0, 0.0, 1.44), "light": (2.0, 3.0, 3.0), "color": (3.0, 3.0, 3.0), "albedo": (0.8, 0.6, 0.4),
       "metalness": 0.0, "roughness": 0.5}
ROOT = Path(__file__).resolve().parents[2]


# ---- coverage check ---------------------------------------------------------------

def random_triangles(rng: np.random.Generator, count: int, size: int) -> np.ndarray:
    """(count * 3, 4) clip positions (w = 1) on the 1/512 px grid of a size x size viewport
    (exact in float for both rasterizers), inside the viewport, of many shapes."""
    pts = []
    for i in range(count):
        c = rng.uniform(8, size - 8, 2)
        r = [0.7, 3, 12, 40][i % 4]
        v = np.clip(c + rng.uniform(-r, r, (3, 2)), 0, size - 1)  # inside, also after + 0.5
        if i % 3 == 0:
            v = np.floor(v) + 0.5                      # on pixel centers
        else:
            v = np.round(v * 512) / 512                # on 1/512-px ties
        x = v[:, 0] / size * 2 - 1
        y = 1 - v[:, 1] / size * 2                     # gfxcore screen y down -> NDC y up
        pts += [[x[k], y[k], 0, 1] for k in range(3)]
    return np.array(pts, np.float32)


def grid_triangles(rng: np.random.Generator, n: int, size: int) -> tuple[np.ndarray, np.ndarray]:
    """A shared-edge grid with vertices on pixel centers and 1/256 px steps."""
    lin = np.linspace(4, size - 4, n + 1)
    xs, ys = np.meshgrid(lin, lin)
    xs = np.round((xs + rng.uniform(-1, 1, xs.shape)) * 256) / 256
    ys = np.round((ys + rng.uniform(-1, 1, ys.shape)) * 256) / 256
    xs[:, [0, -1]] = lin[[0, -1]]
    ys[[0, -1], :] = lin[[0, -1]][:, None]
    pos = np.stack([xs.ravel() / size * 2 - 1, 1 - ys.ravel() / size * 2, np.zeros(xs.size), np.ones(xs.size)], 1)
    tris = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
            tris += [[a, b, c], [a, c, d]] if rng.random() < 0.5 else [[a, b, d], [b, c, d]]
    return pos.astype(np.float32), np.array(tris, np.uint32)


def coverage_check(size: int = 256, seed: int = 5) -> dict:
    """Draws the same triangles on both, depth test off (the last triangle wins in both),
    and counts differing pixels. Returns counts per set."""
    import gfxcore as gc

    rng = np.random.default_rng(seed)
    sets = {}
    pts = random_triangles(rng, 2000, size)
    sets["random"] = (pts, np.arange(len(pts), dtype=np.uint32).reshape(-1, 3))
    sets["grid"] = grid_triangles(rng, 24, size)
    peer = llvmpipe.Llvmpipe(size, size)
    result = {}
    for name, (pos, tris) in sets.items():
        r = gc.Rasterizer(size, size)
        r.draw(pos, tris.astype(np.int32), cull="none", depth_test="off")
        peer.load(pos, tris, np.eye(4), mirror=True)
        peer.draw(cull="none", depth_test=False)
        theirs = peer.triangle_ids()
        ours = r.triangle_id
        result[name] = {"pixels": int(ours.size), "covered": int((ours >= 0).sum()),
                        "different": int((ours != theirs).sum())}
    result["renderer"] = peer.renderer
    return result


# ---- timing -------------------------------------------------------------------------

def load_workloads(binary: Path) -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([str(binary), "--dump-workloads", d], check=True)
        for name in WORKLOADS:
            meta = Path(d, f"{name}.meta.txt").read_text().split("\n")
            cull = meta[0].split()[1]
            mvp = np.array([float(v) for v in meta[1].split()[1:]]).reshape(4, 4)
            pos = np.fromfile(Path(d, f"{name}.positions.f32"), np.float32).reshape(-1, 4)
            tris = np.fromfile(Path(d, f"{name}.triangles.u32"), np.uint32).reshape(-1, 3)
            out[name] = (pos, tris, mvp, cull)
    return out


def best_of(fn, warmups: int = 2, runs: int = 5) -> float:
    for _ in range(warmups):
        fn()
    best = float("inf")
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def time_llvmpipe(binary: Path, threads: int) -> dict:
    """Runs in a fresh process (LP_NUM_THREADS)."""
    # LP_NUM_THREADS is read when the driver's screen is created, so it must be in the
    # environment before the worker creates its first GL context.
    env = dict(os.environ, LP_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, __file__, "_llvmpipe_worker", str(binary), str(threads)],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _llvmpipe_worker(binary: Path, threads: int) -> None:
    import moderngl

    work = load_workloads(binary)
    assert os.environ.get("LP_NUM_THREADS") == str(threads)
    peer = llvmpipe.Llvmpipe(1920, 1080)
    times = {}
    programs = {"plain": peer.shaded_program("plain"), "W2_lambert": peer.shaded_program("lambert"),
                "W2_ggx": peer.shaded_program("ggx")}
    for p in programs.values():
        p["mirror"].value = -1.0
    lam, ggx = programs["W2_lambert"], programs["W2_ggx"]
    lam["light_dir"].value, lam["base"].value = LAMBERT["direction"], LAMBERT["base"]
    ggx["uCamPos"].value, ggx["uLightPos"].value = GGX["eye"], GGX["light"]
    ggx["uLightColor"].value, ggx["uAlbedo"].value = GGX["color"], GGX["albedo"]
    ggx["uMetalness"].value, ggx["uRoughness"].value = GGX["metalness"], GGX["roughness"]
    jobs = [(name, "plain", name) for name in WORKLOADS] + [(name, name, "W2_sphere") for name in SHADED]
    for name, program, data in jobs:
        pos, tris, mvp, cull = work[data]
        prog = programs[program]
        prog["mvp"].write(np.ascontiguousarray(np.asarray(mvp, np.float64).T, np.float32).tobytes())
        vbo = peer.ctx.buffer(np.ascontiguousarray(pos, np.float32).tobytes())
        ibo = peer.ctx.buffer(np.ascontiguousarray(tris, np.uint32).tobytes())
        vao = peer.ctx.vertex_array(prog, [(vbo, "4f", "position")], ibo, index_element_size=4)

        def run():
            peer.color_fbo.use()
            peer.ctx.viewport = (0, 0, peer.width, peer.height)
            peer.ctx.clear(0, 0, 0, 0, depth=1.0)
            flags = moderngl.DEPTH_TEST
            if cull != "none":
                flags |= moderngl.CULL_FACE
                peer.ctx.front_face, peer.ctx.cull_face = "cw", cull  # the y mirror flips winding
            peer.ctx.enable_only(flags)
            peer.ctx.depth_func = "<"
            vao.render(moderngl.TRIANGLES)
            peer.finish()

        times[name] = best_of(run)
        vao.release()
        vbo.release()
        ibo.release()
    print(json.dumps({"renderer": peer.renderer, "times": times}))


def time_gfxcore(work: dict, threads: int) -> dict:
    import gfxcore as gc

    r = gc.Rasterizer(1920, 1080, threads=threads)
    times = {}
    for name, (pos, tris, mvp, cull) in work.items():
        idx = tris.astype(np.int32)

        def run():
            r.clear()
            r.draw(pos, idx, mvp=mvp, cull=cull, depth_test="less")

        times[name] = best_of(run)
    pos, tris, mvp, cull = work["W2_sphere"]
    idx = tris.astype(np.int32)
    attributes = np.ascontiguousarray(np.concatenate([pos[:, :3], pos[:, :3]], 1))
    for name in SHADED:
        if name == "W2_lambert":
            kw = dict(model="lambert", base_color=LAMBERT["base"],
                      lights=[{"type": "directional", "direction": LAMBERT["direction"]}])
        else:
            kw = dict(model="metal_rough", base_color=GGX["albedo"], metalness=GGX["metalness"],
                      roughness=GGX["roughness"], lights=[{"type": "point", "position": GGX["light"], "color": GGX["color"]}])

        def run_shaded():
            r.clear()
            r.draw(pos, idx, mvp=mvp, attributes=attributes, cull=cull)
            r.shade(normal=0, position=3, eye=GGX["eye"], transfer="gamma2.2", **kw)

        params = gc.ShadeParams(normal=0, position=3, eye=GGX["eye"], transfer="gamma2.2", **kw)

        def run_one_pass():
            r.clear()
            r.draw(pos, idx, mvp=mvp, attributes=attributes, cull=cull, shade=params)

        times[name] = best_of(run_shaded)
        times[f"{name}_one_pass"] = best_of(run_one_pass)
    return times


def default_binary() -> Path:
    return ROOT / "build" / "test" / "benchmarks" / "bench_raster"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("check")
    b = sub.add_parser("bench")
    b.add_argument("--bench-binary", type=Path, default=default_binary())
    b.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    b.add_argument("--rounds", type=int, default=1)
    b.add_argument("--results", type=Path, default=None)
    w = sub.add_parser("_llvmpipe_worker")
    w.add_argument("binary", type=Path)
    w.add_argument("threads", type=int)
    args = ap.parse_args()
    if args.cmd == "_llvmpipe_worker":  # no probe here: its context would fix the thread count
        _llvmpipe_worker(args.binary, args.threads)
        return 0
    if not llvmpipe.available():
        print("llvmpipe is not available (moderngl + Mesa EGL)", file=sys.stderr)
        return 2
    if args.cmd == "check":
        res = coverage_check()
        print(json.dumps(res, indent=2))
        return 0 if all(v["different"] == 0 for k, v in res.items() if k != "renderer") else 1
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    work = load_workloads(args.bench_binary)
    import gfxcore as gc

    isa = gc.active_isa()
    rows, out_results = [], []
    for t in args.threads:
        rounds = [(time_gfxcore(work, t), time_llvmpipe(args.bench_binary, t)) for _ in range(args.rounds)]
        for name in WORKLOADS + SHADED + list(ONE_PASS):
            ours = [o[name] for o, _ in rounds]
            theirs = [p["times"][ONE_PASS.get(name, name)] for _, p in rounds]
            ratios = [b / a for a, b in zip(ours, theirs)]
            triangles = len(work[name if name in work else "W2_sphere"][1])
            area = results.area_of("rasterizer", name)
            out_results += [
                results.result(area, name, "gfxcore", "triangles/s", t, [triangles / x for x in ours], isa=isa,
                               source="raster_llvmpipe.py"),
                results.result(area, name, "llvmpipe", "triangles/s", t, [triangles / x for x in theirs], isa=isa,
                               ratio=ratios, source="raster_llvmpipe.py", version=rounds[0][1]["renderer"]),
            ]
            rows.append({"workload": name, "threads": t, "gfxcore_ms": 1e3 * float(np.median(ours)),
                         "llvmpipe_ms": 1e3 * float(np.median(theirs)), "speedup": float(np.median(ratios)),
                         "speedup_min": min(ratios), "speedup_max": max(ratios), "rounds": args.rounds,
                         "renderer": rounds[0][1]["renderer"]})
    if args.results:
        results.write_results(args.results, out_results)
    spread = args.rounds > 1
    print(f"{'workload':<19} {'threads':>7} {'gfxcore ms':>11} {'llvmpipe ms':>12} {'llvmpipe/gfxcore':>17}"
          + (f" {'range':>14}" if spread else ""))
    for r in rows:
        print(f"{r['workload']:<19} {r['threads']:>7} {r['gfxcore_ms']:>11.1f} {r['llvmpipe_ms']:>12.1f} {r['speedup']:>16.2f}x"
              + (f" {r['speedup_min']:>6.2f}-{r['speedup_max']:.2f}x" if spread else ""))
    if spread:
        print(f"# medians over {args.rounds} rounds of both systems in turn")
    print(f"# {rows[0]['renderer']}; gfxcore ISA {isa}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
