"""gfxcore: a CPU graphics core.

Transforms follow OpenGL's conventions: right-handed world, camera looking down -z,
clip space -w <= x, y, z <= w, stored depth (z_ndc + 1) / 2. Matrices are (4, 4)
float64 NumPy arrays, row-major, acting on column vectors: clip = P @ V @ M @ p.
Screen space has its origin at the top-left corner with y pointing down.
"""

from __future__ import annotations

import os as _os
import typing as _typing

from ._core import (
    MAX_FRAMEBUFFER_SIZE,
    MAX_THREADS,
    Camera,
    Frame,
    Hits,
    Rasterizer,
    Renderer,
    RenderScene,
    Scene,
    ShadeParams,
    Texture,
    __version__,
    active_isa,
    build_info,
    default_camera,
    embree_runtime_version,
    frustum,
    intersect_triangle,
    look_at,
    orthographic,
    perspective,
    project,
    rotate,
    scale,
    set_max_isa,
    shading,
    supported_isa,
    translate,
)
from ._render import render

__all__ = [
    "MAX_FRAMEBUFFER_SIZE",
    "MAX_THREADS",
    "Camera",
    "Frame",
    "Hits",
    "Rasterizer",
    "RenderScene",
    "Renderer",
    "Scene",
    "ShadeParams",
    "Texture",
    "__version__",
    "active_isa",
    "build_info",
    "check_image_output",
    "cmake_dir",
    "default_camera",
    "default_scene",
    "embree_runtime_version",
    "frustum",
    "intersect_triangle",
    "load_gltf",
    "look_at",
    "orthographic",
    "perspective",
    "project",
    "read_image",
    "render",
    "rotate",
    "scale",
    "set_max_isa",
    "shading",
    "supported_isa",
    "translate",
    "write_image",
]


def read_image(path: "str | _os.PathLike[str]") -> _typing.Any:
    """Reads an image file through OpenImageIO: (H, W, C) uint8 for 8-bit files (values as
    stored, e.g. sRGB-encoded), float32 otherwise. Raises OSError naming the file."""
    from ._files import read_image as _read

    return _read(_os.fspath(path))


def write_image(path: "str | _os.PathLike[str]", array: _typing.Any) -> None:
    """Writes an (H, W, C) or (H, W) uint8 or float32 array; the format follows the file
    extension (float32 is clamped and rounded for PNG/JPEG, kept for EXR/HDR). The file is
    written next to the path and renamed into place, so the path never holds a partial
    file. Raises OSError naming the file on failure (a full disk included)."""
    from ._files import write_image as _write

    _write(_os.fspath(path), array)


def check_image_output(path: "str | _os.PathLike[str]") -> None:
    """Raises the OSError write_image would raise for the path alone (no writer for the
    extension, the folder missing or not writable, the path a folder), without writing."""
    from ._files import check_image_output as _check

    _check(_os.fspath(path))


def load_gltf(
    path: "str | _os.PathLike[str]", allow_paths: "_typing.Iterable[str | _os.PathLike[str]]" = ()
) -> RenderScene:
    """Loads a glTF 2.0 file (.gltf with its .bin and images, embedded data URIs, or .glb)
    into a RenderScene: meshes, metallic-roughness materials, textures, the node hierarchy as
    instances, KHR_lights_punctual lights and cameras. Buffer and image files must lie inside
    the model's folder (after percent-decoding, normalization and symlink resolution) or one
    of `allow_paths` (existing folders). Raises OSError for a file that is missing, outside
    those folders, not a regular file or too large, and ValueError naming the file and the
    problem for a malformed or unsupported one."""
    from ._files import load_gltf as _load

    # One path given alone would be iterated character by character, allowing "/".
    if isinstance(allow_paths, (str, bytes, _os.PathLike)):
        raise TypeError("load_gltf(): allow_paths must be a list of folders, not one path")
    return _typing.cast(RenderScene, _load(_os.fspath(path), [_os.fspath(p) for p in allow_paths]))


def default_scene() -> tuple[RenderScene, Camera]:
    """The bundled scene `gfxcore render` draws without arguments, and its camera: the
    Damaged Helmet and Spot on a checkered floor, a mirror, a glass sphere and two lights."""
    from ._scenes import default_scene as _default

    return _default()


def cmake_dir() -> str:
    """Folder holding gfxcoreConfig.cmake of this installation, for C++ projects:
    cmake -Dgfxcore_DIR=$(python -c 'import gfxcore; print(gfxcore.cmake_dir())')."""
    return _os.path.join(_os.path.dirname(__file__), "cmake", "gfxcore")
