"""gfxcore.render: one call from a RenderScene to an image."""

from __future__ import annotations

import typing

from . import _core


def resolve_camera(scene: _core.RenderScene, camera: _core.Camera | int | None) -> _core.Camera:
    """camera: a Camera, the index of one of the scene's cameras, or None (the scene's first
    camera if it has one, else gfxcore.default_camera(scene))."""
    if isinstance(camera, _core.Camera):
        return camera
    cameras = scene.cameras
    if camera is None:
        return cameras[0] if cameras else _core.default_camera(scene)
    if isinstance(camera, bool) or not isinstance(camera, int):
        raise TypeError(f"render(): camera must be a gfxcore.Camera, a camera index or None (got {type(camera).__name__})")
    if not 0 <= camera < len(cameras):
        has = {0: "no camera", 1: "1 camera"}.get(len(cameras), f"{len(cameras)} cameras")
        raise IndexError(f"render(): the scene has {has}; there is no camera {camera}")
    return cameras[camera]


def render(
    scene: _core.RenderScene,
    camera: _core.Camera | int | None = None,
    *,
    width: int = 1280,
    height: int = 720,
    mode: str = "hybrid",
    backend: str = "native",
    threads: int = 0,
    stats: dict[str, typing.Any] | None = None,
    **options: typing.Any,
) -> typing.Any:
    """Renders `scene` and returns the (H, W, 3) uint8 sRGB image (write it with
    gfxcore.write_image).

    mode: 'raster' (the visibility buffer and the shading pass, no rays), 'raytrace'
    (Whitted: shadows, mirror reflections, refraction) or 'hybrid' (rasterized primary
    visibility, everything else ray traced). backend: 'native' or 'embree'. camera: see
    resolve_camera. options go to Renderer.render (max_depth, shadows, anisotropy,
    background, ambient, exposure, tone_map, transfer, progress). When `stats` is a dict it
    receives the frame's statistics and the acceleration structure's build time. To render
    several frames of one scene, build a gfxcore.Renderer once instead.
    """
    renderer = _core.Renderer(scene, backend=backend, threads=threads)
    frame = renderer.render(resolve_camera(scene, camera), width=width, height=height, mode=mode, **options)
    if stats is not None:
        stats.update(frame.stats)
        stats["build_seconds"] = renderer.build_seconds
        stats["triangles"] = renderer.triangle_count
        stats["backend"] = renderer.backend
        stats["threads"] = renderer.threads
    return frame.color
