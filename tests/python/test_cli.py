"""The gfxcore command."""

import subprocess
import sys

import numpy as np
import pytest


def run(*args, check=True):
    return subprocess.run([sys.executable, "-m", "gfxcore", *args], capture_output=True, text=True, check=check)


def test_info():
    out = run("info").stdout
    assert out.startswith("gfxcore ")
    assert "ISA: active" in out and "backends: native" in out


def test_demo_writes_a_shaded_image(tmp_path):
    import gfxcore as gc

    path = tmp_path / "demo.png"
    out = run("demo", "-o", str(path), "--size", "160x120").stdout
    assert str(path) in out and "triangles/s" in out
    rgb = gc.read_image(path)
    assert rgb.shape == (120, 160, 3)
    img = rgb.max(-1)
    covered = img > 60  # the background is dark (linear 0.02: sRGB value 37)
    # Spot fills a blob in the middle, not the border, with a spread of shades.
    assert 0.05 < covered.mean() < 0.6
    assert not covered[0].any() and not covered[-1].any()
    assert len(np.unique(img[covered])) > 30


@pytest.mark.parametrize("args", [["demo", "--size", "0x10"], ["demo", "--size", "wide"], ["demo", "--threads", "-1"], []])
def test_bad_arguments_exit_with_usage(args):
    r = run(*args, check=False)
    assert r.returncode == 2
    assert "usage:" in r.stderr
