"""gc.Texture: the seed's Problem 5, the mip pyramid, NumPy oracles of every filter, and a
grazing checkerboard against a supersampled ground truth."""

import gc as pygc
import math

import gfxcore as gc
import numpy as np
import pytest


def wrap_index(i, n, mode):
    if mode == "clamp":
        return np.clip(i, 0, n - 1)
    if mode == "mirror":
        m = np.mod(i, 2 * n)
        return np.where(m < n, m, 2 * n - 1 - m)
    return np.mod(i, n)


def np_bilinear(level, uv, mode):
    h, w, _ = level.shape
    x, y = uv[:, 0] * w - 0.5, uv[:, 1] * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    ax, ay = (x - x0)[:, None], (y - y0)[:, None]
    i0, i1 = wrap_index(x0, w, mode), wrap_index(x0 + 1, w, mode)
    j0, j1 = wrap_index(y0, h, mode), wrap_index(y0 + 1, h, mode)
    top = level[j0, i0] * (1 - ax) + level[j0, i1] * ax
    bottom = level[j1, i0] * (1 - ax) + level[j1, i1] * ax
    return top * (1 - ay) + bottom * ay


def np_lambda(tex, dx, dy):
    w, h = tex.width, tex.height
    return np.log2(np.maximum(np.hypot(w * dx[:, 0], h * dx[:, 1]), np.hypot(w * dy[:, 0], h * dy[:, 1])))


def np_trilinear(levels, uv, lam, mode):
    last = len(levels) - 1
    out = np.empty((len(uv), levels[0].shape[2]))
    for k in range(len(uv)):
        l = lam[k]
        p = uv[k:k + 1]
        if not l > 0 or last == 0:
            out[k] = np_bilinear(levels[0], p, mode)[0]
        elif l >= last:
            out[k] = np_bilinear(levels[last], p, mode)[0]
        else:
            l0 = int(math.floor(l))
            t = l - l0
            out[k] = (1 - t) * np_bilinear(levels[l0], p, mode)[0] + t * np_bilinear(levels[l0 + 1], p, mode)[0]
    return out


def checker(size=512, check=8, channels=3):
    ij = np.indices((size, size)).sum(0) // check
    img = np.where((np.indices((size, size)) // check).sum(0) % 2 == 0, 1.0, 0.0)
    del ij
    return np.repeat(img[:, :, None], channels, 2).astype(np.float32)


def test_problem5_mip_level_and_blend():
    tex = gc.Texture(checker(512), mipmaps=True)
    lam = tex.mip_level((0.01, 0.0), (0.0, 0.02))
    assert round(lam, 3) == 3.356
    levels = tex.levels
    assert levels[3].shape[:2] == (64, 64) and levels[4].shape[:2] == (32, 32)
    assert round(lam - math.floor(lam), 3) == 0.356
    rng = np.random.default_rng(2)
    uv = rng.random((50, 2)).astype(np.float32)
    got = tex.sample(uv, (0.01, 0.0), (0.0, 0.02), filter="trilinear")
    want = (1 - 0.3561437) * np_bilinear(levels[3], uv, "repeat") + 0.3561437 * np_bilinear(levels[4], uv, "repeat")
    np.testing.assert_allclose(got, want, atol=2e-6)


def test_pyramid_power_of_two_averages_and_storage():
    rng = np.random.default_rng(1)
    img = rng.random((256, 128, 4)).astype(np.float32)
    tex = gc.Texture(img, srgb=False)
    levels = tex.levels
    assert [l.shape[:2] for l in levels] == [(256 >> k, max(1, 128 >> k)) for k in range(9)]
    np.testing.assert_array_equal(levels[0], img)  # float input is linear: stored as is
    for a, b in zip(levels, levels[1:]):
        h, w = b.shape[:2]
        if a.shape[1] == 1:
            want = a.reshape(h, 2, 1, 4).mean(1)
        else:
            want = a.reshape(h, 2, w, 2, 4).mean((1, 3))
        np.testing.assert_allclose(b, want, atol=1e-6)
    total = sum(l.size for l in levels)
    assert abs(total / levels[0].size - 4 / 3) < 0.01


def np_downsample_axis(a, axis):
    n = a.shape[axis]
    if n == 1:
        return a
    out_n = n // 2
    a = np.moveaxis(a, axis, 0)
    rows = [0.5 * (a[2 * i] + a[2 * i + 1]) for i in range(out_n)]
    if n % 2 == 1:
        rows[-1] = (a[n - 3] + a[n - 2] + a[n - 1]) / 3
    return np.moveaxis(np.stack(rows), 0, axis)


def test_pyramid_non_power_of_two():
    rng = np.random.default_rng(4)
    img = rng.random((211, 211, 2)).astype(np.float32)
    tex = gc.Texture(img)
    levels = tex.levels
    assert [l.shape[0] for l in levels] == [211, 105, 52, 26, 13, 6, 3, 1]
    ref = img.astype(np.float64)
    for lev in levels[1:]:
        ref = np_downsample_axis(np_downsample_axis(ref, 0), 1)
        np.testing.assert_allclose(lev, ref, atol=1e-5)
    # Every texel contributes: the pyramid's top is close to the image mean.
    np.testing.assert_allclose(levels[-1][0, 0], img.mean((0, 1)), atol=0.01)


@pytest.mark.parametrize("mode", ["repeat", "clamp", "mirror"])
def test_nearest_bilinear_trilinear_match_numpy(mode):
    rng = np.random.default_rng(7)
    img = rng.random((37, 53, 3)).astype(np.float32)
    tex = gc.Texture(img, wrap=mode)
    uv = rng.uniform(-1.5, 2.5, (400, 2)).astype(np.float32)
    i = wrap_index(np.floor(uv[:, 0] * 53).astype(int), 53, mode)
    j = wrap_index(np.floor(uv[:, 1] * 37).astype(int), 37, mode)
    np.testing.assert_array_equal(tex.sample(uv, filter="nearest"), img[j, i])
    np.testing.assert_allclose(tex.sample(uv, filter="bilinear"), np_bilinear(img, uv, mode), atol=2e-6)
    dx = rng.uniform(-0.05, 0.05, (400, 2)).astype(np.float32)
    dy = rng.uniform(-0.05, 0.05, (400, 2)).astype(np.float32)
    lam = np_lambda(tex, dx.astype(np.float64), dy.astype(np.float64))
    np.testing.assert_allclose(tex.mip_level(dx, dy), lam, rtol=1e-5, atol=1e-5)
    got = tex.sample(uv, dx, dy, filter="trilinear")
    np.testing.assert_allclose(got, np_trilinear(tex.levels, uv, lam, mode), atol=1e-5)


@pytest.mark.parametrize("mode_u,mode_v", [("mirror", "clamp"), ("clamp", "repeat"), ("repeat", "mirror")])
def test_per_axis_wrap_matches_numpy(mode_u, mode_v):
    """wrap=(u, v): u along a row (columns, x), v along a column (rows, y); glTF's wrapS / wrapT."""
    rng = np.random.default_rng(11)
    img = rng.random((5, 7, 2)).astype(np.float32)
    tex = gc.Texture(img, wrap=(mode_u, mode_v), mipmaps=False)
    assert tex.wrap == (mode_u, mode_v)
    assert (tex.wrap_u, tex.wrap_v) == (mode_u, mode_v)
    assert tex.levels[0].shape == (5, 7, 2) and len(tex.levels) == 1
    uv = rng.uniform(-2.0, 3.0, (500, 2)).astype(np.float32)
    i = wrap_index(np.floor(uv[:, 0] * 7).astype(int), 7, mode_u)
    j = wrap_index(np.floor(uv[:, 1] * 5).astype(int), 5, mode_v)
    np.testing.assert_array_equal(tex.sample(uv, filter="nearest"), img[j, i])
    x, y = uv[:, 0].astype(np.float64) * 7 - 0.5, uv[:, 1].astype(np.float64) * 5 - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    ax, ay = (x - x0)[:, None], (y - y0)[:, None]
    i0, i1 = wrap_index(x0, 7, mode_u), wrap_index(x0 + 1, 7, mode_u)
    j0, j1 = wrap_index(y0, 5, mode_v), wrap_index(y0 + 1, 5, mode_v)
    ref = (img[j0, i0] * (1 - ax) + img[j0, i1] * ax) * (1 - ay) + (img[j1, i0] * (1 - ax) + img[j1, i1] * ax) * ay
    np.testing.assert_allclose(tex.sample(uv, filter="bilinear"), ref, atol=2e-6)


def test_wrap_argument_forms():
    img = np.zeros((4, 4), np.float32)
    assert gc.Texture(img).wrap == "repeat"
    assert gc.Texture(img, wrap="mirror").wrap == "mirror"
    assert gc.Texture(img, wrap=("clamp", "clamp")).wrap == "clamp"
    assert gc.Texture(img, wrap=["clamp", "mirror"]).wrap == ("clamp", "mirror")
    with pytest.raises(ValueError, match="wrap"):
        gc.Texture(img, wrap=("clamp", "tile"))
    with pytest.raises(TypeError, match="wrap"):
        gc.Texture(img, wrap=("clamp",))
    with pytest.raises(TypeError, match="wrap"):
        gc.Texture(img, wrap=3)


def test_anisotropic_matches_numpy():
    rng = np.random.default_rng(9)
    tex = gc.Texture(rng.random((64, 64, 1)).astype(np.float32))
    uv = rng.random((200, 2)).astype(np.float32)
    dx = np.tile(np.array([[0.08, 0.01]], np.float32), (200, 1))
    dy = np.tile(np.array([[0.0, 0.01]], np.float32), (200, 1))
    got = tex.sample(uv, dx, dy, filter="anisotropic", max_anisotropy=8)
    lx, ly = 64 * np.hypot(0.08, 0.01), 64 * 0.01
    n = min(math.ceil(lx / ly), 8)
    lam = math.log2(lx / n)
    want = np.zeros((200, 1))
    for k in range(n):
        o = (k + 0.5) / n - 0.5
        want += np_trilinear(tex.levels, uv + o * dx[:1], np.full(200, lam), "repeat")
    np.testing.assert_allclose(got, want / n, atol=2e-5)


def grazing_scene(w=160, h=80):
    """uv and its screen derivatives of a floor y = 0 seen from height 1 at a grazing angle,
    per pixel center and per sub-pixel sample (analytic ray-plane hits)."""
    def uv_at(px, py):
        # Pinhole: direction (x, y, -1) in camera space, camera pitched down by 10 degrees.
        fx = (px / w * 2 - 1) * (w / h) * 0.5
        fy = (1 - py / h * 2) * 0.5
        pitch = math.radians(10)
        dy_ = fy * math.cos(pitch) - math.sin(pitch)
        dz = -fy * math.sin(pitch) - math.cos(pitch)
        t = np.where(dy_ < -1e-6, -1.0 / np.minimum(dy_, -1e-6), np.nan)
        return np.stack([fx * t * 0.25, -dz * t * 0.25], -1)  # 4 metres per texture repeat

    py, px = np.mgrid[0:h, 0:w] + 0.5
    uv = uv_at(px, py)
    duv_dx = uv_at(px + 1, py) - uv
    duv_dy = uv_at(px, py + 1) - uv
    return uv_at, uv, duv_dx, duv_dy, w, h


def test_grazing_checkerboard_against_supersampled_truth():
    img = checker(512, check=16)
    tex = gc.Texture(img)
    flat = gc.Texture(img, mipmaps=False)
    uv_at, uv, dx, dy, w, h = grazing_scene()
    ok = np.isfinite(uv).all(-1) & np.isfinite(dx).all(-1) & np.isfinite(dy).all(-1)
    # Ground truth: the box filter of each pixel with 16 x 16 samples of the texture itself.
    n = 16
    py, px = np.mgrid[0:h, 0:w]
    truth = np.zeros((h, w))
    for sy in range(n):
        for sx in range(n):
            s = uv_at(px + (sx + 0.5) / n, py + (sy + 0.5) / n).reshape(-1, 2).astype(np.float32)
            good = np.isfinite(s).all(-1)
            vals = np.zeros(len(s))
            vals[good] = flat.sample(np.ascontiguousarray(s[good]), filter="nearest")[:, 0]
            truth += vals.reshape(h, w)
    truth /= n * n
    pts = np.ascontiguousarray(uv[ok].astype(np.float32))
    ddx, ddy = np.ascontiguousarray(dx[ok].astype(np.float32)), np.ascontiguousarray(dy[ok].astype(np.float32))
    err = {}
    for name, t, f in [("nearest_no_mips", flat, "nearest"), ("trilinear", tex, "trilinear"), ("anisotropic", tex, "anisotropic")]:
        got = t.sample(pts, ddx, ddy, filter=f)[:, 0]
        err[name] = float(np.sqrt(np.mean((got - truth[ok]) ** 2)))
    # Measured (RMS over the 67% of pixels that see the floor): nearest without mips 0.360,
    # bilinear without mips 0.346, trilinear 0.115, anisotropic (16x) 0.029.
    assert err["trilinear"] < 0.5 * err["nearest_no_mips"], err
    assert err["anisotropic"] < 0.3 * err["nearest_no_mips"], err
    assert err["anisotropic"] < err["trilinear"], err


def test_srgb_decoding_of_8_bit_images():
    img = np.arange(256, dtype=np.uint8).reshape(16, 16, 1).repeat(4, 2)
    tex = gc.Texture(img)
    lin = tex.levels[0]
    np.testing.assert_allclose(lin[..., 0], gc.shading.srgb_decode(img[..., 0].astype(np.float32) / 255), atol=1e-7)
    np.testing.assert_allclose(lin[..., 3], img[..., 3] / 255.0, atol=1e-7)  # alpha stays linear
    raw = gc.Texture(img, srgb=False).levels[0]
    np.testing.assert_allclose(raw[..., 0], img[..., 0] / 255.0, atol=1e-7)


def test_levels_are_views_that_keep_the_texture_alive():
    tex = gc.Texture(checker(64))
    lv = tex.levels
    assert not lv[0].flags.writeable
    snapshot = [l.copy() for l in lv]
    del tex
    pygc.collect()
    for a, b in zip(lv, snapshot):
        np.testing.assert_array_equal(a, b)


def test_bad_input():
    with pytest.raises(TypeError, match="uint8 or float32"):
        gc.Texture(np.zeros((4, 4, 3), np.int32))
    with pytest.raises(ValueError, match="channels"):
        gc.Texture(np.zeros((4, 4, 5), np.float32))
    with pytest.raises(ValueError, match="wrap"):
        gc.Texture(np.zeros((4, 4), np.float32), wrap="tile")
    tex = gc.Texture(np.zeros((4, 4), np.float32))
    uv = np.zeros((3, 2), np.float32)
    with pytest.raises(ValueError, match="derivatives|duv_dx"):
        tex.sample(uv, filter="trilinear")
    with pytest.raises(ValueError, match="filter"):
        tex.sample(uv, filter="cubic")
    with pytest.raises(ValueError, match="max_anisotropy"):
        tex.sample(uv, (0.1, 0), (0, 0.1), filter="anisotropic", max_anisotropy=0)
    with pytest.raises(TypeError):
        tex.sample(np.zeros((3, 2), np.float64))
    assert np.isnan(tex.sample(np.array([[np.nan, 0.5]], np.float32), filter="bilinear")).all()
