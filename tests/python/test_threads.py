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


# Ctrl-C during a long call: SIGINT from a timer thread 0.3 s in. The call must raise
# KeyboardInterrupt soon after (not when its work is done, seconds later), and the object
# must give the reference result in the next call.
INTERRUPT = """
import os, signal, threading, time
import numpy as np
import gfxcore as gc
rng = np.random.default_rng(5)

def interrupted(call, after=0.3):
    timer = threading.Timer(after, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.perf_counter()
    try:
        call()
    except KeyboardInterrupt:
        return time.perf_counter() - t0
    finally:
        timer.join()
    raise AssertionError("the call was not interrupted")

def scaled(run, n0, target=1.5, cap=None):
    # The size n for which run(n) was measured to take at least `target` seconds (or the
    # cap), and that time: run(n) returns the seconds of the part under test, or None for
    # all of it. Measured, not extrapolated: fixed costs would make an estimate too long.
    n = n0
    while True:
        t0 = time.perf_counter()
        part = run(n)
        took = time.perf_counter() - t0 if part is None else part
        if took >= target or (cap is not None and n >= cap):
            return n, took
        n = int(n * min(8.0, max(2.0, 1.3 * target / max(took, 1e-6))))
        if cap is not None:
            n = min(n, cap)

# Many large overlapping triangles: every ray and every tile has a lot of work.
T = 3000
clutter = rng.uniform(-1, 1, (3 * T, 3)).astype(np.float32)
clutter_tris = np.arange(3 * T, dtype=np.int32).reshape(-1, 3)
"""


@pytest.mark.parametrize("query", ["intersect", "occluded"])
def test_ctrl_c_interrupts_a_long_scene_query(query):
    run_attack(INTERRUPT + f"""
s = gc.Scene(threads=2)
s.add_mesh(clutter, clutter_tris)
s.commit()
def rays(n):
    o = np.tile(np.array([[0, 0, 3]], np.float32), (n, 1))
    d = np.concatenate([rng.uniform(-0.3, 0.3, (n, 2)), -np.ones((n, 1))], 1).astype(np.float32)
    return o, d
o_ref, d_ref = rays(1000)
ref = s.{query}(o_ref, d_ref)
def query(k):
    o, d = rays(k)  # made outside the timed part: for cheap occlusion rays it dominates
    t0 = time.perf_counter()
    s.{query}(o, d)
    return time.perf_counter() - t0
n, full = scaled(query, 2000, cap=20_000_000)
o, d = rays(n)
took = interrupted(lambda: s.{query}(o, d))
assert full > 1.0 and took < 0.3 + 0.5, (full, took)
again = s.{query}(o_ref, d_ref)
if "{query}" == "intersect":
    assert np.array_equal(again.t, ref.t) and np.array_equal(again.prim_id, ref.prim_id)
else:
    assert np.array_equal(again, ref)
print(full, took)
print("ok")
""")


def test_ctrl_c_interrupts_a_long_draw():
    run_attack(INTERRUPT + """
r = gc.Rasterizer(1024, 1024, threads=2)
clip = np.concatenate([clutter, np.ones((len(clutter), 1), np.float32)], 1)
clip[:, :2] *= 1.5
attrs = rng.uniform(0, 1, (len(clip), 3)).astype(np.float32)
def draw(k):
    r.clear()
    tris = np.tile(clutter_tris, (max(1, k // T), 1))[:k] if k > T else clutter_tris[:k]
    r.draw(clip, np.ascontiguousarray(tris), attributes=attrs, cull="none", depth_test="off")
draw(T)
ref = (r.triangle_id.copy(), r.attributes.copy())
n, full = scaled(draw, T, cap=T * 400)
tris = np.ascontiguousarray(np.tile(clutter_tris, (n // T, 1)))
def big():
    r.clear()
    r.draw(clip, tris, attributes=attrs, cull="none", depth_test="off")
took = interrupted(big)
assert full > 1.0 and took < 0.3 + 0.5, (full, took)
draw(T)
assert np.array_equal(r.triangle_id, ref[0]) and np.array_equal(r.attributes, ref[1])
print(full, took)
print("ok")
""")


@pytest.mark.parametrize("mode", ["raytrace", "hybrid"])
def test_ctrl_c_interrupts_a_render_without_progress_callback(mode):
    run_attack(INTERRUPT + f"""
scene = gc.RenderScene()
m = scene.add_mesh(clutter, clutter_tris)
scene.add_instance(m, gc.translate(0, 0, -3))
scene.add_light("directional", direction=(0, -1, -1), intensity=2.0)
camera = gc.Camera.look_at(eye=(0, 0, 0), target=(0, 0, -3), yfov=60)
renderer = gc.Renderer(scene, threads=2)
ref = renderer.render(camera, width=32, height=32, mode="{mode}").color.copy()
t0 = time.perf_counter()
renderer.render(camera, width=256, height=256, mode="{mode}")
t256 = time.perf_counter() - t0
side = int(min(4096, 256 * (3.0 / t256) ** 0.5))
full = t256 * (side / 256) ** 2
took = interrupted(lambda: renderer.render(camera, width=side, height=side, mode="{mode}"))
assert full > 2.0 and took < 0.3 + 0.5, (side, full, took)
assert np.array_equal(renderer.render(camera, width=32, height=32, mode="{mode}").color, ref)
print(side, full, took)
print("ok")
""")
