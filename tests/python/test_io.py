"""gc.read_image / gc.write_image through OpenImageIO: round trips, a real file, errors,
and that `import gfxcore` alone does not load OpenImageIO."""

import subprocess
import sys
from importlib import resources
from pathlib import Path

import gfxcore as gc
import numpy as np
import pytest

RNG = np.random.default_rng(11)


@pytest.mark.parametrize("shape", [(17, 23, 3), (17, 23, 4), (17, 23, 1), (9, 5)])
def test_png_round_trip_is_exact(tmp_path, shape):
    img = RNG.integers(0, 256, shape, dtype=np.uint8)
    gc.write_image(tmp_path / "a.png", img)
    back = gc.read_image(tmp_path / "a.png")
    assert back.dtype == np.uint8
    np.testing.assert_array_equal(back.reshape(img.shape), img)


def test_exr_round_trip_keeps_floats(tmp_path):
    img = (RNG.random((12, 7, 3)) * 100 - 20).astype(np.float32)
    gc.write_image(tmp_path / "a.exr", img)
    back = gc.read_image(tmp_path / "a.exr")
    assert back.dtype == np.float32
    np.testing.assert_array_equal(back, img)


def test_hdr_and_jpeg_round_trip_within_their_precision(tmp_path):
    hdr = (RNG.random((10, 10, 3)) * 50 + 0.01).astype(np.float32)
    gc.write_image(tmp_path / "a.hdr", hdr)
    # RGBE: 8-bit mantissas under one exponent per pixel, so the error scales with the
    # pixel's largest channel.
    err = np.abs(gc.read_image(tmp_path / "a.hdr") - hdr)
    assert (err <= hdr.max(-1, keepdims=True) / 128).all()
    smooth = np.tile(np.linspace(0, 255, 64, dtype=np.float32), (64, 1))[:, :, None].repeat(3, 2).astype(np.uint8)
    gc.write_image(tmp_path / "a.jpg", smooth)
    back = gc.read_image(tmp_path / "a.jpg").astype(np.float32)
    assert np.abs(back - smooth).mean() < 2.0  # lossy, but close on a smooth ramp


def test_float_to_png_clamps_and_rounds(tmp_path):
    img = np.array([[[-0.5, 0.0, 0.5], [1.0, 2.0, 0.25]]], np.float32)
    gc.write_image(tmp_path / "f.png", img)
    np.testing.assert_array_equal(gc.read_image(tmp_path / "f.png"), [[[0, 0, 128], [255, 255, 64]]])


def test_reads_a_real_png():
    path = Path(str(resources.files("gfxcore") / "data" / "spot" / "spot_texture.png"))
    img = gc.read_image(path)
    assert img.shape == (1024, 1024, 3) and img.dtype == np.uint8
    assert 20 < img.mean() < 235 and img.std() > 10  # a real picture, not blank
    tex = gc.Texture(img)  # and it makes a texture
    assert tex.levels[-1].shape == (1, 1, 3)


def test_errors_name_the_file(tmp_path):
    with pytest.raises(OSError, match="missing.png"):
        gc.read_image(tmp_path / "missing.png")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(OSError, match="junk.png"):
        gc.read_image(tmp_path / "junk.png")
    with pytest.raises(OSError, match="unknown_ext"):
        gc.write_image(tmp_path / "a.unknown_ext", np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(TypeError, match="uint8 or float32"):
        gc.write_image(tmp_path / "a.png", np.zeros((2, 2, 3), np.int16))
    with pytest.raises(ValueError, match="shape"):
        gc.write_image(tmp_path / "a.png", np.zeros(4, np.uint8))
    with pytest.raises(ValueError, match="C-contiguous"):
        gc.write_image(tmp_path / "a.png", np.zeros((4, 4, 3), np.uint8)[:, ::2])


def test_import_gfxcore_does_not_load_openimageio():
    code = ("import gfxcore, sys; maps = open('/proc/self/maps').read(); "
            "print('gfxcore._files' in sys.modules, 'libOpenImageIO' in maps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False"]
