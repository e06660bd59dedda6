"""The default scene of `gfxcore render`, built from package data with the RenderScene API:
the Damaged Helmet (glTF, textured metallic-roughness PBR) and Keenan Crane's Spot on a
checkered floor, a mirror behind them, a glass sphere, a point light and a directional light.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from . import _core


def data_path(*parts: str) -> Path:
    return Path(str(resources.files("gfxcore").joinpath("data", *parts)))


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit geodesic sphere: vertices (N, 3) float64 (also its normals) and counter-clockwise
    (outward) triangles (M, 3) int32, 20 * 4^subdivisions of them, every edge shared by two
    triangles through shared vertex indices (closed)."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, np.float64) / np.linalg.norm(p) for p in v]
    faces = f
    for _ in range(subdivisions):
        midpoint: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in midpoint:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                midpoint[key] = len(verts) - 1
            return midpoint[key]

        new_faces = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    return np.asarray(verts, np.float64), np.asarray(faces, np.int32)


def quad(width: float, height: float, uv_repeat: float = 1.0) -> dict[str, np.ndarray]:
    """A width x height rectangle in the xy plane facing +z, centered at the origin."""
    w, h = width / 2.0, height / 2.0
    positions = np.array([[-w, -h, 0], [w, -h, 0], [w, h, 0], [-w, h, 0]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32) * np.float32(uv_repeat)
    normals = np.tile(np.array([[0, 0, 1]], np.float32), (4, 1))
    return {"positions": positions, "triangles": np.array([[0, 1, 2], [0, 2, 3]], np.int32), "normals": normals,
            "uv0": uv}


def checker(size: int = 256, squares: int = 8) -> np.ndarray:
    """An sRGB-encoded (size, size, 3) uint8 checkerboard of two warm greys."""
    i = np.arange(size) * squares // size
    board = (i[:, None] + i[None, :]) % 2
    light, dark = np.array([205, 200, 190], np.uint8), np.array([70, 68, 66], np.uint8)
    return np.where(board[:, :, None] == 1, light, dark).astype(np.uint8)


def _spot(scene: _core.RenderScene, transform: np.ndarray) -> None:
    from . import _demo, read_image

    v, f, uv = _demo.load_obj(_demo.spot_path())
    normals = _demo.vertex_normals(v, f)
    texture = _core.Texture(np.ascontiguousarray(read_image(data_path("spot", "spot_texture.png"))), srgb=True)
    tex = scene.add_texture(texture, name="spot_texture")
    mat = scene.add_material(name="spot", base_color_texture=tex, metallic=0.0, roughness=0.45)
    mesh = scene.add_mesh(v, f, normals=normals, uv0=uv, material=mat, name="spot")
    lo, hi = v.min(axis=0), v.max(axis=0)  # stand it on its feet at the origin
    scene.add_instance(mesh, transform @ _core.translate(-0.5 * (lo[0] + hi[0]), -lo[1], -0.5 * (lo[2] + hi[2])),
                       name="spot")


def _helmet(scene: _core.RenderScene, transform: np.ndarray) -> bool:
    path = data_path("DamagedHelmet", "DamagedHelmet.glb")
    if not path.exists():
        return False
    from . import load_gltf

    helmet = load_gltf(path)
    lo, hi = helmet.bounds()  # centered, resting on the floor
    scene.append(helmet, transform @ _core.translate(-0.5 * (lo[0] + hi[0]), -lo[1], -0.5 * (lo[2] + hi[2])))
    return True


# Radiance of rays that leave the default scene: a pale evening sky.
BACKGROUND = (0.32, 0.36, 0.44)


def default_scene() -> tuple[_core.RenderScene, _core.Camera]:
    """The scene `gfxcore render` draws without arguments, and its camera."""
    s = _core.RenderScene()
    # Floor: a large checkered plane (y = 0), slightly glossy.
    floor_tex = s.add_texture(_core.Texture(checker(), wrap="repeat", srgb=True), name="checker")
    floor_mat = s.add_material(name="floor", base_color_texture=floor_tex, roughness=0.6)
    q = quad(14.0, 14.0, uv_repeat=7.0)
    floor = s.add_mesh(q["positions"], q["triangles"], normals=q["normals"], uv0=q["uv0"], material=floor_mat,
                       name="floor")
    s.add_instance(floor, _core.rotate(-90.0, (1.0, 0.0, 0.0)), name="floor")
    # Mirror: a smooth metal panel behind the objects, turned slightly toward the camera.
    mirror_mat = s.add_material(name="mirror", base_color=(0.95, 0.95, 0.95, 1.0), metallic=1.0, roughness=0.0)
    q = quad(4.2, 2.6)
    mirror = s.add_mesh(q["positions"], q["triangles"], normals=q["normals"], uv0=q["uv0"], material=mirror_mat,
                        name="mirror")
    s.add_instance(mirror, _core.translate(-0.3, 1.45, -1.9) @ _core.rotate(18.0, (0.0, 1.0, 0.0)), name="mirror")
    frame_mat = s.add_material(name="mirror frame", base_color=(0.12, 0.1, 0.09, 1.0), roughness=0.5)
    q = quad(4.5, 2.9)
    frame = s.add_mesh(q["positions"], q["triangles"], normals=q["normals"], material=frame_mat, name="frame")
    s.add_instance(frame, _core.translate(-0.3, 1.45, -1.9) @ _core.rotate(18.0, (0.0, 1.0, 0.0))
                   @ _core.translate(0.0, 0.0, -0.01), name="mirror frame")
    # Glass sphere.
    v64, f = icosphere(5)
    v = v64.astype(np.float32)
    glass_mat = s.add_material(name="glass", base_color=(1.0, 1.0, 1.0, 1.0), roughness=0.0, transmission=1.0,
                               ior=1.5)
    glass = s.add_mesh(v, f, normals=v, material=glass_mat, name="glass sphere")
    s.add_instance(glass, _core.translate(1.45, 0.55, 0.7) @ _core.scale(0.55, 0.55, 0.55), name="glass sphere")
    # The textured PBR objects.
    if _helmet(s, _core.translate(0.05, 0.0, -0.2) @ _core.scale(0.9, 0.9, 0.9)):
        spot_at = _core.translate(-1.75, 0.0, 0.55) @ _core.rotate(240.0, (0.0, 1.0, 0.0))
    else:
        spot_at = _core.translate(0.0, 0.0, 0.0) @ _core.rotate(240.0, (0.0, 1.0, 0.0))
    _spot(s, spot_at)
    # Lights: a warm point light above right, a cool directional fill from the left.
    s.add_light("point", position=(2.8, 4.2, 3.2), color=(1.0, 0.92, 0.82), intensity=48.0, name="key")
    s.add_light("directional", direction=(0.55, -0.6, -0.45), color=(0.75, 0.85, 1.0), intensity=1.1, name="fill")
    camera = _core.Camera.look_at(eye=(0.4, 1.75, 5.2), target=(0.0, 0.85, 0.0), yfov=38.0, znear=0.05)
    s.add_camera(camera)
    return s, camera
