"""gc.shading: the seed's Problem 6, BRDF properties by numerical integration, tone mapping."""

import math

import gfxcore as gc
import numpy as np
import pytest

sh = gc.shading
S2 = 1 / math.sqrt(2)


def test_problem6_cook_torrance_terms(isa):
    D, F, G, fr = sh.cook_torrance([0, 0, 1], [-S2, 0, S2], [S2, 0, S2], 0.5, 0.04)
    assert (f"{D[0]:.4g}", f"{F[0]:.4g}", f"{G[0]:.4g}", f"{fr[0]:.4g}") == ("5.093", "0.04207", "0.8022", "0.08594")


def test_f0_from_ior_and_lambert():
    assert sh.f0_from_ior(1.5) == pytest.approx(0.04)
    assert sh.lambert(1.0) == pytest.approx(1 / math.pi)
    np.testing.assert_allclose(sh.lambert(np.array([[0.5, 1.0]], np.float32)), [[0.5 / math.pi, 1 / math.pi]], rtol=1e-7)


def random_hemisphere(rng, n):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[:, 2] = np.abs(d[:, 2])
    return d.astype(np.float32)


def test_reciprocity(isa):
    rng = np.random.default_rng(3)
    l, v = random_hemisphere(rng, 5000), random_hemisphere(rng, 5000)
    rough = rng.uniform(0.05, 1, 5000).astype(np.float32)
    f0 = rng.uniform(0.02, 1, 5000).astype(np.float32)
    n = np.array([0, 0, 1], np.float32)
    a = sh.cook_torrance(n, l, v, rough, f0)[3]
    b = sh.cook_torrance(n, v, l, rough, f0)[3]
    np.testing.assert_allclose(a, b, rtol=2e-6)
    base = rng.uniform(0, 1, (5000, 3)).astype(np.float32)
    metal = rng.uniform(0, 1, 5000).astype(np.float32)
    # (float rounding of n.v n.l in the two orders: a few ulps)
    np.testing.assert_allclose(sh.metal_rough(n, l, v, base, metal, rough), sh.metal_rough(n, v, l, base, metal, rough), rtol=1e-5, atol=1e-12)


def hemisphere_grid(n_theta=256, n_phi=512):
    """Midpoint rule in (cos theta, phi): directions and the solid angle of each cell."""
    mu = (np.arange(n_theta) + 0.5) / n_theta
    phi = (np.arange(n_phi) + 0.5) / n_phi * 2 * np.pi
    mu, phi = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(1 - mu ** 2)
    dirs = np.stack([s * np.cos(phi), s * np.sin(phi), mu], -1).reshape(-1, 3).astype(np.float32)
    return dirs, (1.0 / n_theta) * (2 * np.pi / n_phi), mu.ravel()


def directional_albedo(view_theta, roughness, f0):
    l, dw, cos_l = hemisphere_grid()
    v = np.array([math.sin(view_theta), 0, math.cos(view_theta)], np.float32)
    fr = sh.cook_torrance([0, 0, 1], l, v, roughness, f0)[3].astype(np.float64)
    return float((fr * cos_l).sum() * dw)


@pytest.mark.parametrize("roughness", [0.3, 0.5, 0.8, 1.0])
@pytest.mark.parametrize("f0", [0.04, 0.5, 1.0])
@pytest.mark.parametrize("view_deg", [0, 45, 80])
def test_directional_albedo_at_most_one(roughness, f0, view_deg):
    a = directional_albedo(math.radians(view_deg), roughness, f0)
    assert 0 < a <= 1.0 + 5e-3, a  # the quadrature error of this grid is below 5e-3 here


def test_albedo_bounds_are_tight_enough_to_fail():
    """The integrator can see an energy gain: a BRDF scaled by 1.3 exceeds 1 at F0 = 1."""
    a = directional_albedo(0.0, 0.5, 1.0)
    assert a > 0.75 and 1.3 * a > 1.0


def test_lambert_white_furnace():
    l, dw, cos_l = hemisphere_grid()
    for albedo in (1.0, 0.5, 0.18):
        total = float((sh.lambert(np.full(len(l), albedo, np.float32)).astype(np.float64) * cos_l).sum() * dw)
        assert total == pytest.approx(albedo, rel=1e-4)


def test_metal_rough_energy_split():
    l, dw, cos_l = hemisphere_grid()
    v = np.array([math.sin(0.7), 0, math.cos(0.7)], np.float32)
    for metal in (0.0, 0.5, 1.0):
        f = sh.metal_rough([0, 0, 1], l, v, [1, 1, 1], metal, 0.5).astype(np.float64)
        albedo = (f * cos_l[:, None]).sum(0) * dw
        assert (albedo <= 1 + 5e-3).all(), albedo
    # Metals have no diffuse lobe: at metalness 1 the BRDF equals the Cook-Torrance term with F0 = base.
    base = np.array([0.9, 0.6, 0.2], np.float32)
    f = sh.metal_rough([0, 0, 1], l[:2000], v, base, 1.0, 0.4)
    for c in range(3):
        np.testing.assert_allclose(f[:, c], sh.cook_torrance([0, 0, 1], l[:2000], v, 0.4, float(base[c]))[3], rtol=2e-6, atol=1e-9)


def test_below_horizon_is_zero():
    l = np.array([[0, 0.6, -0.8], [0.6, 0, 0.8]], np.float32)
    v = np.array([[0, 0, 1], [0, 0.6, -0.8]], np.float32)
    D, F, G, fr = sh.cook_torrance([0, 0, 1], l, v, 0.5, 0.04)
    assert (fr == 0).all()
    assert (sh.blinn_phong([0, 0, 1], l[:1], [0, 0, 1], 1.0, 32) == 0).all()


def test_blinn_phong_peak_and_falloff():
    v = np.array([0, 0, 1], np.float32)
    assert sh.blinn_phong([0, 0, 1], v, v, 0.7, 64)[0] == pytest.approx(0.7)
    l = np.array([[math.sin(a), 0, math.cos(a)] for a in (0.1, 0.3)], np.float32)
    val = sh.blinn_phong([0, 0, 1], l, v, 1.0, 64)
    np.testing.assert_allclose(val, np.cos([0.05, 0.15]) ** 64, rtol=1e-5)


def test_tone_mapping_values():
    assert sh.srgb_encode(0.0) == 0.0 and sh.srgb_encode(1.0) == pytest.approx(1.0)
    assert sh.srgb_encode(0.5) == pytest.approx(0.735357, abs=1e-6)
    assert sh.srgb_encode(0.002) == pytest.approx(0.002 * 12.92)  # the linear segment
    x = np.linspace(0, 1, 1001, dtype=np.float32)
    np.testing.assert_allclose(sh.srgb_decode(sh.srgb_encode(x)), x, atol=2e-6)
    np.testing.assert_allclose(sh.reinhard(x), x / (1 + x), rtol=1e-7)
    np.testing.assert_allclose(sh.gamma_encode(x), x ** (1 / 2.2), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(sh.exposure(x, 1.5), x * 2 ** 1.5, rtol=1e-7)
    assert sh.reinhard(np.zeros((2, 3, 4), np.float32)).shape == (2, 3, 4)


def test_isa_variants_bit_identical():
    if gc.supported_isa() == "scalar":
        pytest.skip("CPU without AVX2")
    rng = np.random.default_rng(8)
    l, v = random_hemisphere(rng, 1001), random_hemisphere(rng, 1001)
    rough = rng.uniform(0, 1, 1001).astype(np.float32)
    try:
        gc.set_max_isa("scalar")
        a = sh.cook_torrance([0, 0, 1], l, v, rough, 0.04) + (sh.metal_rough([0, 0, 1], l, v, [0.8, 0.5, 0.1], 0.3, rough),)
        gc.set_max_isa("avx2")
        b = sh.cook_torrance([0, 0, 1], l, v, rough, 0.04) + (sh.metal_rough([0, 0, 1], l, v, [0.8, 0.5, 0.1], 0.3, rough),)
    finally:
        gc.set_max_isa("avx512")
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.view(np.uint32), y.view(np.uint32))


def test_bad_input():
    with pytest.raises(TypeError, match="float32"):
        sh.cook_torrance(np.zeros((4, 3), np.float64), [0, 0, 1], [0, 0, 1], 0.5, 0.04)
    with pytest.raises(ValueError, match="expected 4 or 1"):
        sh.cook_torrance(np.zeros((4, 3), np.float32), np.zeros((3, 3), np.float32), [0, 0, 1], 0.5, 0.04)
    with pytest.raises(ValueError, match="roughness"):
        sh.cook_torrance([0, 0, 1], [0, 0, 1], [0, 0, 1], np.zeros((2, 2), np.float32), 0.04)
    with pytest.raises(TypeError):
        sh.srgb_encode("bright")
