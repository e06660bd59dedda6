"""The main job for now: a point-sampled depth render of the bundled Spot mesh.

Every triangle is sampled with random barycentric points, the points are projected by
gfxcore.project (the library's vertex stage), and the nearest sample per pixel is kept
(a z-buffer in NumPy). The image is written as a binary PGM: near is bright.
"""

from __future__ import annotations

import math
import time
from importlib import resources
from pathlib import Path

import numpy as np

from . import _core


def spot_path() -> Path:
    return Path(str(resources.files("gfxcore") / "data" / "spot" / "spot_triangulated.obj"))


def load_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 3) float32 and triangle indices (M, 3) int32 of a triangulated OBJ."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("v "):
                verts.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    return np.asarray(verts, np.float32), np.asarray(faces, np.int32)


def sample_surface(v: np.ndarray, f: np.ndarray, count: int, seed: int = 1) -> np.ndarray:
    """`count` points uniformly distributed over the surface, (count, 3) float32."""
    rng = np.random.default_rng(seed)
    a, b, c = (v[f[:, k]].astype(np.float64) for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    tri = rng.choice(len(f), size=count, p=area / area.sum())
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    w0, w1, w2 = 1 - s, s * (1 - r2), s * r2
    pts = w0[:, None] * a[tri] + w1[:, None] * b[tri] + w2[:, None] * c[tri]
    return np.ascontiguousarray(pts, dtype=np.float32)


def render_depth(points: np.ndarray, mvp: np.ndarray, width: int, height: int) -> tuple[np.ndarray, float]:
    """Nearest stored depth per pixel (inf where empty) and the projection time in s."""
    t0 = time.perf_counter()
    screen = _core.project(points, mvp, width, height)
    dt = time.perf_counter() - t0
    x, y, d = screen[:, 0], screen[:, 1], screen[:, 2]
    ok = np.isfinite(d) & (x >= 0) & (x < width) & (y >= 0) & (y < height) & (d >= 0) & (d <= 1)
    px = x[ok].astype(np.int64) + width * y[ok].astype(np.int64)
    depth = np.full(width * height, np.inf, np.float32)
    np.minimum.at(depth, px, d[ok])
    return depth.reshape(height, width), dt


def write_pgm(path: Path, image: np.ndarray) -> None:
    data = np.ascontiguousarray(image, dtype=np.uint8)
    with open(path, "wb") as f:
        f.write(f"P5 {data.shape[1]} {data.shape[0]} 255\n".encode())
        f.write(data.tobytes())


def run(out: Path, width: int, height: int, samples: int) -> dict[str, float]:
    v, f = load_obj(spot_path())
    pts = sample_surface(v, f, samples)
    center = 0.5 * (v.min(axis=0) + v.max(axis=0))
    radius = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) * 0.5
    eye = center + radius * 2.6 * np.array([-math.sin(0.6), 0.35, -math.cos(0.6)])
    view = _core.look_at(eye, center, [0.0, 1.0, 0.0])
    proj = _core.perspective(40.0, width / height, 0.1 * radius, 10.0 * radius)
    depth, dt = render_depth(pts, proj @ view, width, height)
    hit = np.isfinite(depth)
    image = np.zeros(depth.shape, np.uint8)
    if hit.any():
        lo, hi = float(depth[hit].min()), float(depth[hit].max())
        image[hit] = (255 * (1.0 - 0.8 * (depth[hit] - lo) / max(hi - lo, 1e-12))).astype(np.uint8)
    write_pgm(out, image)
    return {"points": float(len(pts)), "seconds": dt, "points_per_second": len(pts) / dt,
            "coverage": float(hit.mean())}
