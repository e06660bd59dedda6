"""The main job for now: the bundled Spot mesh drawn by gfxcore.Rasterizer.

Per-vertex normals go in as attributes; the visibility buffer returns them interpolated
perspective-correctly at every pixel, and the image is a plain n.l preview (the shading
module will replace it). Written as a binary PGM.
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import numpy as np

from . import _core


def spot_path() -> Path:
    return Path(str(resources.files("gfxcore") / "data" / "spot" / "spot_triangulated.obj"))


def load_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 3) float32 and triangle indices (M, 3) int32 of an OBJ (polygons fanned)."""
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


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals, (N, 3) float32."""
    a, b, c = (v[f[:, k]].astype(np.float64) for k in range(3))
    fn = np.cross(b - a, c - a)
    n = np.zeros((len(v), 3))
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    return n.astype(np.float32)


def write_pgm(path: Path, image: np.ndarray) -> None:
    data = np.ascontiguousarray(image, dtype=np.uint8)
    with open(path, "wb") as f:
        f.write(f"P5 {data.shape[1]} {data.shape[0]} 255\n".encode())
        f.write(data.tobytes())


def run(out: Path, width: int, height: int, threads: int = 0) -> dict[str, float]:
    v, f = load_obj(spot_path())
    normals = vertex_normals(v, f)
    center = 0.5 * (v.min(axis=0) + v.max(axis=0))
    radius = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) * 0.5
    eye = center + radius * 2.4 * np.array([-0.55, 0.35, -0.75]) / np.linalg.norm([-0.55, 0.35, -0.75])
    mvp = _core.perspective(40.0, width / height, 0.1 * radius, 10.0 * radius) @ _core.look_at(eye, center, [0.0, 1.0, 0.0])
    r = _core.Rasterizer(width, height, threads)
    t0 = time.perf_counter()
    stats = r.draw(v, f, mvp=mvp, attributes=normals, cull="back")
    dt = time.perf_counter() - t0
    covered = r.triangle_id >= 0
    n = r.attributes[covered]
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    light = np.array([-0.4, 0.8, -0.45]) / np.linalg.norm([-0.4, 0.8, -0.45])
    image = np.zeros((height, width), np.uint8)
    image[covered] = (255 * (0.12 + 0.88 * np.clip(n @ light, 0, 1))).astype(np.uint8)
    write_pgm(out, image)
    return {"triangles": float(len(f)), "seconds": dt, "triangles_per_second": len(f) / dt,
            "fragments": float(stats["fragments"]), "coverage": float(covered.mean())}
