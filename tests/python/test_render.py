"""The renderers (gfxcore.render, gfxcore.Renderer): each mode on the default scene, the
agreement between modes, and Whitted's light transport against closed-form values."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import gfxcore as gc

W, H = 160, 90


@pytest.fixture(scope="module")
def default():
    scene, camera = gc.default_scene()
    return scene, camera, gc.Renderer(scene)


def interior(ids: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood sees one surface (away from triangle edges)."""
    ok = np.ones(ids.shape, bool)
    padded = np.pad(ids, 1, mode="edge")
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            ok &= padded[dy:dy + ids.shape[0], dx:dx + ids.shape[1]] == ids
    return ok


@pytest.mark.parametrize("mode", ["raster", "raytrace", "hybrid"])
def test_each_mode_renders_the_default_scene(default, mode):
    scene, camera, renderer = default
    frame = renderer.render(camera, width=W, height=H, mode=mode)
    assert frame.color.shape == (H, W, 3) and frame.color.dtype == np.uint8
    assert frame.hdr.shape == (H, W, 3) and frame.hdr.dtype == np.float32
    assert np.isfinite(frame.hdr).all()
    covered = frame.instance >= 0
    assert 0.5 < covered.mean() < 1.0  # floor, objects and some sky
    assert frame.color.std() > 20  # not blank: lit, textured, shadowed
    for inst in range(len(scene.instances)):
        assert (frame.instance == inst).any(), f"instance {inst} ({scene.instances[inst]['name']}) not visible"
    stats = frame.stats
    assert stats["pixels_covered"] == covered.sum()
    if mode == "raster":
        assert stats["rays"] == 0 and stats["triangles_drawn"] == scene.triangle_count()
    else:
        assert stats["shadow_rays"] > 0 and stats["secondary_rays"] > 0


def test_hybrid_and_raytrace_agree_on_primary_visibility(default):
    _, camera, renderer = default
    hy = renderer.render(camera, width=320, height=180, mode="hybrid")
    rt = renderer.render(camera, width=320, height=180, mode="raytrace")
    key_hy = hy.instance.astype(np.int64) << 32 | hy.triangle.astype(np.int64) & 0xFFFFFFFF
    key_rt = rt.instance.astype(np.int64) << 32 | rt.triangle.astype(np.int64) & 0xFFFFFFFF
    away = interior(key_hy) & interior(key_rt)
    assert away.mean() > 0.5
    assert np.array_equal(key_hy[away], key_rt[away])
    # Same hits, same shading: the images agree there too (float reconstruction differs
    # only in the last bits of barycentrics).
    diff = np.abs(hy.hdr - rt.hdr).max(axis=2)[away]
    assert np.quantile(diff, 0.999) < 1e-3
    # And overall only edge pixels differ.
    assert (key_hy != key_rt).mean() < 0.01


def test_raster_and_hybrid_share_the_visibility_buffer(default):
    _, camera, renderer = default
    ra = renderer.render(camera, width=W, height=H, mode="raster")
    hy = renderer.render(camera, width=W, height=H, mode="hybrid")
    assert np.array_equal(ra.instance, hy.instance) and np.array_equal(ra.triangle, hy.triangle)


def test_threads_do_not_change_the_image(default):
    scene, camera, _ = default
    a = gc.Renderer(scene, threads=1).render(camera, width=W, height=H, mode="raytrace")
    b = gc.Renderer(scene, threads=2).render(camera, width=W, height=H, mode="raytrace")
    assert np.array_equal(a.hdr, b.hdr) and np.array_equal(a.color, b.color)


@pytest.mark.skipif(not gc.build_info()["embree"], reason="built without Embree")
def test_embree_backend_renders_the_same_scene(default):
    scene, camera, renderer = default
    native = renderer.render(camera, width=W, height=H, mode="raytrace")
    embree = gc.Renderer(scene, backend="embree").render(camera, width=W, height=H, mode="raytrace")
    assert (native.instance == embree.instance).mean() > 0.999
    assert np.abs(native.color.astype(int) - embree.color.astype(int)).max(axis=2).mean() < 0.5


def test_supersampling_averages_a_finer_frame(default):
    _, camera, renderer = default
    fine = renderer.render(camera, width=2 * W, height=2 * H, mode="hybrid")
    aa = renderer.render(camera, width=W, height=H, mode="hybrid", supersample=2)
    boxed = fine.hdr.reshape(H, 2, W, 2, 3).sum(axis=(1, 3), dtype=np.float32) * np.float32(0.25)
    np.testing.assert_allclose(aa.hdr, boxed, rtol=1e-6, atol=1e-7)
    assert np.array_equal(aa.instance, fine.instance[1::2, 1::2])
    with pytest.raises(ValueError, match="supersample"):
        renderer.render(camera, width=8, height=8, supersample=5)


def test_render_function_and_stats(default):
    scene, camera, _ = default
    stats: dict = {}
    img = gc.render(scene, width=64, height=36, mode="hybrid", stats=stats)  # the scene's own camera
    assert img.shape == (36, 64, 3)
    assert stats["backend"] == "native" and stats["triangles"] == scene.triangle_count()
    assert stats["build_seconds"] > 0 and stats["seconds"] > 0
    with pytest.raises(IndexError):
        gc.render(scene, camera=5, width=8, height=8)
    with pytest.raises(TypeError):
        gc.render(scene, camera="front", width=8, height=8)


# ---------------------------------------------------------------------------------------
# Whitted light transport on tiny scenes with closed-form answers.

def plane(scene: gc.RenderScene, material: int, transform, size: float = 2.0) -> int:
    h = size / 2
    p = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]], np.float32)
    n = np.tile(np.array([[0, 0, 1]], np.float32), (4, 1))
    m = scene.add_mesh(p, np.array([[0, 1, 2], [0, 2, 3]], np.int32), normals=n, material=material)
    return scene.add_instance(m, transform)


def box(scene: gc.RenderScene, material: int, transform) -> int:
    """A closed unit cube [-0.5, 0.5]^3 with outward, counter-clockwise faces."""
    p = np.array([[x, y, z] for z in (-0.5, 0.5) for y in (-0.5, 0.5) for x in (-0.5, 0.5)], np.float32)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], np.int32)
    m = scene.add_mesh(p, tris, material=material)
    return scene.add_instance(m, transform)


def emitter(scene: gc.RenderScene, radiance) -> int:
    return scene.add_material(base_color=(0, 0, 0, 1), emissive=radiance, roughness=1.0)


def front_camera(z: float = 3.0, yfov: float = 20.0) -> gc.Camera:
    return gc.Camera.look_at(eye=(0.0, 0.0, z), target=(0.0, 0.0, 0.0), yfov=yfov, znear=0.01)


def center(frame) -> np.ndarray:
    return frame.hdr[frame.height // 2, frame.width // 2]


NO_AMBIENT = {"ambient": (0, 0, 0), "background": (0, 0, 0), "tone_map": "none"}


def test_a_mirror_reflects_what_is_behind_the_camera_exactly():
    s = gc.RenderScene()
    mirror = s.add_material(base_color=(1, 1, 1, 1), metallic=1.0, roughness=0.0)
    plane(s, mirror, np.eye(4))
    plane(s, emitter(s, (0.25, 0.5, 0.75)), gc.translate(0, 0, 6) @ gc.rotate(180, (0, 1, 0)), size=20)
    frame = gc.Renderer(s).render(front_camera(), width=9, height=9, mode="raytrace", **NO_AMBIENT)
    # F0 = base color = 1 for a white metal: the reflection is the emitter's radiance.
    np.testing.assert_allclose(center(frame), [0.25, 0.5, 0.75], rtol=1e-6)
    # Without rays (raster) the mirror shows the background (here 0) instead.
    raster = gc.Renderer(s).render(front_camera(), width=9, height=9, mode="raster", **NO_AMBIENT)
    np.testing.assert_allclose(center(raster), [0, 0, 0], atol=1e-6)


def test_glass_slab_at_normal_incidence_transmits_by_fresnel():
    # A clear glass cube in front of an emitter; the camera ray crosses two faces at normal
    # incidence, each transmitting 1 - R with R = ((n - 1) / (n + 1))^2; reflections inside
    # add R^2 (1 - R)^2 per round trip, up to max_depth bounces, as long as every path on the
    # way carries a throughput of at least 1e-3 (the renderer drops weaker paths).
    for ior in (1.5, 2.0):
        s = gc.RenderScene()
        glass = s.add_material(base_color=(1, 1, 1, 1), roughness=0.0, transmission=1.0, ior=ior)
        box(s, glass, np.eye(4))
        plane(s, emitter(s, (1.0, 1.0, 1.0)), gc.translate(0, 0, -3), size=20)
        R = ((ior - 1) / (ior + 1)) ** 2
        for depth in (2, 4, 6):
            frame = gc.Renderer(s).render(front_camera(yfov=5.0), width=9, height=9, mode="raytrace",
                                          max_depth=depth, **NO_AMBIENT)
            # Paths through: T^2 R^(2k) for k internal round trips, using 2 + 2k bounces.
            T = 1 - R
            expected = sum(T * T * R ** (2 * k) for k in range((depth - 2) // 2 + 1) if T * R ** (2 * k) >= 1e-3)
            np.testing.assert_allclose(center(frame), [expected] * 3, rtol=2e-5)


def test_refraction_bends_by_snells_law():
    # A camera looks through a tilted glass slab at an emitter stripe placed where the
    # refracted ray lands; the straight-through line would miss it.
    ior, tilt = 1.5, 40.0
    theta = math.radians(tilt)
    theta_t = math.asin(math.sin(theta) / ior)
    thickness = 1.0
    shift = thickness * math.sin(theta - theta_t) / math.cos(theta_t)  # lateral displacement
    s = gc.RenderScene()
    glass = s.add_material(base_color=(1, 1, 1, 1), roughness=0.0, transmission=1.0, ior=ior)
    box(s, glass, gc.rotate(tilt, (0, 1, 0)) @ gc.scale(4, 4, thickness))
    # The ray enters going -z and leaves parallel, displaced toward -x... by `shift`
    # measured perpendicular to the ray; a thin emitter strip at x = -shift on z = -3.
    strip = s.add_mesh(np.array([[-0.02, -1, 0], [0.02, -1, 0], [0.02, 1, 0], [-0.02, 1, 0]], np.float32),
                       np.array([[0, 1, 2], [0, 2, 3]], np.int32), material=emitter(s, (1, 1, 1)))
    side = s.add_instance(strip, gc.translate(-shift, 0, -3))
    camera = gc.Camera("orthographic", camera_to_world=gc.translate(0, 0, 5), xmag=0.005, ymag=0.005, znear=0.01,
                       zfar=100.0)
    frame = gc.Renderer(s).render(camera, width=3, height=3, mode="raytrace", max_depth=2, **NO_AMBIENT)
    assert center(frame)[0] > 0.5, "the refracted ray misses the strip"
    # Moved to the straight-through position, the strip is not seen.
    s2 = gc.RenderScene()
    glass2 = s2.add_material(base_color=(1, 1, 1, 1), roughness=0.0, transmission=1.0, ior=ior)
    box(s2, glass2, gc.rotate(tilt, (0, 1, 0)) @ gc.scale(4, 4, thickness))
    strip2 = s2.add_mesh(np.array([[-0.02, -1, 0], [0.02, -1, 0], [0.02, 1, 0], [-0.02, 1, 0]], np.float32),
                         np.array([[0, 1, 2], [0, 2, 3]], np.int32), material=emitter(s2, (1, 1, 1)))
    s2.add_instance(strip2, gc.translate(0, 0, -3))
    frame2 = gc.Renderer(s2).render(camera, width=3, height=3, mode="raytrace", max_depth=2, **NO_AMBIENT)
    assert center(frame2)[0] == 0.0
    assert side == 1


def test_total_internal_reflection_inside_glass():
    # A camera inside a big glass cube looks at its bottom face at 60 degrees incidence,
    # beyond the critical angle asin(1 / 1.5) = 41.8 degrees. The direction's y component
    # stays +-0.5 through every reflection, so the y faces always reflect totally and the
    # emitter under the cube is never reached (paths leave through the z faces, away from it).
    s = gc.RenderScene()
    glass = s.add_material(base_color=(1, 1, 1, 1), roughness=0.0, transmission=1.0, ior=1.5, double_sided=True)
    box(s, glass, gc.scale(10, 10, 10))
    plane(s, emitter(s, (1, 1, 1)), gc.translate(0, -8, 0) @ gc.rotate(-90, (1, 0, 0)), size=10)
    d = (0.0, -math.cos(math.radians(60)), -math.sin(math.radians(60)))
    cam = gc.Camera.look_at(eye=(0, 0, 0), target=d, yfov=0.5, znear=0.01)
    frame = gc.Renderer(s).render(cam, width=3, height=3, mode="raytrace", max_depth=8, **NO_AMBIENT)
    assert center(frame).max() == 0.0
    # At 20 degrees the light gets out: the emitter is seen, weighted by the exact Fresnel
    # transmittance of the face (glass to air, unpolarized).
    d = (0.0, -math.cos(math.radians(20)), -math.sin(math.radians(20)))
    cam = gc.Camera.look_at(eye=(0, 0, 0), target=d, yfov=0.5, znear=0.01)
    frame = gc.Renderer(s).render(cam, width=3, height=3, mode="raytrace", max_depth=1, **NO_AMBIENT)
    ci, eta = math.cos(math.radians(20)), 1.5
    ct = math.sqrt(1 - eta * eta * (1 - ci * ci))
    rs = (eta * ci - ct) / (eta * ci + ct)
    rp = (ci - eta * ct) / (ci + eta * ct)
    np.testing.assert_allclose(center(frame), [1 - 0.5 * (rs * rs + rp * rp)] * 3, rtol=1e-5)


def test_no_shadow_acne_on_a_plane_under_a_grazing_light():
    # A large plane far from the origin lit at 88 degrees from its normal: every pixel must
    # get the unshadowed value (Lambert, E cos), exactly what shadows=False gives.
    for offset in (0.0, 1000.0):
        s = gc.RenderScene()
        white = s.add_material(base_color=(0.8, 0.8, 0.8, 1), roughness=1.0)
        plane(s, white, gc.translate(offset, offset, offset) @ gc.rotate(-90, (1, 0, 0)), size=40)
        g = math.radians(88.0)
        s.add_light("directional", direction=(math.sin(g), -math.cos(g), 0.0), intensity=3.0)
        cam = gc.Camera.look_at(eye=(offset, offset + 4, offset + 6), target=(offset, offset, offset), yfov=50,
                                znear=0.1)
        r = gc.Renderer(s)
        lit = r.render(cam, width=96, height=64, mode="raytrace", **NO_AMBIENT)
        free = r.render(cam, width=96, height=64, mode="raytrace", shadows=False, **NO_AMBIENT)
        on = lit.instance >= 0
        assert on.mean() > 0.5
        assert np.array_equal(lit.hdr[on], free.hdr[on]), f"acne at offset {offset}"
        assert lit.hdr[on].min() > 0


def test_shadows_block_light_and_transmissive_ones_tint_it():
    def scene(occluder: dict) -> gc.RenderScene:
        s = gc.RenderScene()
        white = s.add_material(base_color=(1, 1, 1, 1), roughness=1.0)
        plane(s, white, np.eye(4), size=10)
        box(s, s.add_material(**occluder), gc.translate(0, 0, 1.5) @ gc.scale(0.5, 0.5, 0.1))
        s.add_light("directional", direction=(0, 0, -1), intensity=math.pi)  # Lambert: radiance = base * E / pi
        return s

    # A narrow camera between the occluder and the floor, looking straight down at a floor
    # point inside the occluder's shadow (the occluder itself is behind the camera).
    cam = gc.Camera.look_at(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, 0.0), up=(0, 1, 0), yfov=2.0, znear=0.01)
    shadowed = gc.Renderer(scene({"base_color": (1, 1, 1, 1)})).render(cam, width=5, height=5, mode="hybrid",
                                                                       **NO_AMBIENT)
    np.testing.assert_allclose(center(shadowed), [0, 0, 0], atol=1e-7)
    tinted = gc.Renderer(scene({"base_color": (1.0, 0.5, 0.25, 1), "transmission": 1.0, "roughness": 0.0})).render(
        cam, width=5, height=5, mode="hybrid", **NO_AMBIENT)
    # Two faces of the transmissive box, each passing base color.
    lambert_ggx = 0.97  # (1 - F) / pi + D G F / 4 at normal incidence, roughness 1: (0.96 + 0.01) / pi
    np.testing.assert_allclose(center(tinted), np.array([1.0, 0.25, 0.0625]) * lambert_ggx, rtol=1e-5)
    raster = gc.Renderer(scene({"base_color": (1, 1, 1, 1)})).render(cam, width=5, height=5, mode="raster",
                                                                     **NO_AMBIENT)
    np.testing.assert_allclose(center(raster), [lambert_ggx] * 3, rtol=1e-5)  # raster mode: no shadow rays


def test_alpha_mask_lets_camera_and_shadow_rays_through():
    s = gc.RenderScene()
    back = s.add_material(base_color=(0, 0, 0, 1), emissive=(0.0, 1.0, 0.0))
    plane(s, back, gc.translate(0, 0, -1), size=10)
    for alpha, expect in ((0.2, [0, 1, 0]), (0.8, [1, 0, 0])):
        s2 = gc.RenderScene()
        s2.append(s)
        cut = s2.add_material(base_color=(0, 0, 0, alpha), emissive=(1.0, 0.0, 0.0), alpha_mode="mask",
                              alpha_cutoff=0.5)
        plane(s2, cut, np.eye(4), size=10)
        frame = gc.Renderer(s2).render(front_camera(), width=5, height=5, mode="raytrace", **NO_AMBIENT)
        np.testing.assert_allclose(center(frame), expect, atol=1e-6)
        assert frame.instance[2, 2] == (0 if alpha < 0.5 else 1)


def test_single_sided_back_faces_are_culled_for_camera_rays_only():
    s = gc.RenderScene()
    one = s.add_material(base_color=(0, 0, 0, 1), emissive=(1.0, 0.0, 0.0))
    plane(s, one, gc.rotate(180, (0, 1, 0)))  # facing away from the camera
    plane(s, emitter(s, (0.0, 0.0, 1.0)), gc.translate(0, 0, -2), size=20)
    for mode in ("raster", "raytrace", "hybrid"):
        frame = gc.Renderer(s).render(front_camera(), width=5, height=5, mode=mode, **NO_AMBIENT)
        np.testing.assert_allclose(center(frame), [0, 0, 1], atol=1e-6, err_msg=mode)
    two = gc.RenderScene()
    m = two.add_material(base_color=(0, 0, 0, 1), emissive=(1.0, 0.0, 0.0), double_sided=True)
    plane(two, m, gc.rotate(180, (0, 1, 0)))
    for mode in ("raster", "raytrace", "hybrid"):
        frame = gc.Renderer(two).render(front_camera(), width=5, height=5, mode=mode, **NO_AMBIENT)
        np.testing.assert_allclose(center(frame), [1, 0, 0], atol=1e-6, err_msg=mode)


def test_negative_scale_flips_the_culled_side():
    # A mirrored instance (det < 0) of a front-facing plane stays visible: its winding turns
    # with the mirror (glTF's rule), in every mode.
    s = gc.RenderScene()
    m = s.add_material(base_color=(0, 0, 0, 1), emissive=(1.0, 1.0, 0.0))
    plane(s, m, gc.scale(-1, 1, 1))
    for mode in ("raster", "raytrace", "hybrid"):
        frame = gc.Renderer(s).render(front_camera(), width=5, height=5, mode=mode, **NO_AMBIENT)
        np.testing.assert_allclose(center(frame), [1, 1, 0], atol=1e-6, err_msg=mode)


def test_point_light_falls_off_with_the_inverse_square():
    s = gc.RenderScene()
    white = s.add_material(base_color=(1, 1, 1, 1), roughness=1.0)
    plane(s, white, np.eye(4), size=10)
    for dist in (1.0, 2.0):
        s2 = gc.RenderScene()
        s2.append(s)
        s2.add_light("point", position=(0, 0, dist), intensity=math.pi)
        frame = gc.Renderer(s2).render(front_camera(), width=5, height=5, mode="raytrace", **NO_AMBIENT)
        # Straight above the center pixel, n = l = v = h: f_r = (1 - F) / pi + D G F / (4 n.l n.v)
        # with F = 0.04, and at roughness 1 D = 1 / pi and G = 1; E = I / d^2 (here pi / d^2).
        np.testing.assert_allclose(center(frame), [(0.96 + 0.04 / 4) / dist**2] * 3, rtol=1e-5)


# ---------------------------------------------------------------------------------------
# Errors.

def test_bad_arguments_raise_clear_errors(default):
    scene, camera, renderer = default
    with pytest.raises(ValueError, match="mode"):
        renderer.render(camera, width=8, height=8, mode="pathtrace")
    with pytest.raises(ValueError, match="width and height"):
        renderer.render(camera, width=0, height=8)
    with pytest.raises(ValueError, match="anisotropy"):
        renderer.render(camera, width=8, height=8, anisotropy=0)
    with pytest.raises(ValueError, match="background"):
        renderer.render(camera, width=8, height=8, background=(0, float("nan"), 0))
    with pytest.raises(TypeError, match="progress"):
        renderer.render(camera, width=8, height=8, progress=3)
    with pytest.raises(ValueError, match="no instance"):
        gc.Renderer(gc.RenderScene())
    with pytest.raises(ValueError, match="backend"):
        gc.Renderer(scene, backend="optix")
    with pytest.raises(ValueError, match="yfov"):
        gc.Camera(yfov=180.0)
    with pytest.raises(ValueError, match="znear"):
        gc.Camera(znear=0.0)
    with pytest.raises(ValueError, match="not parallel"):
        gc.Camera.look_at(eye=(0, 1, 0), target=(0, 0, 0), up=(0, 1, 0))


def test_progress_is_reported_and_its_exception_stops_the_render(default):
    _, camera, renderer = default
    seen: list[float] = []
    renderer.render(camera, width=64, height=64, mode="hybrid", progress=seen.append)
    assert seen and seen == sorted(seen) and seen[-1] == pytest.approx(1.0)

    def stop(fraction: float) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        renderer.render(camera, width=64, height=64, progress=stop)
    # The renderer is still usable afterwards.
    assert renderer.render(camera, width=8, height=8).color.shape == (8, 8, 3)


def test_render_scene_rejects_bad_input():
    s = gc.RenderScene()
    p = np.zeros((3, 3), np.float32)
    with pytest.raises(TypeError, match="float32"):
        s.add_mesh(p.astype(np.float64), np.array([[0, 1, 2]], np.int32))
    with pytest.raises(IndexError, match="not a vertex index"):
        s.add_mesh(p, np.array([[0, 1, 3]], np.int32))
    with pytest.raises(IndexError, match="not a vertex index"):
        s.add_mesh(p, np.array([[0, 1, -1]], np.int32))
    with pytest.raises(ValueError, match="rows"):
        s.add_mesh(p, np.array([[0, 1, 2]], np.int32), normals=np.zeros((2, 3), np.float32))
    with pytest.raises(ValueError, match="non-finite"):
        s.add_mesh(np.full((3, 3), np.nan, np.float32), np.array([[0, 1, 2]], np.int32))
    with pytest.raises(IndexError, match="material"):
        s.add_mesh(p, np.array([[0, 1, 2]], np.int32), material=0)
    with pytest.raises(IndexError, match="texture"):
        s.add_material(base_color_texture=0)
    with pytest.raises(ValueError, match="roughness"):
        s.add_material(roughness=1.5)
    with pytest.raises(ValueError, match="alpha_mode"):
        s.add_material(alpha_mode="cutout")
    with pytest.raises(IndexError, match="mesh"):
        s.add_instance(0)
    m = s.add_mesh(p, np.array([[0, 1, 2]], np.int32))
    with pytest.raises(ValueError, match="singular"):
        s.add_instance(m, np.diag([1.0, 0.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="type"):
        s.add_light("spot")
    assert len(s.meshes) == 1 and len(s.instances) == 0  # failed calls left nothing behind


def test_render_scene_views_are_read_only_and_keep_the_scene_alive():
    s = gc.RenderScene()
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    s.add_mesh(p, np.array([[0, 1, 2]], np.int32), uv0=np.zeros((3, 2), np.float32))
    positions = s.meshes[0]["positions"]
    assert s.meshes[0]["normals"] is None
    del s
    np.testing.assert_array_equal(positions, p)
    with pytest.raises(ValueError):
        positions[0, 0] = 1.0


def test_cli_render_writes_an_image_and_reports_speed(tmp_path):
    out = tmp_path / "default.png"
    r = subprocess.run([sys.executable, "-m", "gfxcore", "render", "--size", "96x54", "-o", str(out),
                        "--mode", "hybrid"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.exists() and "rays/s" in r.stdout and "triangles/s" in r.stdout
    img = gc.read_image(out)
    assert img.shape == (54, 96, 3)
    bad = subprocess.run([sys.executable, "-m", "gfxcore", "render", str(tmp_path / "missing.glb")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "missing.glb" in bad.stderr
    for extra, message in ((["--camera", "7"], "no camera 7"), (["--max-depth", "99"], "max_depth"),
                           (["-o", str(tmp_path / "x.nosuchformat")], "x.nosuchformat")):
        r = subprocess.run([sys.executable, "-m", "gfxcore", "render", "--size", "16x9", "-o", str(out), *extra],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, (extra, r.stderr)


def test_progress_bar_appears_only_after_a_moment():
    import io

    from gfxcore.cli import Progress

    quick = io.StringIO()
    p = Progress("hybrid 64x64", delay=60.0, stream=quick)
    for f in (0.1, 0.5, 1.0):
        p(f)
    p.close()
    assert quick.getvalue() == ""  # a render shorter than the delay prints nothing
    slow = io.StringIO()
    p = Progress("hybrid 64x64", delay=0.0, stream=slow)
    for f in (0.25, 1.0):
        p(f)
    p.close()
    out = slow.getvalue()
    assert "hybrid 64x64 [" in out and "100.0%" in out and out.endswith("\n")


@pytest.mark.skipif(gc.supported_isa() == "scalar", reason="the CPU has no AVX2")
def test_images_do_not_depend_on_the_isa(default):
    scene, camera, _ = default
    frames = {}
    try:
        for isa in ("scalar", "avx2"):
            gc.set_max_isa(isa)
            renderer = gc.Renderer(scene)  # built under that ISA too
            frames[isa] = [renderer.render(camera, width=W, height=H, mode=m) for m in ("raytrace", "hybrid")]
    finally:
        gc.set_max_isa("avx512")
    for a, b in zip(frames["scalar"], frames["avx2"]):
        assert np.array_equal(a.hdr, b.hdr) and np.array_equal(a.instance, b.instance)
