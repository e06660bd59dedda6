"""Threads attacking one object (issue 22, "Hardening"): mutations while other threads
query, inputs rewritten during a call, worker counts past the maximum. Each attack runs in
a child process, so that a crash or a hang fails its test (with the exit status) instead
of the whole run; the child checks its results against what the scene must hold."""

import subprocess
import sys
import textwrap

import gfxcore as gc
import numpy as np
import pytest

BACKENDS = ["native"] + (["embree"] if gc.build_info()["embree"] else [])


def run_attack(code, timeout=120):
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    assert r.stdout.strip().endswith("ok"), r.stdout[-2000:]
    return r.stdout


# A plane z = height made of a 120 x 120 grid, and rays straight down onto it from z = 1:
# every hit of one batch is at t = 1 - height of one committed height (no torn batch).
PLANE = """
import threading, time
import numpy as np
import gfxcore as gc
n = 120
xy = np.stack(np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n)), -1).reshape(-1, 2)
def plane(h):
    return np.concatenate([xy, np.full((len(xy), 1), h)], 1).astype(np.float32)
quads = np.array([[y * n + x, y * n + x + 1, y * n + x + n, y * n + x + 1, y * n + x + n + 1, y * n + x + n]
                  for y in range(n - 1) for x in range(n - 1)], np.int32).reshape(-1, 3)
rng = np.random.default_rng(22)
rays = 100_000
o = np.concatenate([rng.uniform(-0.99, 0.99, (rays, 2)), np.ones((rays, 1))], 1).astype(np.float32)
d = np.tile(np.array([[0, 0, -1]], np.float32), (rays, 1))
"""


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mutation", ["update_vertices", "rebuild", "set_transform"])
def test_scene_mutations_while_other_threads_query(backend, mutation):
    run_attack(PLANE + f"""
heights = [0.0, -0.25, -0.5, -0.75]
s = gc.Scene(backend="{backend}", threads=2)
m = s.add_mesh(plane(0.0), quads)
inst = s.add_instance(m, np.eye(4)) if "{mutation}" == "set_transform" else None
s.commit()
stop = False
seen, uncommitted, errors = [], [0], []
def reader():
    while not stop:
        try:
            h = s.intersect(o, d)
        except ValueError as e:  # between a mutation and its commit: a clear error, allowed
            assert "uncommitted" in str(e), e
            uncommitted[0] += 1
            continue
        t = h.t
        if not (np.isfinite(t).all() and t.max() - t.min() < 1e-5):
            errors.append((float(t.min()), float(t.max())))
        seen.append(float(t[0]))
readers = [threading.Thread(target=reader, daemon=True) for _ in range(2)]
for r in readers:
    r.start()
end = time.time() + 3
k = 0
while time.time() < end:
    k += 1
    h = heights[k % 4]
    if "{mutation}" == "update_vertices":
        s.update_vertices(m, plane(h))
    elif "{mutation}" == "rebuild":
        s.update_vertices(m, plane(h))
        s.rebuild(m)
    else:
        s.set_transform(inst, gc.translate(0, 0, h))
    s.commit()
stop = True
for r in readers:
    r.join(30)
    assert not r.is_alive(), "a reader hangs"
assert not errors, errors[:5]
assert len(seen) >= 4, (len(seen), uncommitted)
for t in seen:
    assert min(abs(t - (1 - h)) for h in heights) < 1e-5, t
print(k, len(seen), uncommitted[0])
print("ok")
""")


def test_renderer_built_while_another_thread_grows_the_render_scene():
    # Each step adds a 64-triangle mesh and its instance; a renderer copies one state of the
    # scene: 2 + 64 k triangles for some k.
    run_attack("""
import threading, time
import numpy as np
import gfxcore as gc
scene = gc.RenderScene()
quad = scene.add_mesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32),
                      np.array([[0, 1, 2], [0, 2, 3]], np.int32))
scene.add_instance(quad, gc.translate(0, 0, -1))
rng = np.random.default_rng(3)
positions = rng.uniform(-1, 1, (64, 3)).astype(np.float32)
triangles = rng.integers(0, 64, (64, 3)).astype(np.int32)
stop = False
def grow():
    while not stop:
        m = scene.add_mesh(positions, triangles)
        scene.add_instance(m, gc.translate(0, 0, -2))
t = threading.Thread(target=grow, daemon=True)
t.start()
end = time.time() + 3
built = 0
while time.time() < end:
    r = gc.Renderer(scene, threads=1)
    assert (r.triangle_count - 2) % 64 == 0, r.triangle_count
    built += 1
stop = True
t.join(30)
assert not t.is_alive()
print(built, len(scene.instances))
print("ok")
""")


def test_draw_while_another_thread_rewrites_the_indices():
    # The indices flip between a valid set and one far out of range. A draw either raises
    # IndexError or draws exactly what the valid set draws (the reference).
    run_attack("""
import threading, time
import numpy as np
import gfxcore as gc
rng = np.random.default_rng(7)
N = 3000
pos = np.concatenate([rng.uniform(-1.5, 1.5, (N, 2)), rng.uniform(-0.9, 0.9, (N, 1)), np.ones((N, 1))], 1).astype(np.float32)
good = rng.integers(0, N, (2000, 3)).astype(np.int32)
bad = np.full_like(good, 2**30)
attrs = rng.uniform(0, 1, (N, 4)).astype(np.float32)
r = gc.Rasterizer(512, 512, threads=2)
r.draw(pos, good, attributes=attrs, cull="none")
ref = (r.triangle_id.copy(), r.attributes.copy())
tris = good.copy()
stop = False
def vandal():
    while not stop:
        tris[:] = bad
        time.sleep(0.0005)
        tris[:] = good
        time.sleep(0.0005)
t = threading.Thread(target=vandal, daemon=True)
t.start()
end = time.time() + 3
drawn = refused = 0
while time.time() < end:
    r.clear()
    try:
        r.draw(pos, tris, attributes=attrs, cull="none")
    except IndexError:
        refused += 1
        continue
    assert np.array_equal(r.triangle_id, ref[0]) and np.array_equal(r.attributes, ref[1])
    drawn += 1
stop = True
t.join(30)
assert drawn > 0 and refused > 0, (drawn, refused)
print(drawn, refused)
print("ok")
""")


def test_threads_past_the_maximum_raise_value_error():
    scene = gc.RenderScene()
    quad = scene.add_mesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0]], np.float32), np.array([[0, 1, 2]], np.int32))
    scene.add_instance(quad, gc.translate(0, 0, -1))
    for bad in (-1, gc.MAX_THREADS + 1, 100_000):
        with pytest.raises(ValueError, match=rf"threads must be in 0\.\.{gc.MAX_THREADS}"):
            gc.Rasterizer(16, 16, threads=bad)
        with pytest.raises(ValueError, match="threads"):
            gc.Scene(threads=bad)
        with pytest.raises(ValueError, match="threads"):
            gc.Renderer(scene, threads=bad)
        with pytest.raises(ValueError, match="threads"):
            gc.render(scene, width=8, height=8, threads=bad)


def test_the_maximum_thread_count_works_and_matches_one_thread():
    # In a child process: TBB warns on stderr that it caps the workers at the core count.
    run_attack(f"""
import numpy as np
import gfxcore as gc
tri = np.array([[-1, -1, 0, 1], [1, -1, 0, 1], [-1, 1, 0, 1]], np.float32)
out = []
for threads in (1, gc.MAX_THREADS):
    r = gc.Rasterizer(300, 200, threads=threads)
    assert r.threads == threads
    r.draw(tri, np.array([[0, 1, 2]], np.int32), cull="none")
    out.append(r.triangle_id.copy())
    del r
assert np.array_equal(out[0], out[1]) and (out[0] == 0).sum() > 1000
s = gc.Scene(threads=gc.MAX_THREADS)
s.add_mesh(tri[:, :3].copy(), np.array([[0, 1, 2]], np.int32))
s.commit()
h = s.intersect(np.array([[-0.5, -0.5, 1]], np.float32), np.array([[0, 0, -1]], np.float32))
assert abs(h.t[0] - 1) < 1e-6
del s
print("ok")
""")
