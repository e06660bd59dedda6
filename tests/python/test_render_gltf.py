"""glTF sample models rendered as their READMEs describe (tests/data/gltf/<name>/README.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gfxcore as gc

DATA = Path(__file__).resolve().parents[1] / "data" / "gltf"
MODES = ("raster", "raytrace", "hybrid")
LIT = {"ambient": (0.3, 0.3, 0.3), "background": (0.2, 0.2, 0.25)}


def load(name: str) -> gc.RenderScene:
    path = next(p for p in sorted((DATA / name).glob("*/*")) if p.suffix in (".glb", ".gltf"))
    scene = gc.load_gltf(path)
    if not scene.lights:
        scene.add_light("directional", direction=(0.3, -0.5, -0.8), intensity=2.5)
    return scene


def front_camera(scene: gc.RenderScene, distance: float = 1.0) -> gc.Camera:
    """Looks at the scene's center along -z from `distance` times its width."""
    lo, hi = scene.bounds()
    c = 0.5 * (lo + hi)
    return gc.Camera.look_at(eye=(c[0], c[1], hi[2] + distance * (hi[0] - lo[0])), target=c, yfov=45)


def red_marks(img: np.ndarray) -> np.ndarray:
    a = img.astype(int)
    return (a[..., 0] > 150) & (a[..., 1] < 90) & (a[..., 2] < 90)


def green_marks(img: np.ndarray) -> np.ndarray:
    a = img.astype(int)
    return (a[..., 1] > 120) & (a[..., 0] < 110) & (a[..., 2] < 110)


@pytest.mark.parametrize("mode", MODES)
def test_negative_scale_culls_and_lights_mirrored_meshes_correctly(mode):
    # README: with the determinant's winding rule applied, the front and back columns of
    # both rows show green check marks and no red X; mirrored spheres are lit like the
    # others.
    scene = load("NegativeScaleTest")
    frame = gc.Renderer(scene).render(gc.default_camera(scene), width=480, height=270, mode=mode, **LIT)
    assert red_marks(frame.color).sum() == 0
    assert green_marks(frame.color).sum() > 100
    names = [inst["name"] for inst in scene.instances]
    for plus, minus in (("NotShiny1", "NotShinyMinus1"), ("Dark1", "DarkMinus1"), ("Shiny1", "ShinyMinus1")):
        # Medians: a smooth sphere's highlight covers a pixel center or not by chance.
        a = np.median(frame.hdr[frame.instance == names.index(plus)], axis=0)
        b = np.median(frame.hdr[frame.instance == names.index(minus)], axis=0)
        np.testing.assert_allclose(a, b, rtol=0.1, atol=2e-3, err_msg=f"{plus} vs {minus}")


@pytest.mark.parametrize("mode", ["raytrace", "hybrid"])
def test_alpha_blend_and_mask_modes(mode):
    # README: OPAQUE ignores alpha, BLEND blends the red X away, MASK cuts at 0.25, the
    # default 0.5 and 0.75: green marks everywhere, no red X.
    scene = load("AlphaBlendModeTest")
    frame = gc.Renderer(scene).render(front_camera(scene, 0.9), width=960, height=540, mode=mode, **LIT)
    assert red_marks(frame.color).sum() == 0
    assert green_marks(frame.color).sum() > 100


def test_raster_mode_draws_alpha_as_opaque():
    # The documented limitation of mode="raster" (no alpha test in the rasterizer): the
    # BLEND box's red X shows.
    scene = load("AlphaBlendModeTest")
    frame = gc.Renderer(scene).render(front_camera(scene, 0.9), width=960, height=540, mode="raster", **LIT)
    assert red_marks(frame.color).sum() > 0


@pytest.mark.parametrize("mode", MODES)
def test_texture_coordinates_put_the_top_left_of_the_image_at_the_top_left(mode):
    # README: the quad textured with uv in [0, 0.4]^2 shows the image's top-left part; the
    # texture colors the four quadrants yellow, orange, blue and green.
    scene = load("TextureCoordinateTest")
    frame = gc.Renderer(scene).render(gc.default_camera(scene), width=480, height=270, mode=mode, **LIT)
    a = frame.color.astype(int)
    h, w = a.shape[:2]
    top_left, top_right = a[int(h * 0.3), int(w * 0.38)], a[int(h * 0.3), int(w * 0.62)]
    bottom_left, bottom_right = a[int(h * 0.7), int(w * 0.38)], a[int(h * 0.7), int(w * 0.62)]
    assert top_left[0] > 120 and top_left[1] > 120 and top_left[2] < 60  # yellow
    assert top_right[0] > 120 and 40 < top_right[1] < 120 and top_right[2] < 60  # orange
    assert bottom_left[2] > 120 and bottom_left[0] < 60  # blue
    assert bottom_right[1] > 120 and bottom_right[0] < 60 and bottom_right[2] < 60  # green


def test_gpu_instancing_draws_every_instance():
    # README: 125 instances of one cube in a 5 x 5 x 5 arrangement (EXT_mesh_gpu_instancing).
    scene = load("SimpleInstancing")
    assert len(scene.instances) == 125 and len(scene.meshes) == 1
    frame = gc.Renderer(scene).render(gc.default_camera(scene), width=320, height=240, mode="raytrace", **LIT)
    seen = np.unique(frame.instance[frame.instance >= 0])
    assert len(seen) >= 60  # the front faces of the arrangement; the rest is hidden behind
    raster = gc.Renderer(scene).render(gc.default_camera(scene), width=320, height=240, mode="raster", **LIT)
    assert np.array_equal(np.unique(raster.instance[raster.instance >= 0]), seen)


def test_non_indexed_and_indexed_triangles_render_alike():
    a, b = load("Triangle"), load("TriangleWithoutIndices")
    cam = gc.default_camera(a)
    fa = gc.Renderer(a).render(cam, width=64, height=64, mode="hybrid", **LIT)
    fb = gc.Renderer(b).render(cam, width=64, height=64, mode="hybrid", **LIT)
    assert (fa.instance >= 0).sum() > 500
    assert np.array_equal(fa.color, fb.color)


def test_the_large_sample_renders_in_every_mode():
    scene = load("MetalRoughSpheresNoTextures")
    assert scene.triangle_count() > 1_000_000
    renderer = gc.Renderer(scene)
    cam = gc.default_camera(scene)
    frames = {mode: renderer.render(cam, width=128, height=72, mode=mode, **LIT) for mode in MODES}
    for frame in frames.values():
        assert np.isfinite(frame.hdr).all() and frame.color.std() > 10
    assert np.array_equal(frames["raster"].instance, frames["hybrid"].instance)


@pytest.mark.parametrize("mode", MODES)
def test_texture_settings_match_the_sample_column(mode):
    # README: each row's "Test" cell (wrap modes per axis, single- and double-sided) must
    # look like its "Sample pass" cell; a failing setting shows a red X instead. (The ray
    # traced modes also shade the single-sided cell's check darker: the culled quad in front
    # of it still casts a shadow, as all geometry does; hence a test of hue, not brightness.)
    scene = load("TextureSettingsTest")
    frame = gc.Renderer(scene).render(gc.default_camera(scene), width=640, height=480, mode=mode, **LIT)
    img = frame.color
    assert red_marks(img).sum() == 0
    a = img.astype(int)
    green = (a[..., 1] > 60) & (a[..., 1] > 1.4 * a[..., 0]) & (a[..., 1] > 1.4 * a[..., 2])
    rows = [143, 175, 207, 239, 269, 299, 328, 356]
    for y in rows:
        test = green[y - 10:y + 10, 325:345].mean()
        sample = green[y - 10:y + 10, 391:411].mean()
        assert test > 0.15 and abs(test - sample) < 0.15, f"row at y={y}: {test:.2f} vs {sample:.2f}"
