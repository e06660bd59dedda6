"""The README's Python example runs and prints what it says."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_example():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "no python block in README.md"
    scope: dict = {}
    exec(compile(blocks[0], str(README), "exec"), scope)
    x, y, depth = (float(v) for v in scope["xyd"][0])
    assert (round(x, 1), round(y, 1), round(depth, 4)) == (1126.3, 446.5, 0.8163)


def test_readme_ray_tracing_example():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    block = next(b for b in blocks if "gc.Scene" in b)
    scope: dict = {}
    exec(compile(block, str(README), "exec"), scope)
    h = scope["h"]
    assert (float(h.t[0]), float(h.u[0]), float(h.v[0])) == (3.5, 0.25, 0.25)


def test_readme_rasterizer_example():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    block = next(b for b in blocks if "gc.Rasterizer" in b)
    scope: dict = {}
    exec(compile(block, str(README), "exec"), scope)
    r = scope["r"]
    assert r.triangle_id[0, 0] == 0
    b1, b2 = (round(float(v), 4) for v in r.barycentrics[0, 0])
    assert (b1, b2) == (0.25, 0.3333)


def test_readme_shading_example():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    block = next(b for b in blocks if "gc.shading" in b)
    scope: dict = {}
    exec(compile(block, str(README), "exec"), scope)
    assert f"{scope['f_r'][0]:.4g}" == "0.08594"


def test_readme_render_example():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    block = next(b for b in blocks if "gc.render(" in b)
    scope: dict = {}
    exec(compile(block, str(README), "exec"), scope)
    image = scope["image"]
    assert image.shape == (48, 64, 3) and image.dtype.name == "uint8"
    assert image[24, 32, 0] > image[24, 32, 1]  # the red quad at the center
    assert image[0, 0].max() < 60 and image[24, 32, 0] > 150  # a dark background around a lit quad
