"""gc.Rasterizer: seed Problems 2 and 3, perspective correctness against independent
oracles, clipping, depth, threads, buffers as views, bad input."""

import gc as pygc
import math

import gfxcore as gc
import mesh_data
import numpy as np
import pytest


def clip_at(sx, sy, width, height, w=1.0, z_ndc=0.0):
    """Clip coordinates of screen position (sx, sy) (pixels, y down) with clip w."""
    return [(2 * sx / width - 1) * w, (1 - 2 * sy / height) * w, z_ndc * w, w]


def icosphere(level):
    """The unit icosphere of mesh_data, as float32 vertices and int32 triangles."""
    v, f = mesh_data.icosphere(level)
    return v.astype(np.float32), f


def test_problem2_barycentrics():
    # Screen triangle (0,0), (4,0), (0,3) and point (1,1), shifted by -0.5 px so that
    # pixel (0, 0)'s center is the point.
    r = gc.Rasterizer(16, 16, threads=1)
    pts = np.array([clip_at(-0.5, -0.5, 16, 16), clip_at(3.5, -0.5, 16, 16), clip_at(-0.5, 2.5, 16, 16)], np.float32)
    r.draw(pts, np.array([[0, 1, 2]], np.int32), cull="none")
    assert r.triangle_id[0, 0] == 0
    b1, b2 = (float(x) for x in r.barycentrics[0, 0])
    b0 = 1 - b1 - b2
    assert (round(b0, 4), round(b1, 4), round(b2, 4)) == (0.4167, 0.25, 0.3333)
    # Reconstruction: b0 v0 + b1 v1 + b2 v2 = p.
    assert b1 * 4 == pytest.approx(1.0, abs=1e-6) and b2 * 3 == pytest.approx(1.0, abs=1e-6)


def test_problem3_perspective_correct_attribute():
    # A (w = 2, u = 0) and the edge B-C (w = 10, u = 1); pixel (8, 8) lies at screen
    # parameter t = 0.5 between A and B-C, so u = (0.5 / 10) / (0.5 / 2 + 0.5 / 10) = 1/6.
    size = 16
    pts = np.array([clip_at(0.5, 8.5, size, size, w=2), clip_at(16.5, 0.5, size, size, w=10),
                    clip_at(16.5, 16.5, size, size, w=10)], np.float32)
    u = np.array([[0.0], [1.0], [1.0]], np.float32)
    r = gc.Rasterizer(size, size, threads=1)
    r.draw(pts, np.array([[0, 1, 2]], np.int32), attributes=u, cull="none")
    assert r.triangle_id[8, 8] == 0
    got = float(r.attributes[8, 8, 0])
    assert round(got, 4) == 0.1667 and abs(got - 0.5) > 0.3  # not the naive 0.5
    assert 1 - r.barycentrics[8, 8].sum() == pytest.approx(5 / 6, abs=1e-6)


@pytest.fixture(scope="module")
def sphere():
    return icosphere(3)


def render_sphere(sphere, size=(160, 120), threads=0, reversed_z=False):
    v, f = sphere
    w, h = size
    mvp = (gc.perspective(50, w / h, 0.5, 20, reversed_z=reversed_z) @ gc.look_at([0.4, 0.3, 3.2], [0, 0, 0], [0, 1, 0])
           @ gc.rotate(20, [0, 1, 1]))
    r = gc.Rasterizer(w, h, threads=threads)
    r.clear(0.0 if reversed_z else 1.0)
    st = r.draw(v, f, mvp=mvp, attributes=v, depth_test="greater" if reversed_z else "less")
    return r, mvp, st


def test_interpolated_positions_reproject_to_pixel_centers(sphere, isa):
    """Perspective-correct attributes: the interpolated object-space position of each
    covered pixel, projected back by gc.project, lands on that pixel's center with the
    pixel's stored depth. (Naive screen-space interpolation fails this by pixels.)"""
    r, mvp, st = render_sphere(sphere)
    assert st["fragments"] > 5000
    ys, xs = np.nonzero(r.triangle_id >= 0)
    pos = np.ascontiguousarray(r.attributes[ys, xs])
    back = gc.project(pos, mvp, r.width, r.height)
    np.testing.assert_allclose(back[:, 0], xs + 0.5, atol=2e-3)
    np.testing.assert_allclose(back[:, 1], ys + 0.5, atol=2e-3)
    np.testing.assert_allclose(back[:, 2], r.depth[ys, xs], atol=2e-5)
    # The interpolated points lie on the (flat) triangles: close to the unit sphere.
    radius = np.linalg.norm(pos, axis=1)
    assert radius.max() <= 1 + 1e-5 and radius.min() > 0.95


def test_barycentrics_match_numpy_oracle(sphere):
    r, mvp, _ = render_sphere(sphere)
    v, f = sphere
    ys, xs = np.nonzero(r.triangle_id >= 0)
    tri = f[r.triangle_id[ys, xs]]
    clip = np.concatenate([v, np.ones((len(v), 1), np.float32)], 1).astype(np.float64) @ mvp.T
    sx = (clip[:, 0] / clip[:, 3] + 1) / 2 * r.width
    sy = (1 - clip[:, 1] / clip[:, 3]) / 2 * r.height
    px, py = xs + 0.5, ys + 0.5
    # Screen-space barycentrics, then the perspective correction b_i / w_i, normalized.
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    def area(x0, y0, x1, y1, x2, y2):
        return (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    total = area(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c])
    l1 = area(sx[a], sy[a], px, py, sx[c], sy[c]) / total
    l2 = area(sx[a], sy[a], sx[b], sy[b], px, py) / total
    l0 = 1 - l1 - l2
    q = np.stack([l0 / clip[a, 3], l1 / clip[b, 3], l2 / clip[c, 3]], 1)
    q /= q.sum(1, keepdims=True)
    # The rasterizer works from float32 vertices: the error scales with 1 / screen area
    # (up to 4e-5 on a 1 px^2 sliver at the silhouette, 2e-6 typically).
    err = np.abs(r.barycentrics[ys, xs] - q[:, 1:]).max(1)
    tol = 2e-6 + 4e-5 / np.minimum(np.abs(total) / 2, 1.0)
    assert (err <= tol).all(), float((err / tol).max())
    assert np.percentile(err, 99) < 2e-5


def test_nearer_wins_and_reversed_z_same_ids(sphere):
    a, _, _ = render_sphere(sphere)
    b, _, _ = render_sphere(sphere, reversed_z=True)
    np.testing.assert_array_equal(a.triangle_id, b.triangle_id)
    # Two overlapping quads at different depths, drawn far-then-near and near-then-far.
    quad = lambda z: np.array([clip_at(2, 2, 8, 8, z_ndc=z), clip_at(6, 2, 8, 8, z_ndc=z),
                               clip_at(6, 6, 8, 8, z_ndc=z), clip_at(2, 6, 8, 8, z_ndc=z)], np.float32)
    idx = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    for order in ((0.5, -0.5), (-0.5, 0.5)):
        r = gc.Rasterizer(8, 8, threads=1)
        for z in order:
            r.draw(quad(z), idx, cull="none")
        near_draw = order.index(-0.5)
        assert (r.draw_id[2:6, 2:6] == near_draw).all()
        np.testing.assert_allclose(r.depth[2:6, 2:6], 0.25)


def test_thread_counts_identical(sphere):
    bufs = []
    for threads in (1, 2, 8):
        r, _, _ = render_sphere(sphere, threads=threads)
        assert r.threads == threads
        bufs.append((r.depth.copy(), r.triangle_id.copy(), r.barycentrics.copy(), r.attributes.copy()))
    for other in bufs[1:]:
        for x, y in zip(bufs[0], other):
            np.testing.assert_array_equal(x, y)


def test_camera_inside_a_closed_mesh_covers_every_pixel():
    v, f = icosphere(2)
    mvp = gc.perspective(90, 4 / 3, 0.05, 10) @ gc.look_at([0.1, -0.2, 0.05], [1, 0.3, -0.5], [0, 1, 0])
    r = gc.Rasterizer(64, 48)
    st = r.draw(v, f, mvp=mvp, cull="none")
    assert st["clipped"] > 0  # triangles beside the eye cross the near plane
    assert (r.triangle_id >= 0).all()
    assert np.isfinite(r.depth).all() and (r.depth >= 0).all() and (r.depth <= 1).all()


def test_near_plane_crossing_and_w_nonpositive_vertices():
    # Homogeneous input with w = 0 and w < 0 vertices: clipped, never divided.
    pts = np.array([[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0.9, 0], [-1, -1, 2, -1], [0.3, -0.7, -3, -2]], np.float32)
    tris = np.array([[0, 1, 2], [0, 1, 3], [1, 3, 4], [2, 3, 4], [0, 2, 4]], np.int32)
    r = gc.Rasterizer(50, 40)
    st = r.draw(pts, tris, cull="none")
    assert st["clipped"] >= 3
    assert np.isfinite(r.depth).all() and np.isfinite(r.barycentrics).all()
    ys, xs = np.nonzero(r.triangle_id >= 0)
    assert len(ys) > 0
    assert (r.depth[ys, xs] >= 0).all() and (r.depth[ys, xs] <= 1).all()
    # Perspective-correct barycentrics of a clipped triangle still reconstruct its plane:
    b = r.barycentrics[ys, xs]
    assert (b >= -1e-4).all() and (b.sum(1) <= 1 + 1e-4).all()


def test_huge_coordinates_do_not_wrap():
    big = 3e7
    pts = np.array([[-big, -big, 0, 1], [big, -big, 0, 1], [0, big, 0, 1]], np.float32)
    r = gc.Rasterizer(33, 17)
    st = r.draw(pts, np.array([[0, 1, 2]], np.int32), cull="none")
    assert st["clipped"] == 1
    assert (r.triangle_id == 0).all()  # the screen lies inside this triangle


def test_views_are_zero_copy_and_keep_the_rasterizer_alive(sphere):
    r, _, _ = render_sphere(sphere)
    depth, ids, attrs = r.depth, r.triangle_id, r.attributes
    assert not depth.flags.writeable and depth.dtype == np.float32 and depth.shape == (r.height, r.width)
    assert ids.dtype == np.int32 and attrs.shape == (r.height, r.width, 3)
    assert depth.ctypes.data == r.depth.ctypes.data  # the same memory each time
    expected = depth.copy()
    del r
    pygc.collect()
    np.testing.assert_array_equal(depth, expected)
    assert ids.max() >= 0


def test_attribute_view_survives_clear(sphere):
    r, _, _ = render_sphere(sphere)
    old = r.attributes
    snapshot = old.copy()
    r.clear()
    assert r.attributes.shape == (r.height, r.width, 0)
    np.testing.assert_array_equal(old, snapshot)  # still valid, unchanged
    assert (r.triangle_id == -1).all() and (r.depth == 1).all() and r.draw_count == 0


def test_buffer_views_read_the_cleared_values(sphere):
    # clear() defers its writes while no view of the buffers is alive; a live view (or any
    # view of it) reads the cleared values at once, and views taken later read them too.
    r, _, _ = render_sphere(sphere)
    depth, bary = r.depth, r.barycentrics[10:, :, 1]  # a view of a view keeps the token
    assert (r.triangle_id >= 0).any()
    r.clear(0.5)
    assert (depth == 0.5).all() and (bary == 0).all()
    del depth, bary
    pygc.collect()
    v, f = sphere
    r.draw(v, f, mvp=gc.perspective(50, 4 / 3, 0.5, 20) @ gc.look_at([0, 0, 3], [0, 0, 0], [0, 1, 0]))
    r.clear(0.25)  # no view alive: deferred
    assert (r.depth == 0.25).all() and (r.triangle_id == -1).all() and (r.draw_id == -1).all()
    assert (r.barycentrics == 0).all()


def test_reused_attribute_buffer_reads_as_a_fresh_one(sphere, isa):
    # clear() keeps an attribute buffer nobody views for the next frame; what it held must
    # not show: each frame equals a new rasterizer's, bit for bit, attributes and shading,
    # also where a draw without attributes won pixels; a view keeps its buffer unchanged.
    v, f = sphere
    mvp = gc.perspective(50, 1, 0.5, 20) @ gc.translate(0, 0, -3)
    full = np.array([[-1, -1, 0.5, 1], [3, -1, 0.5, 1], [-1, 3, 0.5, 1]], np.float32)
    frames = [
        [(full, np.full((3, 6), 7.0, np.float32))],
        [(v, np.concatenate([v, v * 0.5], 1))],
        [(full[:, :3] * 0.5, None), (v, np.concatenate([v, v * 0.25], 1))],
    ]
    r = gc.Rasterizer(96, 64)
    for k, frame in enumerate(frames):
        fresh = gc.Rasterizer(96, 64)
        for rr in (r, fresh):
            rr.clear()
            for pos, attr in frame:
                kw = {} if pos.shape[1] == 4 else {"mvp": mvp}
                rr.draw(pos, np.arange(3, dtype=np.int32)[None] if len(pos) == 3 else f, attributes=attr,
                        cull="none", **kw)
            rr.shade(normal=0, position=3, eye=(0, 0, 5), lights=[{"type": "point", "position": (1, 2, 3)}])
        np.testing.assert_array_equal(r.hdr, fresh.hdr)
        np.testing.assert_array_equal(r.attributes, fresh.attributes)
        if k == 1:
            view = r.attributes  # a view: the next clear() must leave this buffer alone
            held = view.copy()
    np.testing.assert_array_equal(view, held)


def test_draws_accumulate_and_uint32_indices(sphere):
    v, f = sphere
    mvp = gc.perspective(50, 1, 0.5, 20) @ gc.translate(0, 0, -3)
    r = gc.Rasterizer(64, 64)
    r.draw(v, f.astype(np.uint32), mvp=mvp @ gc.translate(-0.6, 0, 0))
    r.draw(v, f, mvp=mvp @ gc.translate(0.6, 0, -1))
    assert r.draw_count == 2
    ids = set(np.unique(r.draw_id).tolist())
    assert ids == {-1, 0, 1}


@pytest.mark.parametrize("kwargs, exc, words", [
    ({"positions": np.zeros((3, 3), np.float64)}, TypeError, ["positions", "float32"]),
    ({"positions": np.zeros((3, 5), np.float32)}, ValueError, ["positions", "(N, 3)", "(N, 4)"]),
    ({"positions": np.zeros((3, 3), np.float32), "mvp": None}, ValueError, ["mvp"]),
    ({"indices": np.array([[0, 1, 3]], np.int32)}, IndexError, ["index 3", "3 vertices"]),
    ({"indices": np.array([[0, 1, -1]], np.int32)}, IndexError, ["-1"]),
    ({"indices": np.array([[0, 1, 2]], np.int64)}, TypeError, ["indices", "int32"]),
    ({"indices": np.array([0, 1, 2], np.int32)}, ValueError, ["indices", "dimensions"]),
    ({"positions": np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]], np.float32)}, ValueError, ["not finite"]),
    ({"attributes": np.zeros((2, 1), np.float32)}, ValueError, ["attributes", "row"]),
    ({"attributes": np.array([[0, 0], [0, 0], [0, np.nan]], np.float32)}, ValueError, ["attribute 1 of vertex 2"]),
    ({"attributes": np.array([[0, -np.inf], [0, 0], [0, 0]], np.float32)}, ValueError, ["attribute 1 of vertex 0"]),
    ({"cull": "sideways"}, ValueError, ["cull"]),
    ({"depth_test": "lequal"}, ValueError, ["depth_test"]),
])
def test_bad_input(kwargs, exc, words):
    args = {"positions": np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32),
            "indices": np.array([[0, 1, 2]], np.int32), "mvp": np.eye(4)}
    args.update(kwargs)
    r = gc.Rasterizer(8, 8)
    with pytest.raises(exc) as info:
        r.draw(**args)
    for w in words:
        assert w in str(info.value), str(info.value)
    assert r.draw_count == 0


def test_bad_sizes_and_channel_mismatch():
    with pytest.raises(ValueError):
        gc.Rasterizer(0, 8)
    with pytest.raises(ValueError):
        gc.Rasterizer(8, 100000)
    r = gc.Rasterizer(8, 8)
    pts = np.array([[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]], np.float32)
    idx = np.array([[0, 1, 2]], np.int32)
    r.draw(pts, idx, attributes=np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match="channels"):
        r.draw(pts, idx, attributes=np.zeros((3, 3), np.float32))
