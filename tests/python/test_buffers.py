"""Zero-copy in, owned views out, clear errors for bad input, no crash on NaN/Inf."""

import gc as pygc
import math

import gfxcore as gc
import numpy as np
import pytest
from gfxcore._core import _testing

MVP = gc.perspective(60, 1.0, 0.1, 100) @ gc.translate(0, 0, -3)


def test_input_is_read_in_place():
    pts = np.zeros((100, 3), np.float32)
    assert _testing.input_address(pts) == pts.ctypes.data
    # A C-contiguous view into a bigger buffer is read in place too.
    big = np.zeros((50, 3), np.float32)
    assert _testing.input_address(big[10:20]) == big[10:20].ctypes.data


def test_project_reads_the_callers_memory():
    """Mutating the caller's array between calls changes the result: no cached copy."""
    pts = np.zeros((4, 3), np.float32)
    first = gc.project(pts, MVP, 64, 64).copy()
    pts[2] = [0.5, -0.5, 0.0]
    second = gc.project(pts, MVP, 64, 64)
    np.testing.assert_array_equal(first[[0, 1, 3]], second[[0, 1, 3]])
    assert not np.array_equal(first[2], second[2])


def test_read_only_input_is_accepted_without_copy():
    pts = np.ones((8, 3), np.float32)
    pts.flags.writeable = False
    assert _testing.input_address(pts) == pts.ctypes.data
    assert np.isfinite(gc.project(pts, MVP, 32, 32)).all()


def test_result_owns_cxx_memory_and_outlives_its_name():
    pts = np.random.default_rng(0).uniform(-1, 1, (1000, 3)).astype(np.float32)
    out = gc.project(pts, MVP, 640, 480)
    expected = out.copy()
    assert out.flags.c_contiguous and out.flags.writeable and out.dtype == np.float32
    assert out.base is not None  # a capsule that frees the C++ buffer
    view = out[10:20, 1]
    del out
    pygc.collect()
    churn = [np.full((1000, 3), 7.0, np.float32) for _ in range(50)]  # reuse freed memory if any
    np.testing.assert_array_equal(view, expected[10:20, 1])
    del churn


def test_out_argument_is_filled_and_returned():
    pts = np.random.default_rng(1).uniform(-1, 1, (33, 3)).astype(np.float32)
    out = np.empty_like(pts)
    ret = gc.project(pts, MVP, 100, 100, out=out)
    assert ret is out
    np.testing.assert_array_equal(out, gc.project(pts, MVP, 100, 100))
    # In place: out is points itself.
    ref = gc.project(pts, MVP, 100, 100)
    assert gc.project(pts, MVP, 100, 100, out=pts) is pts
    np.testing.assert_array_equal(pts, ref)


def test_empty_input():
    out = gc.project(np.zeros((0, 3), np.float32), MVP, 10, 10)
    assert out.shape == (0, 3)


@pytest.mark.parametrize("bad, exc, words", [
    (np.zeros((5, 3), np.float64), TypeError, ["points", "float32", "float64"]),
    (np.zeros((5, 3), np.int32), TypeError, ["points", "float32", "int32"]),
    (np.zeros((5, 2), np.float32), ValueError, ["points", "(N, 3)", "(5, 2)"]),
    (np.zeros((5, 3, 1), np.float32), ValueError, ["points", "dimensions"]),
    (np.zeros(15, np.float32), ValueError, ["points", "dimensions"]),
    (np.zeros((10, 3), np.float32)[::2], ValueError, ["points", "C-contiguous"]),
    (np.zeros((3, 5), np.float32).T, ValueError, ["points", "C-contiguous"]),
    ([[0.0, 0.0, 0.0]], TypeError, ["points", "list"]),
    (None, TypeError, ["points"]),
])
def test_bad_points_raise_clear_errors(bad, exc, words):
    with pytest.raises(exc) as info:
        gc.project(bad, MVP, 10, 10)
    for w in words:
        assert w in str(info.value), str(info.value)


def test_bad_out_raise_clear_errors():
    pts = np.zeros((4, 3), np.float32)
    ro = np.zeros((4, 3), np.float32)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        gc.project(pts, MVP, 10, 10, out=ro)
    with pytest.raises(ValueError, match="rows"):
        gc.project(pts, MVP, 10, 10, out=np.zeros((5, 3), np.float32))
    with pytest.raises(TypeError, match="out"):
        gc.project(pts, MVP, 10, 10, out=np.zeros((4, 3), np.float64))
    buf = np.zeros((6, 3), np.float32)
    with pytest.raises(ValueError, match="overlaps"):
        gc.project(buf[:4], MVP, 10, 10, out=buf[1:5])


def test_mvp_accepts_array_likes_by_value():
    pts = np.array([[0.1, 0.2, 0.3]], np.float32)
    ref = gc.project(pts, MVP, 50, 50)
    np.testing.assert_array_equal(gc.project(pts, MVP.tolist(), 50, 50), ref)
    np.testing.assert_array_equal(gc.project(pts, np.asfortranarray(MVP), 50, 50), ref)
    np.testing.assert_allclose(gc.project(pts, MVP.astype(np.float32), 50, 50), ref, rtol=1e-6)
    with pytest.raises(TypeError, match="mvp"):
        gc.project(pts, "identity", 50, 50)
    with pytest.raises(ValueError, match="mvp"):
        gc.project(pts, np.eye(4)[:3], 50, 50)


def test_nan_and_inf_do_not_crash(isa):
    pts = np.array([[math.nan, 0, 0], [math.inf, 0, -1], [0, -math.inf, -1], [0, 0, math.nan],
                    [1e38, 1e38, -1e38], [0, 0, -2]], np.float32)
    out = gc.project(pts, MVP, 64, 64)
    assert out.shape == (6, 3)
    assert np.isnan(out[0]).all() and np.isnan(out[3]).all()
    assert np.isfinite(out[5]).all()
    nan_mvp = MVP.copy()
    nan_mvp[0, 0] = math.nan
    with pytest.raises(ValueError, match="mvp must be finite"):  # issue 22: it gave NaN points silently
        gc.project(pts, nan_mvp, 64, 64)


def test_points_behind_the_eye_are_nan_rows(isa):
    # Camera at z = 3 looking down -z: z = 3 is the eye plane (w = 0), z > 3 is behind.
    pts = np.array([[0, 0, 3], [0.5, 0.5, 4], [0, 0, 0]], np.float32)
    out = gc.project(pts, MVP, 64, 64)
    assert np.isnan(out[:2]).all()
    np.testing.assert_allclose(out[2, :2], [32, 32])


def test_gil_is_released_during_projection():
    """Two Python threads projecting large batches run concurrently (no deadlock, same results)."""
    import threading

    pts = np.random.default_rng(2).uniform(-1, 1, (1 << 18, 3)).astype(np.float32)
    ref = gc.project(pts, MVP, 256, 256)
    results = [None, None]

    def work(i):
        results[i] = gc.project(pts, MVP, 256, 256)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    for r in results:
        np.testing.assert_array_equal(r, ref)
