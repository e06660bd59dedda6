"""Seeded random and extreme inputs through the Python entry points: nothing crashes, and
what comes back stays within its documented range (depth in [0, 1], ids in range, ...)."""

import gfxcore as gc
import numpy as np
import pytest

EXTREMES = np.array([0.0, -0.0, 1e-30, -1e-30, 1e30, -1e30, 3e38, -3e38, 1.0, -1.0, 0.5], np.float32)


def random_floats(rng, shape, extreme_fraction=0.2):
    x = rng.normal(scale=rng.choice([0.1, 1.0, 100.0, 1e6]), size=shape).astype(np.float32)
    mask = rng.random(shape) < extreme_fraction
    x[mask] = rng.choice(EXTREMES, size=int(mask.sum()))
    return x


@pytest.mark.parametrize("seed", range(6))
def test_rasterizer_survives_random_geometry(seed, isa):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 300))
    pos = random_floats(rng, (n, 4))
    tris = rng.integers(0, n, size=(int(rng.integers(1, 500)), 3)).astype(np.int32)
    attrs = random_floats(rng, (n, 5), extreme_fraction=0.0)
    r = gc.Rasterizer(int(rng.integers(1, 90)), int(rng.integers(1, 70)), threads=int(rng.integers(1, 3)))
    for cull in ("none", "back"):
        st = r.draw(pos, tris, attributes=attrs, cull=cull)
        assert st["triangles"] == len(tris)
    d = r.depth
    assert ((d >= 0) & (d <= 1)).all()
    ids = r.triangle_id
    assert ((ids >= -1) & (ids < len(tris))).all()
    assert set(np.unique(r.draw_id).tolist()) <= {-1, 0, 1}
    drawn = ids >= 0
    assert np.isfinite(r.barycentrics[drawn]).all()
    r.shade(normal=0, position=1, eye=(0, 0, 1), lights=[{"type": "point", "position": (1, 1, 1)}])
    assert r.color.shape[2] == 4


@pytest.mark.parametrize("seed", range(4))
def test_project_and_texture_survive_extremes(seed):
    rng = np.random.default_rng(100 + seed)
    pts = random_floats(rng, (257, 3))
    mvp = gc.perspective(60, 1.3, 0.1, 100) @ gc.look_at([0, 0, 3], [0, 0, 0], [0, 1, 0])
    out = gc.project(pts, mvp, 64, 48)
    assert out.shape == (257, 3)
    tex = gc.Texture(rng.random((13, 17, 4)).astype(np.float32), wrap=["repeat", "clamp", "mirror"][seed % 3])
    uv = random_floats(rng, (300, 2))
    uv[::7] = np.nan
    dx, dy = random_floats(rng, (300, 2)), random_floats(rng, (300, 2))
    for f in ("nearest", "bilinear", "trilinear", "anisotropic"):
        s = tex.sample(uv, dx, dy, filter=f)
        finite = np.isfinite(uv).all(1)
        # Values are convex combinations of texels in [0, 1]; NaN only where uv is NaN
        # (or a derivative is: the level of detail is then undefined).
        ok = finite & np.isfinite(dx).all(1) & np.isfinite(dy).all(1)
        assert np.isnan(s[~finite]).all()
        good = s[ok & ~np.isnan(s).any(1)]
        assert ((good >= -1e-6) & (good <= 1 + 1e-6)).all()


def test_shading_functions_survive_extremes():
    rng = np.random.default_rng(7)
    d = random_floats(rng, (500, 3))
    D, F, G, fr = gc.shading.cook_torrance(d, d[::-1].copy(), np.roll(d, 1, 0), random_floats(rng, 500), random_floats(rng, 500))
    assert D.shape == (500,)
    x = random_floats(rng, (20, 20))
    for fn in (gc.shading.srgb_encode, gc.shading.reinhard, gc.shading.lambert):
        assert fn(x).shape == (20, 20)
