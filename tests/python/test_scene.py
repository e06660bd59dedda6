"""Scenes (native and Embree backends) against NumPy oracles, the seed's numbers and each
other, on random scenes and the bundled Stanford meshes."""

import math

import gfxcore as gc
import numpy as np
import pytest

import mesh_data

HAVE_EMBREE = gc.build_info()["embree"] != ""
BACKENDS = ["native", pytest.param("embree", marks=pytest.mark.skipif(not HAVE_EMBREE, reason="no Embree"))]


@pytest.fixture(params=BACKENDS)
def backend(request):
    return request.param


def soup(n, seed, extent=10.0, size=0.5):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-extent, extent, (n, 1, 3))
    V = (c + rng.uniform(-size, size, (n, 3, 3))).reshape(-1, 3).astype(np.float32)
    return V, np.arange(3 * n, dtype=np.int32).reshape(n, 3)


def rays(n, seed, extent=12.0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-extent, extent, (n, 3)).astype(np.float32),
            rng.normal(size=(n, 3)).astype(np.float32))


def test_seed_moller_trumbore_example():
    t, u, v = gc.intersect_triangle([0.5, 0.5, 0], [0, 0, -1], [0, 0, -3], [2, 0, -4], [0, 2, -4])
    assert (t, u, v) == (3.5, 0.25, 0.25)
    p = (1 - u - v) * np.array([0, 0, -3.0]) + u * np.array([2, 0, -4.0]) + v * np.array([0, 2, -4.0])
    np.testing.assert_array_equal(p, [0.5, 0.5, -3.5])
    assert gc.intersect_triangle([0.5, 0.5, 0], [0, 0, -1], [0, 0, -3], [2, 0, -4], [0, 2, -4], tfar=3.0) is None
    assert gc.intersect_triangle([3, 3, 0], [0, 0, -1], [0, 0, -3], [2, 0, -4], [0, 2, -4]) is None


def test_seed_example_through_a_scene(backend):
    s = gc.Scene(backend)
    s.add_mesh(np.array([[0, 0, -3], [2, 0, -4], [0, 2, -4]], np.float32), np.array([[0, 1, 2]], np.int32))
    s.commit()
    h = s.intersect(np.array([[0.5, 0.5, 0]], np.float32), np.array([[0, 0, -1]], np.float32))
    assert (h.prim_id[0], h.geom_id[0], h.inst_id[0]) == (0, 0, -1)
    if backend == "native":
        # Our Moller-Trumbore reproduces the seed's digits exactly.
        assert (h.t[0], h.u[0], h.v[0]) == (3.5, 0.25, 0.25)
    else:
        # Embree's kernels differ by ISA (its AVX2 path gives 3.4999998 and 0.24999999 on a
        # Zen 3, its AVX-512 path the exact values): a few ulp, not bit-exactness.
        np.testing.assert_allclose([h.t[0], h.u[0], h.v[0]], [3.5, 0.25, 0.25], rtol=4e-7)
    n = np.cross([2, 0, -1], [0, 2, -1]) / np.linalg.norm(np.cross([2, 0, -1], [0, 2, -1]))
    np.testing.assert_allclose(h.normal[0], n, atol=1e-6)


def test_closest_hit_matches_numpy_brute_force(backend):
    V, F = soup(1500, 1)
    o, d = rays(600, 2)
    s = gc.Scene(backend)
    s.add_mesh(V, F)
    s.commit()
    h = s.intersect(o, d)
    t_ref, p_ref = mesh_data.brute_force(o, d, V, F)
    agree = h.prim_id == p_ref
    assert agree.mean() >= 0.995, np.flatnonzero(~agree)
    hit = agree & (p_ref >= 0)
    assert hit.sum() > 40
    np.testing.assert_allclose(h.t[hit], t_ref[hit], rtol=1e-5)
    assert np.all(np.isinf(h.t[p_ref < 0] if agree[p_ref < 0].all() else h.t[agree & (p_ref < 0)]))
    np.testing.assert_array_equal(s.occluded(o, d), h.prim_id >= 0)
    # tfar per ray cuts hits off; tnear beyond the hit skips it.
    tfar = np.where(hit, t_ref * 0.999, np.inf).astype(np.float32)
    h2 = s.intersect(o, d, tfar=tfar)
    assert np.all(h2.prim_id[hit] != h.prim_id[hit])
    assert not s.occluded(o[hit], d[hit], 0.0, tfar[hit]).all() or hit.sum() == 0


def test_spheres_and_instances_match_numpy(backend):
    rng = np.random.default_rng(3)
    C = rng.uniform(-5, 5, (200, 3)).astype(np.float32)
    R = rng.uniform(0.1, 0.6, 200).astype(np.float32)
    s = gc.Scene(backend)
    g = s.add_spheres(C, R)
    T = gc.translate(1, 2, 3) @ gc.rotate(40, [1, 2, 0]) @ gc.scale(2, 1, 0.5)
    i = s.add_instance(g, T)
    s.commit()
    o, d = rays(3000, 4, extent=8)
    h = s.intersect(o, d)
    # Reference: rays into object space in float64, analytic nearest root >= 0.
    Ti = np.linalg.inv(T)
    oo = o @ Ti[:3, :3].T + Ti[:3, 3]
    dd = d @ Ti[:3, :3].T
    m = oo[:, None, :] - C[None].astype(np.float64)
    a = np.einsum("ij,ij->i", dd, dd)[:, None]
    b = np.einsum("ikj,ij->ik", m, dd)
    c = np.einsum("ikj,ikj->ik", m, m) - R.astype(np.float64) ** 2
    disc = b * b - a * c
    with np.errstate(invalid="ignore"):
        t0 = (-b - np.sqrt(disc)) / a
        t1 = (-b + np.sqrt(disc)) / a
    t = np.where(t0 >= 0, t0, np.where(t1 >= 0, t1, np.inf))
    t[~(disc >= 0)] = np.inf
    ref_t, ref_p = t.min(axis=1), np.where(np.isfinite(t.min(axis=1)), t.argmin(axis=1), -1)
    agree = h.prim_id == ref_p
    assert agree.mean() > 0.999 and (ref_p >= 0).sum() > 300
    hit = agree & (ref_p >= 0)
    np.testing.assert_allclose(h.t[hit], ref_t[hit], rtol=1e-4)
    assert np.all(h.inst_id[hit] == i) and np.all(h.geom_id[hit] == g) and np.all(h.u == 0)
    # World normal: unit, and the inverse-transpose image of (p - c) / R.
    p_obj = oo[hit] + h.t[hit, None] * dd[hit]
    n_obj = (p_obj - C[ref_p[hit]]) / R[ref_p[hit], None]
    n_w = n_obj @ Ti[:3, :3]
    n_w /= np.linalg.norm(n_w, axis=1, keepdims=True)
    np.testing.assert_allclose(h.normal[hit], n_w, atol=2e-4)
    # Moving the instance: only the top level changes.
    s.set_transform(i, gc.translate(100, 0, 0))
    s.commit()
    assert (s.intersect(o, d).prim_id >= 0).sum() < (ref_p >= 0).sum() / 10


def test_uninstanced_and_instanced_geometry(backend):
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    s = gc.Scene(backend)
    m = s.add_mesh(V, np.array([[0, 1, 2]], np.uint32))
    s.commit()
    o = np.array([[0.2, 0.2, 1], [5.2, 0.2, 1]], np.float32)
    d = np.array([[0, 0, -1], [0, 0, -1]], np.float32)
    assert list(s.intersect(o, d).prim_id) == [0, -1]
    s.add_instance(m, gc.translate(5, 0, 0))
    with pytest.raises(ValueError, match="commit"):
        s.intersect(o, d)
    s.commit()
    h = s.intersect(o, d)
    assert list(h.prim_id) == [-1, 0] and list(h.inst_id) == [-1, 0]
    assert s.stats()["traced_instances"] == 1


def test_refit_equals_rebuild(backend):
    V, F = soup(2000, 5)
    o, d = rays(3000, 6)
    s = gc.Scene(backend)
    m = s.add_mesh(V, F)
    s.commit()
    V2 = (V * np.float32(1.2) + np.sin(V)).astype(np.float32)
    s.update_vertices(m, V2)
    s.commit()
    fresh = gc.Scene(backend)
    fresh.add_mesh(V2, F)
    fresh.commit()
    a, b = s.intersect(o, d), fresh.intersect(o, d)
    np.testing.assert_array_equal(a.prim_id, b.prim_id)
    np.testing.assert_array_equal(a.t, b.t)


def test_threads_do_not_change_results(backend):
    V, F = soup(20000, 7)
    o, d = rays(20000, 8)
    out = []
    for threads in (1, 2):
        s = gc.Scene(backend, threads=threads)
        assert s.threads == threads
        s.add_mesh(V, F)
        s.commit()
        out.append(s.intersect(o, d))
    for name in ("t", "u", "v", "prim_id", "normal"):
        np.testing.assert_array_equal(getattr(out[0], name), getattr(out[1], name))


def test_nan_and_degenerate_rays_miss(backend):
    V, F = soup(200, 9, extent=1, size=1)
    s = gc.Scene(backend)
    s.add_mesh(V, F)
    s.commit()
    o = np.array([[np.nan, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 5], [0, 0, 0]], np.float32)
    d = np.array([[0, 0, 1], [0, 0, 0], [np.nan, 0, 1], [0, 0, -1], [1, 0, 0]], np.float32)
    h = s.intersect(o, d)
    assert list(h.prim_id[:3]) == [-1, -1, -1] and np.all(np.isinf(h.t[:3]))
    assert h.prim_id[3] >= 0 and h.prim_id[4] >= 0
    h = s.intersect(o, d, tnear=np.float32([0, 0, 0, np.nan, 2]), tfar=np.float32([1, 1, 1, 1, 1]))
    assert h.prim_id[3] == -1
    assert not s.occluded(o[:3], d[:3]).any()


def test_watertight_icosphere_far_from_origin(backend):
    V, F = mesh_data.icosphere(5)  # 20,480 triangles
    center = np.array([1e5, 1e5, -1e5])
    Vf = (center + 1000 * V).astype(np.float32)
    s = gc.Scene(backend)
    s.add_mesh(Vf, F)
    s.commit()
    rng = np.random.default_rng(10)
    n = 200_000
    o = (center + rng.uniform(-500, 500, (n, 3))).astype(np.float32)
    d = rng.normal(size=(n, 3)).astype(np.float32)
    misses = int((s.intersect(o, d).prim_id < 0).sum())
    print(f"{backend}: {misses} of {n} rays from inside missed")
    assert misses <= 2e-5 * n
    if backend == "native":
        assert misses == 0


def _coplanar(V, F, pa, pb):
    """Whether triangles pa[i] and pb[i] lie in one plane (overlapping coincident surfaces)."""
    def plane(p):
        A, B, C = (V[F[p, k]].astype(np.float64) for k in range(3))
        n = np.cross(B - A, C - A)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return n, (n * A).sum(1)
    na, da = plane(pa)
    nb, db = plane(pb)
    cos = (na * nb).sum(1)
    return (np.abs(np.abs(cos) - 1) < 1e-4) & (np.abs(da - np.sign(cos) * db) < 1e-4 * (1 + np.abs(da)))


def _agreement(V, F, o, d, name):
    """Rays on which the backends disagree: hit/miss, prim_id (a duplicated face, the same
    three vertices listed twice, counts as the same primitive; so do the neighbour across a
    shared edge and a coplanar, overlapping face when both report the same t: the ray hit
    the edge, or a surface modelled twice, and either primitive is the nearest), or
    t beyond 1e-5 relative to max(t, 1) (t in units of |d|; near t = 0 the two backends'
    float roundings differ by a fixed absolute amount). Each class is counted and printed."""
    hs = []
    for b in ("native", "embree"):
        s = gc.Scene(b)
        s.add_mesh(V, F)
        s.commit()
        hs.append(s.intersect(o, d))
    a, b = hs
    key = np.sort(F, axis=1)
    same_prim = a.prim_id == b.prim_id
    both = (a.prim_id >= 0) & (b.prim_id >= 0) & ~same_prim
    dup = np.zeros_like(same_prim)
    ka, kb = key[a.prim_id[both]], key[b.prim_id[both]]
    dup[both] = np.all(ka == kb, axis=1)
    shared = (ka[:, :, None] == kb[:, None, :]).any(axis=2).sum(axis=1)
    edge = np.zeros_like(same_prim)
    edge[both] = (shared == 2)
    with np.errstate(invalid="ignore"):
        close = (a.prim_id < 0) | (np.abs(a.t - b.t) <= 1e-5 * np.maximum(a.t, 1))
    edge &= close
    coplanar = np.zeros_like(same_prim)
    rest = both & ~dup & ~edge & close
    if rest.any():
        coplanar[rest] = _coplanar(V, F, a.prim_id[rest], b.prim_id[rest])
    bad = int((~((same_prim | dup | edge | coplanar) & close)).sum())
    print(f"{name}: {bad} of {len(o)} rays disagree ({int((a.prim_id >= 0).sum())} hits; "
          f"{int((~same_prim).sum())} with different prim_id: {int(dup.sum())} duplicated faces, "
          f"{int(edge.sum())} hits on a shared edge, {int(coplanar.sum())} ties on coplanar overlapping faces)")
    return bad, int((a.prim_id >= 0).sum())


def _camera_rays(V, n, seed):
    """Rays from outside the bounds toward random points inside them, plus a few incoherent ones."""
    rng = np.random.default_rng(seed)
    lo, hi = V.min(0), V.max(0)
    c, r = (lo + hi) / 2, np.linalg.norm(hi - lo)
    eye = c + r * rng.normal(size=(n, 3)) / 1.0
    target = rng.uniform(lo, hi, (n, 3))
    return eye.astype(np.float32), (target - eye).astype(np.float32)


@pytest.mark.skipif(not HAVE_EMBREE, reason="no Embree")
def test_native_agrees_with_embree_on_random_scene():
    V, F = soup(20000, 11)
    o, d = rays(100_000, 12)
    bad, hits = _agreement(V, F, o, d, "random scene")
    assert hits > 10_000 and bad <= 1e-4 * len(o)


@pytest.mark.skipif(not HAVE_EMBREE, reason="no Embree")
def test_native_agrees_with_embree_on_bunny():
    V, F = mesh_data.bunny()
    assert V.shape == (8171, 3) and F.shape == (16301, 3)
    o, d = _camera_rays(V, 100_000, 13)
    bad, hits = _agreement(V, F, o, d, "bunny")
    assert hits > 20_000 and bad <= 1e-4 * len(o)


@pytest.mark.skipif(not HAVE_EMBREE, reason="no Embree")
def test_native_agrees_with_embree_on_armadillo(tmp_path):
    V, F = mesh_data.armadillo(tmp_path)
    assert V.shape == (172974, 3) and F.shape == (345944, 3)
    o, d = _camera_rays(V, 100_000, 14)
    bad, hits = _agreement(V, F, o, d, "armadillo")
    assert hits > 20_000 and bad <= 1e-4 * len(o)


@pytest.mark.skipif(not HAVE_EMBREE, reason="no Embree")
@pytest.mark.parametrize("name", ["conference", "lost_empire"])
def test_native_agrees_with_embree_on_interiors(name):
    """McGuire's interiors: the conference room (many materials, thin geometry) and Lost
    Empire (axis-aligned, coplanar, many shared edges), seen from outside."""
    V, F = getattr(mesh_data, name)()
    assert len(F) > 200_000
    o, d = _camera_rays(V, 100_000, 16)
    bad, hits = _agreement(V.astype(np.float32), F, o, d, name)
    assert hits > 20_000 and bad <= 1e-4 * len(o)


def test_bunny_matches_brute_force_sample():
    V, F = mesh_data.bunny()
    o, d = _camera_rays(V, 300, 15)
    s = gc.Scene()
    s.add_mesh(V, F)
    s.commit()
    h = s.intersect(o, d)
    t_ref, p_ref = mesh_data.brute_force(o, d, V, F)
    assert (h.prim_id == p_ref).mean() >= 0.99 and (p_ref >= 0).sum() > 50


def test_ply_reader_rejects_truncated_files(tmp_path):
    src = (mesh_data.DATA / "stanford-bunny" / "bun_zipper_res2.ply").read_bytes()
    cut = tmp_path / "cut.ply"
    cut.write_bytes(src[: len(src) // 2])
    with pytest.raises(mesh_data.PlyError, match="truncated"):
        mesh_data.read_ply(cut)
    mesh_data.armadillo(tmp_path)
    big = (tmp_path / "Armadillo.ply").read_bytes()
    (tmp_path / "cut2.ply").write_bytes(big[:-7])
    with pytest.raises(mesh_data.PlyError, match="cut2.ply: truncated in element 'face'"):
        mesh_data.read_ply(tmp_path / "cut2.ply")
    (tmp_path / "junk.ply").write_bytes(b"not a ply")
    with pytest.raises(mesh_data.PlyError):
        mesh_data.read_ply(tmp_path / "junk.ply")


def test_hits_are_owned_views_and_inputs_are_not_copied():
    V, F = soup(10, 16)
    s = gc.Scene()
    s.add_mesh(V, F)
    s.commit()
    o, d = rays(5, 17)
    h = s.intersect(o, d)
    t, n = h.t, h.normal
    assert t.dtype == np.float32 and t.shape == (5,) and n.shape == (5, 3) and h.prim_id.dtype == np.int32
    assert not t.flags.owndata and len(h) == 5
    del h
    assert np.isfinite(t).sum() + np.isinf(t).sum() == 5  # still valid after the Hits object is gone
    occ = s.occluded(o, d)
    assert occ.dtype == np.bool_ and occ.shape == (5,)


@pytest.mark.parametrize("call, exc", [
    (lambda s, o, d: s.intersect(o.astype(np.float64), d), TypeError),
    (lambda s, o, d: s.intersect(o[:, :2].copy(), d), ValueError),
    (lambda s, o, d: s.intersect(o[::2], d[::2]), ValueError),
    (lambda s, o, d: s.intersect(o, d[:3]), ValueError),
    (lambda s, o, d: s.intersect(o, d, tfar=np.ones(3, np.float32)), ValueError),
    (lambda s, o, d: s.intersect(o, d, tnear="0"), TypeError),
    (lambda s, o, d: s.occluded(list(o), d), TypeError),
    (lambda s, o, d: s.add_mesh(np.zeros((3, 3), np.float32), np.array([[0, 1, 3]], np.int32)), IndexError),
    (lambda s, o, d: s.add_mesh(np.zeros((3, 3), np.float32), np.array([[0, -1, 2]], np.int32)), IndexError),
    (lambda s, o, d: s.add_mesh(np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int64)), TypeError),
    (lambda s, o, d: s.add_spheres(np.zeros((2, 3), np.float32), np.ones(3, np.float32)), ValueError),
    (lambda s, o, d: s.add_instance(5, np.eye(4)), IndexError),
    (lambda s, o, d: s.add_instance(0, np.eye(3)), ValueError),
    (lambda s, o, d: s.add_instance(0, np.diag([1, 1, 0, 1.0])), ValueError),
    (lambda s, o, d: s.set_transform(3, np.eye(4)), IndexError),
    (lambda s, o, d: s.update_vertices(0, np.zeros((2, 3), np.float32)), ValueError),
    (lambda s, o, d: gc.Scene("optix"), ValueError),
    (lambda s, o, d: gc.Scene(threads=-1), ValueError),
    (lambda s, o, d: gc.Scene(build="fast"), ValueError),
    (lambda s, o, d: gc.Scene(bins=1), ValueError),
])
def test_bad_inputs_raise(call, exc):
    s = gc.Scene()
    s.add_mesh(*soup(4, 18))
    s.commit()
    o, d = rays(6, 19)
    with pytest.raises(exc):
        call(s, o, d)


def test_query_before_commit_and_empty_scene_raise():
    s = gc.Scene()
    o, d = rays(2, 20)
    with pytest.raises(ValueError, match="commit"):
        s.intersect(o, d)
    with pytest.raises(ValueError, match="no geometry"):
        s.commit()


def test_stats_and_sweep_builder():
    V, F = soup(5000, 21)
    costs = {}
    for build in ("binned", "sweep"):
        s = gc.Scene(build=build)
        s.add_mesh(V, F)
        s.commit()
        st = s.stats()
        b = st["bottom"][0]
        assert st["backend"] == "native" and st["geometries"] == 1 and b["primitives"] == 5000
        assert b["node_count"] == 2 * b["leaf_count"] - 1 and b["max_leaf_size"] <= 8
        # The traced tree is the binary one collapsed to 8 children per node.
        assert 0 < b["wide_node_count"] < b["node_count"] - b["leaf_count"]
        costs[build] = b["sah_cost"]
    assert costs["sweep"] <= costs["binned"] * 1.01


def test_top_level_has_one_instance_per_leaf():
    # So that the 8-wide node test culls every instance a ray misses before the ray is
    # carried into it; hits are those of the instances traced one by one.
    s = gc.Scene()
    m = s.add_mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), np.array([[0, 1, 2]], np.int32))
    for k in range(20):
        s.add_instance(m, gc.translate(3 * k, 0, 0))
    s.commit()
    top = s.stats()["top"]
    assert top["leaf_count"] == 20 and top["max_leaf_size"] == 1
    o = np.array([[3 * k + 0.25, 0.25, 1] for k in range(20)], np.float32)
    h = s.intersect(o, np.tile(np.array([[0, 0, -1]], np.float32), (20, 1)))
    assert list(h.inst_id) == list(range(20)) and np.all(h.t == 1)
