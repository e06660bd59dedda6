"""The main job for now: the bundled Spot mesh, textured and lit, rasterized by
gfxcore.Rasterizer and shaded by its shading pass (Cook-Torrance, one point light and a
directional fill), written through OpenImageIO.
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import numpy as np

from . import _core


def data_path(*parts: str) -> Path:
    return Path(str(resources.files("gfxcore").joinpath("data", *parts)))


def load_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Positions (N, 3) float32, triangles (M, 3) int32 and texture coordinates (N, 2)
    float32 (or None) of an OBJ. Corners with different position/uv pairs become separate
    vertices; polygons are fanned; uv is flipped to gfxcore's convention (v = 0 at the
    image's first row)."""
    pos: list[list[float]] = []
    tex: list[list[float]] = []
    corners: dict[tuple[int, int], int] = {}
    out_p: list[list[float]] = []
    out_t: list[list[float]] = []
    faces: list[list[int]] = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("v "):
                pos.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("vt "):
                tex.append([float(x) for x in line.split()[1:3]])
            elif line.startswith("f "):
                ids = []
                for tok in line.split()[1:]:
                    parts = tok.split("/")
                    vi = int(parts[0])
                    vi = vi - 1 if vi > 0 else len(pos) + vi
                    ti = int(parts[1]) if len(parts) > 1 and parts[1] else 0
                    ti = ti - 1 if ti > 0 else (len(tex) + ti if ti < 0 else -1)
                    key = (vi, ti)
                    if key not in corners:
                        corners[key] = len(out_p)
                        out_p.append(pos[vi])
                        out_t.append([tex[ti][0], 1.0 - tex[ti][1]] if ti >= 0 else [0.0, 0.0])
                    ids.append(corners[key])
                faces.extend([ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1))
    uv = np.asarray(out_t, np.float32) if tex else None
    return np.asarray(out_p, np.float32), np.asarray(faces, np.int32), uv


def spot_path() -> Path:
    return data_path("spot", "spot_triangulated.obj")


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals, (N, 3) float32, shared by vertices at the same
    position (so uv seams do not show in the shading)."""
    _, weld = np.unique(v, axis=0, return_inverse=True)
    weld = weld.ravel()
    a, b, c = (v[f[:, k]].astype(np.float64) for k in range(3))
    fn = np.cross(b - a, c - a)
    n = np.zeros((weld.max() + 1, 3))
    for k in range(3):
        np.add.at(n, weld[f[:, k]], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    return n[weld].astype(np.float32)


def run(out: Path, width: int, height: int, threads: int = 0) -> dict[str, float]:
    v, f, uv = load_obj(spot_path())
    assert uv is not None
    normals = vertex_normals(v, f)
    texture = _core.Texture(np.ascontiguousarray(_read_png(data_path("spot", "spot_texture.png"))))
    center = 0.5 * (v.min(axis=0) + v.max(axis=0))
    radius = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) * 0.5
    direction = np.array([-0.55, 0.35, -0.75]) / np.linalg.norm([-0.55, 0.35, -0.75])
    eye = center + radius * 2.4 * direction
    mvp = _core.perspective(40.0, width / height, 0.1 * radius, 10.0 * radius) @ _core.look_at(eye, center, [0.0, 1.0, 0.0])
    r = _core.Rasterizer(width, height, threads)
    attributes = np.ascontiguousarray(np.concatenate([normals, v, uv], axis=1))
    t0 = time.perf_counter()
    stats = r.draw(v, f, mvp=mvp, attributes=attributes, cull="back")
    t1 = time.perf_counter()
    lights = [{"type": "point", "position": eye + radius * np.array([2.0, 3.0, 1.0]), "color": (3.2, 3.0, 2.8)},
              {"type": "directional", "direction": (0.6, -0.3, 0.7), "color": (0.5, 0.55, 0.7)}]
    r.shade(normal=0, position=3, uv=6, eye=eye, lights=lights, base_color_texture=texture, base_color=(1, 1, 1),
            roughness=0.55, ambient=(0.08, 0.08, 0.1), background=(0.02, 0.02, 0.03))
    t2 = time.perf_counter()
    from . import write_image

    write_image(out, np.ascontiguousarray(r.color[:, :, :3]))  # RGB: the background shows
    covered = r.triangle_id >= 0
    return {"triangles": float(len(f)), "draw_seconds": t1 - t0, "shade_seconds": t2 - t1,
            "triangles_per_second": len(f) / (t1 - t0), "fragments": float(stats["fragments"]),
            "coverage": float(covered.mean())}


def _read_png(path: Path) -> np.ndarray:
    from . import read_image

    return read_image(path)
