"""Transforms and gc.project against the seed's worked numbers and a NumPy oracle."""

import math

import gfxcore as gc
import numpy as np
import pytest


def seed_problem1():
    M = gc.translate(1, 0, 0) @ gc.rotate(90, [0, 0, 1])
    V = gc.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    P = gc.perspective(60, 1.5, 1.0, 50.0)
    return M, V, P


def oracle(points, mvp, width, height):
    """float64 NumPy reference of gc.project."""
    h = np.concatenate([points.astype(np.float64), np.ones((len(points), 1))], axis=1)
    clip = h @ np.asarray(mvp, np.float64).T
    ndc = clip[:, :3] / clip[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height, (ndc[:, 2] + 1) / 2], axis=1), clip[:, 3]


def test_problem1_matrices_and_clip():
    M, V, P = seed_problem1()
    assert M.dtype == np.float64 and M.shape == (4, 4)
    np.testing.assert_array_equal(M, [[0, -1, 0, 1], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(V, gc.translate(0, 0, -5))
    assert round(P[0, 0], 4) == 1.1547 and round(P[1, 1], 4) == 1.7321
    assert round(P[2, 2], 4) == -1.0408 and round(P[2, 3], 4) == -2.0408 and P[3, 2] == -1
    world = M @ [0.5, 0.25, 0, 1]
    np.testing.assert_array_equal(world, [0.75, 0.5, 0, 1])
    clip = P @ V @ M @ [0.5, 0.25, 0, 1]
    assert tuple(np.round(clip, 4)) == (0.8660, 0.8660, 3.1633, 5.0)
    assert tuple(np.round(clip[:3] / clip[3], 4)) == (0.1732, 0.1732, 0.6327)


def test_problem1_project(isa):
    M, V, P = seed_problem1()
    out = gc.project(np.array([[0.5, 0.25, 0.0]], np.float32), P @ V @ M, 1920, 1080)
    assert out.dtype == np.float32 and out.shape == (1, 3)
    x, y, d = (float(v) for v in out[0])
    assert (round(x, 1), round(y, 1), round(d, 4)) == (1126.3, 446.5, 0.8163)


def stored_depth_f64(P, ze):
    c = P @ [0.0, 0.0, ze, 1.0]
    return (c[2] / c[3] + 1) / 2


def test_problem4_depth_table_and_ratio(isa):
    P = gc.perspective(60, 1.5, 1.0, 50.0)
    # Exactly, in float64:
    assert [round(stored_depth_f64(P, z), 3) for z in (-1, -2, -10, -50)] == [0.0, 0.510, 0.918, 1.0]
    near = stored_depth_f64(P, -1.1) - stored_depth_f64(P, -1)
    far = stored_depth_f64(P, -49.1) - stored_depth_f64(P, -49)
    assert round(near, 5) == 0.09276 and f"{far:.2e}" == "4.24e-05"
    # Exactly 49 * 49.1 / 1.1 = 2187.18; the seed's "about 2190" to three significant figures.
    assert near / far == pytest.approx(49 * 49.1 / 1.1, rel=1e-9) and float(f"{near / far:.3g}") == 2190
    # Through the float32 vertex stage (camera at the origin): same table.
    pts = np.array([[0, 0, z] for z in (-1, -2, -10, -50, -1.1, -49, -49.1)], np.float32)
    d = gc.project(pts, P, 1920, 1080)[:, 2].astype(np.float64)
    assert [round(v, 3) for v in d[:4]] == [0.0, 0.510, 0.918, 1.0]
    ratio = (d[4] - d[0]) / (d[6] - d[5])
    assert abs(ratio - 2190) < 0.01 * 2190  # float32 depths near 1 are spaced 6e-8


def test_reversed_z_and_infinite_far(isa):
    fwd = gc.perspective(60, 1.5, 1.0, 50.0)
    rev = gc.perspective(60, 1.5, 1.0, 50.0, reversed_z=True)
    pts = np.array([[0, 0, z] for z in (-1, -2, -10, -50)], np.float32)
    df = gc.project(pts, fwd, 8, 8)[:, 2]
    dr = gc.project(pts, rev, 8, 8)[:, 2]
    np.testing.assert_allclose(dr, 1 - df, atol=1e-6)
    assert dr[0] == pytest.approx(1.0) and dr[-1] == pytest.approx(0.0, abs=1e-7)
    assert np.all(np.diff(dr) < 0)  # nearer is greater
    inf_f = gc.perspective(60, 1.5, 1.0, math.inf)
    inf_r = gc.perspective(60, 1.5, 1.0, math.inf, reversed_z=True)
    np.testing.assert_allclose(inf_f, gc.perspective(60, 1.5, 1.0, 1e15), atol=1e-12)
    far = np.array([[0, 0, -1e6], [0, 0, -1e30]], np.float32)
    assert np.all(gc.project(far, inf_f, 8, 8)[:, 2] <= 1) and gc.project(far, inf_f, 8, 8)[1, 2] == 1.0
    dr_far = gc.project(far, inf_r, 8, 8)[:, 2]
    np.testing.assert_allclose(dr_far, [1e-6, 1e-30], rtol=1e-6)  # near / w, full float precision


def test_reversed_z_resolves_distant_surfaces(isa):
    """Two surfaces 1 unit apart at 10,000 units (near 0.1): the true depth difference, 1e-9,
    is below float32's spacing near 1 (6e-8), so forward Z loses it in rounding noise;
    reversed-Z (depth = near / w, values near 0) measures it to 0.1%."""
    pts = np.array([[0, 0, -10000], [0, 0, -10001]], np.float32)
    exact = 0.1 / 10000 - 0.1 / 10001
    fwd = gc.project(pts, gc.perspective(60, 1, 0.1, math.inf), 8, 8)[:, 2].astype(np.float64)
    rev = gc.project(pts, gc.perspective(60, 1, 0.1, math.inf, reversed_z=True), 8, 8)[:, 2].astype(np.float64)
    assert abs((fwd[1] - fwd[0]) - exact) > 10 * exact
    assert (rev[0] - rev[1]) / exact == pytest.approx(1.0, rel=1e-3)


def test_frustum_orthographic_and_viewport_corners():
    t = math.tan(math.radians(30))
    np.testing.assert_allclose(gc.frustum(-1.5 * t, 1.5 * t, -t, t, 1, 50), gc.perspective(60, 1.5, 1, 50), atol=1e-12)
    O = gc.orthographic(-2, 2, -1, 1, 0.5, 10)
    corners = np.array([[-2, 1, -0.5], [2, -1, -10]], np.float32)
    s = gc.project(corners, O, 400, 200)
    np.testing.assert_allclose(s, [[0, 0, 0], [400, 200, 1]], atol=1e-4)
    Or = gc.orthographic(-2, 2, -1, 1, 0.5, 10, reversed_z=True)
    np.testing.assert_allclose(gc.project(corners, Or, 400, 200)[:, 2], [1, 0], atol=1e-6)


def test_look_at_rotate_scale():
    V = gc.look_at([1, 2, 3], [4, -2, 3], [0, 0, 1])
    np.testing.assert_allclose(V @ [1, 2, 3, 1], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(V @ [4, -2, 3, 1], [0, 0, -5, 1], atol=1e-12)
    R = V[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    Rz = gc.rotate(30, np.array([0, 0, 3.0]))
    np.testing.assert_allclose(Rz @ [1, 0, 0, 1], [math.cos(math.pi / 6), math.sin(math.pi / 6), 0, 1], atol=1e-15)
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    Rg = gc.rotate(47, axis)
    np.testing.assert_allclose(Rg[:3, :3] @ axis, axis, atol=1e-15)  # the axis is fixed
    np.testing.assert_allclose(gc.rotate(-47, axis), np.linalg.inv(Rg), atol=1e-14)
    np.testing.assert_array_equal(gc.scale(2), np.diag([2, 2, 2, 1.0]))
    np.testing.assert_array_equal(gc.scale(1, 2, 3), np.diag([1, 2, 3, 1.0]))
    np.testing.assert_array_equal(gc.translate(1, 2, 3)[:3, 3], [1, 2, 3])


@pytest.mark.parametrize("call", [
    lambda: gc.perspective(0, 1, 1, 2),
    lambda: gc.perspective(60, -1, 1, 2),
    lambda: gc.perspective(60, 1, 0, 2),
    lambda: gc.perspective(60, 1, 2, 1),
    lambda: gc.perspective(math.nan, 1, 1, 2),
    lambda: gc.frustum(1, 1, 0, 1, 1, 2),
    lambda: gc.orthographic(0, 1, 0, 1, 1, 1),
    lambda: gc.look_at([0, 0, 0], [0, 0, 0], [0, 1, 0]),
    lambda: gc.look_at([0, 0, 0], [0, 2, 0], [0, 1, 0]),
    lambda: gc.look_at([0, 0], [0, 2, 0], [0, 1, 0]),
    lambda: gc.rotate(10, [0, 0, 0]),
    lambda: gc.project(np.zeros((2, 3), np.float32), np.eye(4), 0, 10),
    lambda: gc.project(np.zeros((2, 3), np.float32), np.eye(3), 10, 10),
])
def test_invalid_arguments_raise_value_error(call):
    with pytest.raises(ValueError):
        call()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_project_refuses_a_non_finite_mvp(isa, bad):  # issue 22: NaN gave NaN points silently
    mvp = np.eye(4)
    mvp[2, 1] = bad
    with pytest.raises(ValueError, match=r"mvp must be finite.*\(2, 1\)"):
        gc.project(np.zeros((3, 3), np.float32), mvp, 8, 8)
    with pytest.raises(ValueError, match="mvp must be finite"):
        gc.project(np.zeros((0, 3), np.float32), mvp, 8, 8)


def test_project_matches_numpy_oracle(isa):
    rng = np.random.default_rng(5)
    pts = rng.uniform(-2, 2, size=(10_007, 3)).astype(np.float32)
    mvp = gc.perspective(50, 16 / 9, 0.5, 20) @ gc.look_at([1, 1, 6], [0, 0.5, 0], [0, 1, 0]) @ gc.rotate(25, [1, 1, 0])
    got = gc.project(pts, mvp, 1280, 720)
    want, w = oracle(pts, mvp, 1280, 720)
    front = w > 0
    scale = np.abs(want[front]) + np.array([1280, 720, 1])
    assert np.all(np.abs(got[front] - want[front]) <= 2e-6 * scale)
    assert np.all(np.isnan(got[~front]))


def test_isa_variants_bit_identical():
    """The AVX2 and scalar kernels round identically (the same operations in the same order)."""
    if gc.supported_isa() == "scalar":
        pytest.skip("CPU without AVX2")
    rng = np.random.default_rng(9)
    pts = rng.uniform(-3, 3, size=(4099, 3)).astype(np.float32)
    pts[::17, 1] = np.nan
    pts[::23, 2] = np.inf
    pts[::29, 0] = -np.inf
    mvp = gc.perspective(70, 1.3, 0.1, 100) @ gc.look_at([0.3, 0.2, 4], [0, 0, 0], [0, 1, 0])
    try:
        gc.set_max_isa("scalar")
        a = gc.project(pts, mvp, 800, 600)
        gc.set_max_isa("avx2")
        b = gc.project(pts, mvp, 800, 600)
    finally:
        gc.set_max_isa("avx512")
    # Identical floats; NaN wherever either is NaN (NaN sign and payload are not compared:
    # they depend on which instruction produced the NaN).
    nan = np.isnan(a)
    np.testing.assert_array_equal(nan, np.isnan(b))
    np.testing.assert_array_equal(a[~nan].view(np.uint32), b[~nan].view(np.uint32))
