"""The gfxcore command."""

import subprocess
import sys

import numpy as np
import pytest


def run(*args, check=True):
    return subprocess.run([sys.executable, "-m", "gfxcore", *args], capture_output=True, text=True, check=check)


def read_pgm(path):
    data = path.read_bytes()
    header, pixels = data.split(b"\n", 1)
    magic, w, h, maxval = header.split()
    assert magic == b"P5" and maxval == b"255"
    return np.frombuffer(pixels, np.uint8).reshape(int(h), int(w))


def test_info():
    out = run("info").stdout
    assert out.startswith("gfxcore ")
    assert "ISA: active" in out and "backends: native" in out


def test_demo_writes_a_shaded_image(tmp_path):
    path = tmp_path / "demo.pgm"
    out = run("demo", "-o", str(path), "--size", "160x120").stdout
    assert str(path) in out and "triangles/s" in out
    img = read_pgm(path)
    assert img.shape == (120, 160)
    covered = img > 0
    # Spot fills a blob in the middle, not the border, with a spread of shades.
    assert 0.05 < covered.mean() < 0.6
    assert not covered[0].any() and not covered[-1].any()
    assert len(np.unique(img[covered])) > 30


@pytest.mark.parametrize("args", [["demo", "--size", "0x10"], ["demo", "--size", "wide"], ["demo", "--threads", "-1"], []])
def test_bad_arguments_exit_with_usage(args):
    r = run(*args, check=False)
    assert r.returncode == 2
    assert "usage:" in r.stderr
