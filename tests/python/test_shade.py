"""Rasterizer.shade: the seed's Cook-Torrance shader against a NumPy per-pixel evaluation,
textures through interpolated uv, background and alpha, bad input."""

import sys
from pathlib import Path

import gfxcore as gc
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_raster import icosphere  # noqa: E402


def glsl_reference(n, p, eye, light_pos, light_color, albedo, metal, rough):
    """The seed's GLSL fragment shader, per pixel, in float64 NumPy."""
    N = n / np.linalg.norm(n, axis=1, keepdims=True)
    V = eye - p
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    L = light_pos - p
    L /= np.linalg.norm(L, axis=1, keepdims=True)
    H = L + V
    H /= np.linalg.norm(H, axis=1, keepdims=True)
    dot = lambda a, b: (a * b).sum(1)
    NdV = np.maximum(dot(N, V), 1e-4)
    NdL = np.maximum(dot(N, L), 0.0)
    NdH = np.maximum(dot(N, H), 0.0)
    VdH = np.maximum(dot(V, H), 0.0)
    F0 = 0.04 + metal * (albedo - 0.04)
    a = rough * rough
    a2 = a * a
    d = NdH * NdH * (a2 - 1) + 1
    D = a2 / (np.pi * d * d)
    k = (rough + 1) ** 2 / 8
    G = (NdV / (NdV * (1 - k) + k)) * (NdL / (NdL * (1 - k) + k))
    F = F0 + (1 - F0) * ((1 - VdH) ** 5)[:, None]
    spec = (D * G)[:, None] * F / np.maximum(4 * NdV * NdL, 1e-4)[:, None]
    kd = (1 - F) * (1 - metal)
    diffuse = kd * albedo / np.pi
    color = (diffuse + spec) * light_color * NdL[:, None]
    color = color / (color + 1)              # Reinhard
    return color ** (1 / 2.2)                # gamma to "sRGB", as the seed's shader


@pytest.mark.parametrize("metal, rough", [(0.0, 0.5), (1.0, 0.3), (0.4, 0.9)])
def test_cook_torrance_sphere_matches_the_seed_shader(metal, rough, isa):
    v, f = icosphere(4)
    eye = np.array([0.3, 0.4, 3.0])
    mvp = gc.perspective(40, 4 / 3, 0.5, 10) @ gc.look_at(eye, [0, 0, 0], [0, 1, 0])
    r = gc.Rasterizer(160, 120)
    r.draw(v, f, mvp=mvp, attributes=np.concatenate([v, v], 1))  # normal = position on the unit sphere
    light_pos, light_color = np.array([2.0, 3.0, 2.5]), np.array([4.0, 3.5, 3.0])
    albedo = np.array([0.9, 0.5, 0.2])
    r.shade(normal=0, position=3, eye=eye, lights=[{"type": "point", "position": light_pos, "color": light_color}],
            base_color=albedo, metalness=metal, roughness=rough, transfer="gamma2.2")
    covered = r.triangle_id >= 0
    attr = r.attributes[covered].astype(np.float64)
    want = glsl_reference(attr[:, :3], attr[:, 3:], eye, light_pos, light_color, albedo, metal, rough)
    got = r.color[covered][:, :3].astype(np.float64) / 255
    assert covered.sum() > 3000
    assert np.abs(got - want).max() <= 1 / 255 + 1e-9
    assert (r.color[covered][:, 3] == 255).all()
    # hdr is the linear color before tone mapping: Reinhard and gamma of it give the color.
    hdr = r.hdr[covered].astype(np.float64)
    np.testing.assert_allclose((hdr / (hdr + 1)) ** (1 / 2.2), want, atol=1e-4)


def test_textured_quad_uses_interpolated_uv(isa):
    # A screen-filling quad, uv from 0 to 1, an 8 x 8 checker (magnified: level 0, bilinear).
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)  # v down the image
    normal = np.tile([0, 0, 1], (4, 1)).astype(np.float32)
    idx = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    checker = ((np.indices((8, 8)).sum(0) % 2) * 255).astype(np.uint8)[:, :, None].repeat(3, 2)
    tex = gc.Texture(checker, srgb=False)
    r = gc.Rasterizer(64, 64)
    r.draw(pos, idx, mvp=gc.orthographic(-1, 1, -1, 1, -1, 1), attributes=np.concatenate([normal, pos, uv], 1), cull="none")
    r.shade(normal=0, position=3, uv=6, eye=(0, 0, 5), base_color=(1, 1, 1), base_color_texture=tex,
            ambient=(1, 1, 1), tone_map="none", transfer="srgb")
    # Away from the checker edges, the color is the texel's value (ambient only).
    want = tex.sample(np.ascontiguousarray(r.attributes[..., 6:8].reshape(-1, 2)), filter="bilinear").reshape(64, 64, 3)
    np.testing.assert_allclose(r.hdr, want, atol=1e-5)
    # color is hdr, sRGB-encoded and rounded (no tone mapping here).
    np.testing.assert_array_equal(r.color[..., :3], np.round(gc.shading.srgb_encode(r.hdr) * 255).astype(np.uint8))


@pytest.mark.parametrize("wrap", ["repeat", "mirror", "clamp"])
@pytest.mark.parametrize("size", [(5, 7), (4, 8)])  # levels of other sizes, and powers of two
@pytest.mark.parametrize("origin", [0.25, -12345.3, 2.0e4])
def test_texture_fetch_is_texture_sample_bit_for_bit(wrap, size, origin, isa):
    # The pass's lanes (wrap by floor-mod or mask, taps gathered) against Texture.sample,
    # magnified (level 0, bilinear, no level of detail involved), far outside [0, 1) too.
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uv = (np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32) * 0.5 + origin).astype(np.float32)
    normal = np.tile([0, 0, 1], (4, 1)).astype(np.float32)
    tex = gc.Texture(np.random.default_rng(7).random((*size, 3)).astype(np.float32), wrap=wrap)
    r = gc.Rasterizer(64, 64)
    r.draw(pos, np.array([[0, 1, 2], [0, 2, 3]], np.int32), mvp=gc.orthographic(-1, 1, -1, 1, -1, 1),
           attributes=np.concatenate([normal, pos, uv], 1), cull="none")
    r.shade(normal=0, position=3, uv=6, eye=(0, 0, 5), base_color=(1, 1, 1), base_color_texture=tex,
            ambient=(1, 1, 1), tone_map="none")
    want = tex.sample(np.ascontiguousarray(r.attributes[..., 6:8].reshape(-1, 2)), filter="bilinear")
    np.testing.assert_array_equal(r.hdr.reshape(-1, 3), want)


def test_background_alpha_and_views():
    r = gc.Rasterizer(16, 16)
    assert r.color is None and r.hdr is None
    v, f = icosphere(1)
    r.draw(v * 0.3, f, mvp=np.eye(4), attributes=np.concatenate([v, v * 0.3], 1))
    r.shade(normal=0, position=3, eye=(0, 0, 5), lights=[{"type": "directional", "direction": (0, 0, -1)}],
            background=(0.25, 0.5, 1.0), tone_map="none")
    empty = r.triangle_id < 0
    assert empty.any() and (~empty).any()
    assert (r.color[empty][:, 3] == 0).all() and (r.color[~empty][:, 3] == 255).all()
    np.testing.assert_allclose(r.hdr[empty], np.tile([0.25, 0.5, 1.0], (empty.sum(), 1)))
    assert not r.color.flags.writeable and r.color.shape == (16, 16, 4) and r.hdr.dtype == np.float32


def test_lambert_model(isa):
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    attr = np.concatenate([np.tile([0, 0, 1], (4, 1)), pos], 1).astype(np.float32)
    r = gc.Rasterizer(8, 8)
    r.draw(pos, np.array([[0, 1, 2], [0, 2, 3]], np.int32), mvp=gc.orthographic(-1, 1, -1, 1, -1, 1), attributes=attr)
    d = np.array([0.0, -0.6, -0.8])
    r.shade(normal=0, position=3, eye=(0, 0, 5), model="lambert", base_color=(0.5, 0.5, 0.5), tone_map="none",
            lights=[{"type": "directional", "direction": d, "color": (2, 2, 2)}])
    np.testing.assert_allclose(r.hdr, 0.5 / np.pi * 2 * 0.8, rtol=1e-5)


def test_bad_input():
    r = gc.Rasterizer(8, 8)
    pos = np.array([[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]], np.float32)
    r.draw(pos, np.array([[0, 1, 2]], np.int32), attributes=np.zeros((3, 6), np.float32))
    with pytest.raises(ValueError, match="position_channel"):
        r.shade(normal=0, position=4, eye=(0, 0, 1))
    with pytest.raises(ValueError, match="uv_channel"):
        r.shade(normal=0, position=3, eye=(0, 0, 1), base_color_texture=gc.Texture(np.zeros((2, 2, 3), np.uint8)))
    with pytest.raises(ValueError, match="light type"):
        r.shade(normal=0, position=3, eye=(0, 0, 1), lights=[{"type": "spot"}])
    with pytest.raises(ValueError, match="tone_map"):
        r.shade(normal=0, position=3, eye=(0, 0, 1), tone_map="aces")


@pytest.mark.parametrize("tone_map", ["none", "reinhard"])
@pytest.mark.parametrize("transfer", ["srgb", "gamma2.2"])
def test_encoding_rounds_at_every_code_boundary(transfer, tone_map, isa):
    # The 8-bit code of a linear value is the number of decoded midpoints t at or below it
    # (t in double, rounded to float once); with Reinhard, of their preimages t / (1 - t)
    # under v / (1 + v) (the tone-mapped value itself is never rounded). Each value here
    # is a threshold or its float neighbour (and a few beyond the table's ends), shaded as
    # ambient * base color (so hdr is the value itself) and encoded by the pass's lanes.
    mid = (np.arange(255) + 0.5) / 255
    t = np.where(mid <= 0.04045, mid / 12.92, ((mid + 0.055) / 1.055) ** 2.4) if transfer == "srgb" else mid ** 2.2
    thresholds = (t / (1 - t) if tone_map == "reinhard" else t).astype(np.float32)
    values = np.concatenate([thresholds, np.nextafter(thresholds, 0), np.nextafter(thresholds, np.inf),
                             np.float32([0, 1e-30, 0.999, 1, 300, 1e30, np.inf])])
    pos = np.array([[-1, -1, 0, 1], [3, -1, 0, 1], [-1, 3, 0, 1]], np.float32)
    attr = np.tile([0, 0, 1, 0, 0, 0], (3, 1)).astype(np.float32)
    r = gc.Rasterizer(9, 1)  # an 8-lane span and a single pixel
    r.draw(pos, np.array([[0, 1, 2]], np.int32), attributes=attr, cull="none")
    got = []
    for v in values:
        r.shade(normal=0, position=3, eye=(0, 0, 5), base_color=(float(v), 0, 1), ambient=(1, 1, 1), tone_map=tone_map,
                transfer=transfer)
        assert r.hdr[0, 0, 0] == v and (r.color[0, :, 0] == r.color[0, 0, 0]).all()
        got.append(r.color[0, 0, 0])
    want = np.searchsorted(thresholds, values, side="right")
    np.testing.assert_array_equal(np.array(got), want)


def random_triangles(rng, n, z, channels=8):
    pos = rng.uniform(-1, 1, (3 * n, 4)).astype(np.float32)
    pos[:, 2] = rng.uniform(-0.5, 0.5, 3 * n) + z
    pos[:, 3] = 1
    attr = rng.uniform(-1, 1, (3 * n, channels)).astype(np.float32)  # normal, position, uv, more
    return pos, np.arange(3 * n, dtype=np.int32).reshape(n, 3), attr


@pytest.mark.parametrize("textured", [False, True])
@pytest.mark.parametrize("channels", [8, 12])  # the resolve's one-vector path, and the general one
@pytest.mark.parametrize("size", [(333, 257), (1, 1), (200, 1), (1, 130), (129, 130)])
def test_shaded_draw_equals_draw_then_shade(textured, channels, size, isa):
    # One pass (draw(shade=...)) against draw + shade(): the same hdr and color bit for bit,
    # on frames of partial tiles, with overlapping draws when untextured (a textured
    # pixel's quad neighbour may be covered later, see gfxcore/raster.h). Issue 5.
    rng = np.random.default_rng(3)
    kw = dict(normal=0, position=3, eye=(0, 0, 3), lights=[{"type": "point", "position": (1, 2, 3), "color": (3, 3, 3)}],
              roughness=0.4, background=(0.1, 0.2, 0.3), ambient=(0.05, 0.05, 0.05))
    if textured:
        kw.update(uv=6, base_color_texture=gc.Texture((rng.random((16, 16, 3)) * 255).astype(np.uint8)))
    draws = [random_triangles(rng, 300, 0.0, channels)] if textured else [random_triangles(rng, 200, 0.0, channels),
                                                                           random_triangles(rng, 150, 0.1, channels)]
    two, one = gc.Rasterizer(*size, 2), gc.Rasterizer(*size, 2)
    params = gc.ShadeParams(**kw)
    for pos, tri, attr in draws:
        two.draw(pos, tri, attributes=attr, cull="none")
        one.draw(pos, tri, attributes=attr, cull="none", shade=params)
    two.shade(**kw)
    np.testing.assert_array_equal(one.draw_id, two.draw_id)
    if size == (333, 257):
        assert 0.5 < (one.draw_id >= 0).mean() < 1
    np.testing.assert_array_equal(one.hdr, two.hdr)
    np.testing.assert_array_equal(one.color, two.color)
    assert one.attributes.shape == (size[1], size[0], 0)  # a shaded frame keeps no attribute buffer


def test_shaded_draws_keep_their_own_materials(isa):
    # Two shaded draws with different materials, side by side; tiles neither reaches get the
    # background once. Each draw's pixels are what drawing it alone with its material gives.
    v, f = icosphere(2)
    attr = np.concatenate([v, v], 1)
    mvp = gc.perspective(40, 1, 0.5, 10) @ gc.look_at([0, 0, 6], [0, 0, 0], [0, 1, 0])
    left, right = gc.translate(-1.2, 0, 0), gc.translate(1.2, 0, 0)
    light = [{"type": "point", "position": (2, 3, 4), "color": (3, 3, 3)}]
    red = gc.ShadeParams(normal=0, position=3, eye=(0, 0, 6), lights=light, base_color=(0.9, 0.1, 0.1), background=(0, 0, 1))
    gold = gc.ShadeParams(normal=0, position=3, eye=(0, 0, 6), lights=light, base_color=(1.0, 0.8, 0.3), metalness=1,
                          roughness=0.3, background=(0, 0, 1))
    r = gc.Rasterizer(300, 290)
    r.draw(v, f, mvp=mvp @ left, attributes=attr, shade=red)
    r.draw(v, f, mvp=mvp @ right, attributes=attr, shade=gold)
    for draw, model, params in ((0, left, red), (1, right, gold)):
        alone = gc.Rasterizer(300, 290)
        alone.draw(v, f, mvp=mvp @ model, attributes=attr, shade=params)
        mine = r.draw_id == draw
        assert mine.sum() > 2000
        np.testing.assert_array_equal(r.color[mine], alone.color[alone.draw_id >= 0])
    empty = r.draw_id < 0
    assert (r.color[empty] == [0, 0, 188, 0]).all()  # blue 1, Reinhard 0.5, sRGB-encoded
    np.testing.assert_array_equal(r.hdr[empty], np.tile(np.float32([0, 0, 1]), (empty.sum(), 1)))


def test_shaded_draw_bad_input():
    r = gc.Rasterizer(8, 8)
    pos = np.array([[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]], np.float32)
    tri = np.array([[0, 1, 2]], np.int32)
    attr = np.zeros((3, 6), np.float32)
    with pytest.raises(TypeError, match="ShadeParams"):
        r.draw(pos, tri, attributes=attr, shade={"normal": 0})
    with pytest.raises(ValueError, match="position_channel"):
        r.draw(pos, tri, attributes=attr, shade=gc.ShadeParams(normal=0, position=4, eye=(0, 0, 1)))
    with pytest.raises(ValueError, match="uv_channel"):
        r.draw(pos, tri, attributes=attr, shade=gc.ShadeParams(
            normal=0, position=3, eye=(0, 0, 1), base_color_texture=gc.Texture(np.zeros((2, 2, 3), np.uint8))))
    with pytest.raises(TypeError, match="base_color_texture"):
        gc.ShadeParams(normal=0, position=3, eye=(0, 0, 1), base_color_texture=np.zeros((2, 2, 3), np.uint8))
    assert r.draw_count == 0 and r.color is None  # nothing was drawn
    r.draw(pos, tri, attributes=attr, shade=gc.ShadeParams(normal=0, position=3, eye=(0, 0, 1)))
    with pytest.raises(ValueError, match="cannot follow shaded draws"):
        r.draw(pos, tri, attributes=attr)
    with pytest.raises(ValueError, match="were shaded as they were drawn"):
        r.shade(normal=0, position=3, eye=(0, 0, 1))
    r.clear()
    r.draw(pos, tri, attributes=attr)
    with pytest.raises(ValueError, match="cannot follow draws without shading"):
        r.draw(pos, tri, attributes=attr, shade=gc.ShadeParams(normal=0, position=3, eye=(0, 0, 1)))
    r.shade(normal=0, position=3, eye=(0, 0, 1))


def test_shaded_draw_without_triangles_writes_the_background():
    # After a shaded frame, a frame whose only shaded draw has no triangles shows the
    # background, not the previous frame. Issue 5.
    r = gc.Rasterizer(200, 150)
    v, f = icosphere(2)
    params = gc.ShadeParams(normal=0, position=3, eye=(0, 0, 5), background=(0.5, 0.25, 0.0), tone_map="none")
    r.draw(v * 0.5, f, mvp=np.eye(4), attributes=np.concatenate([v, v], 1), shade=params)
    assert (r.color[..., 3] == 255).any()
    r.clear()
    r.draw(v * 0.5, np.zeros((0, 3), np.int32), mvp=np.eye(4), attributes=np.concatenate([v, v], 1), shade=params)
    np.testing.assert_array_equal(r.hdr, np.broadcast_to(np.float32([0.5, 0.25, 0.0]), (150, 200, 3)))
    assert (r.color[..., 3] == 0).all()


def test_shaded_draws_share_the_frame_output_settings():
    # Background, exposure, tone mapping and transfer reach the uncovered pixels of every
    # tile a draw touches: they are the frame's, and a shaded draw that differs is refused.
    # Materials and attribute counts may differ from draw to draw. Issue 5.
    rng = np.random.default_rng(5)
    r = gc.Rasterizer(300, 200)
    pos, tri, attr = random_triangles(rng, 50, 0.0)
    blue = dict(normal=0, position=3, eye=(0, 0, 3), background=(0, 0, 1))
    r.draw(pos, tri, attributes=attr, shade=gc.ShadeParams(**blue))
    for change in (dict(background=(1, 0, 0)), dict(exposure=1.0), dict(tone_map="none"), dict(transfer="gamma2.2")):
        with pytest.raises(ValueError, match="whole frame"):
            r.draw(pos, tri, attributes=attr, shade=gc.ShadeParams(**{**blue, **change}))
    assert r.draw_count == 1
    pos2, tri2, attr2 = random_triangles(rng, 50, 0.1, channels=10)
    r.draw(pos2, tri2, attributes=attr2, shade=gc.ShadeParams(**blue, base_color=(1, 0, 0), roughness=0.2))
    assert r.draw_count == 2


def test_shade_takes_shade_params():
    rng = np.random.default_rng(6)
    pos, tri, attr = random_triangles(rng, 100, 0.0)
    kw = dict(normal=0, position=3, eye=(0, 0, 3), lights=[{"type": "directional", "direction": (0, 0, -1)}])
    a, b = gc.Rasterizer(64, 48), gc.Rasterizer(64, 48)
    for r in (a, b):
        r.draw(pos, tri, attributes=attr, cull="none")
    a.shade(**kw)
    b.shade(gc.ShadeParams(**kw))
    np.testing.assert_array_equal(a.color, b.color)
    with pytest.raises(TypeError):
        a.shade(normal=0, position=3, eye=(0, 0, 3), roughnes=0.5)  # a misspelled keyword


def test_shade_params_keep_no_reference_when_refused():
    # A refused ShadeParams (bad model, tone_map, ...) does not keep its texture alive.
    tex = gc.Texture(np.zeros((2, 2, 3), np.uint8))
    before = sys.getrefcount(tex)
    for _ in range(20):
        with pytest.raises(ValueError):
            gc.ShadeParams(normal=0, position=3, eye=(0, 0, 1), base_color_texture=tex, model="phong")
        with pytest.raises(ValueError):
            gc.ShadeParams(normal=0, position=3, eye=(0, 0, 1), base_color_texture=tex, transfer="linear")
    assert sys.getrefcount(tex) == before
    params = gc.ShadeParams(normal=0, position=3, eye=(0, 0, 1), base_color_texture=tex)
    assert sys.getrefcount(tex) == before + 1
    del params
    assert sys.getrefcount(tex) == before


@pytest.mark.parametrize("model", ["lambert", "metal_rough"])
@pytest.mark.parametrize("inputs", ["textured", "plain", "three_channels"])
def test_isa_variants_shade_bit_for_bit(model, inputs):
    # Every ISA's shading pass (spans of 32, 16, 8 and 1 lanes on AVX-512, 16, 8 and 1 on
    # AVX2, 1 in scalar) gives the scalar pass's hdr and color, bit for bit. shade() takes
    # whole rows: 333 = 10 x 32 + 8 + 5, 125 = 3 x 32 + 16 + 8 + 5 and 253 = 7 x 32 + 16 +
    # 8 + 5 pixels, so every span width runs, textured too; three_channels reads normal
    # and position from the same three floats a pixel (the packed-triple loads).
    order = ["scalar", "avx2", "avx512"]
    isas = order[: order.index(gc.supported_isa()) + 1]
    if len(isas) == 1:
        pytest.skip("scalar is the only ISA here")
    rng = np.random.default_rng(11)
    kw = dict(normal=0, position=0 if inputs == "three_channels" else 3, eye=(0, 0, 3), model=model,
              roughness=0.35, metalness=0.2,
              lights=[{"type": "point", "position": (1, 2, 3), "color": (3, 3, 3)},
                      {"type": "directional", "direction": (0.3, -0.5, -1), "color": (0.5, 0.4, 0.3)}],
              background=(0.1, 0.2, 0.3), ambient=(0.05, 0.05, 0.05), tone_map="reinhard", exposure=0.5)
    if inputs == "textured":
        kw.update(uv=6, base_color_texture=gc.Texture((rng.random((16, 16, 3)) * 255).astype(np.uint8)))
    pos, tri, attr = random_triangles(rng, 400, 0.0, 3 if inputs == "three_channels" else 8)
    frames = {}
    try:
        for isa in isas:
            gc.set_max_isa(isa)
            for size in [(333, 257), (125, 61), (253, 40)]:
                r = gc.Rasterizer(*size, 2)
                r.draw(pos, tri, attributes=attr, cull="none")
                r.shade(**kw)
                frames[isa, size] = (r.hdr.copy(), r.color.copy())
    finally:
        gc.set_max_isa("avx512")
    for (isa, size), (hdr, color) in frames.items():
        assert (hdr.view(np.uint32) == frames["scalar", size][0].view(np.uint32)).all(), (isa, size)
        np.testing.assert_array_equal(color, frames["scalar", size][1], err_msg=f"{isa} {size}")
