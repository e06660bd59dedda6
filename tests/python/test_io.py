"""gc.read_image / gc.write_image through OpenImageIO: round trips, a real file, errors,
and that `import gfxcore` alone does not load OpenImageIO."""

import struct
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


# Issue 22: a write either replaces the file with the whole image or raises OSError and
# leaves the folder as it was; no library error handler may end the process.

def noise(h=256, w=256):
    return RNG.integers(0, 256, (h, w, 3), dtype=np.uint8)  # incompressible: ~196 KB in any format


@pytest.mark.parametrize("ext", ["png", "bmp", "exr", "hdr", "tif"])
def test_a_write_to_a_full_disk_raises_and_leaves_no_file(full_disk, ext):
    path = full_disk / f"out.{ext}"
    with pytest.raises(OSError, match=rf"out\.{ext}.*No space left on device"):
        gc.write_image(path, noise())
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]  # no partial or temporary file


def test_a_failed_write_keeps_the_previous_file(small_disk, fill_disk):
    path = small_disk / "out.png"
    old = noise(8, 8)
    gc.write_image(path, old)
    fill_disk(small_disk)
    with pytest.raises(OSError, match="out.png"):
        gc.write_image(path, noise())
    assert np.array_equal(gc.read_image(path), old)
    assert sorted(p.name for p in small_disk.iterdir()) == ["filler", "out.png"]


def run_isolated(code):
    """Runs `code` in a fresh interpreter: a library that ends the process (libjpeg's
    exit()) fails the test instead of ending pytest."""
    return subprocess.run([sys.executable, "-c", "import gfxcore as gc, numpy as np\n" + code],
                          capture_output=True, text=True)


def test_a_jpeg_write_to_a_full_disk_raises_instead_of_ending_the_process(full_disk):
    path = full_disk / "out.jpg"
    r = run_isolated(f"""
try:
    gc.write_image({str(path)!r}, np.random.default_rng(1).integers(0, 256, (256, 256, 3), dtype=np.uint8))
except OSError as e:
    print("OSError:", e)
""")
    assert r.returncode == 0, r.stderr
    assert "OSError: cannot write" in r.stdout and "out.jpg" in r.stdout and "No space left" in r.stdout
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_a_jpeg_wider_than_libjpeg_allows_raises_instead_of_ending_the_process(tmp_path):
    path = tmp_path / "wide.jpg"
    r = run_isolated(f"""
try:
    gc.write_image({str(path)!r}, np.zeros((1, 65501, 3), np.uint8))
except OSError as e:
    print("OSError:", e)
gc.write_image({str(tmp_path / 'widest.jpg')!r}, np.zeros((1, 65500, 3), np.uint8))
print(gc.read_image({str(tmp_path / 'widest.jpg')!r}).shape)
""")
    assert r.returncode == 0, r.stderr
    assert "OSError: cannot write" in r.stdout and "wide.jpg" in r.stdout and "65500" in r.stdout
    assert "(1, 65500, 3)" in r.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["widest.jpg"]


def test_a_symbolic_link_at_the_path_is_replaced_not_followed(tmp_path):
    # Where the link points (here /dev/full, which fails every write) is never written.
    link = tmp_path / "out.png"
    link.symlink_to("/dev/full")
    img = noise(8, 8)
    gc.write_image(link, img)
    assert not link.is_symlink() and np.array_equal(gc.read_image(link), img)
    assert Path("/dev/full").is_char_device()


def test_bad_output_paths_are_refused_before_writing(tmp_path):
    img = noise(4, 4)
    for path, why in [(tmp_path / "missing" / "a.png", "folder .* does not exist"),
                      (tmp_path, "format writer"),  # no extension
                      (tmp_path / "a.unknown_ext", "format writer"),
                      ("/dev/full", "format writer")]:
        with pytest.raises(OSError, match=why):
            gc.check_image_output(path)
        with pytest.raises(OSError, match=why):
            gc.write_image(path, img)
    folder = tmp_path / "dir.png"
    folder.mkdir()
    with pytest.raises(OSError, match="dir.png': it is a folder"):
        gc.check_image_output(folder)
    with pytest.raises(OSError, match="dir.png': it is a folder"):
        gc.write_image(folder, img)
    assert gc.check_image_output(tmp_path / "fine.png") is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.png"]  # checks write nothing


def test_writes_from_many_threads_to_one_path_leave_one_whole_image(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    path = tmp_path / "same.png"
    images = [np.full((64, 64, 3), 10 * i, np.uint8) for i in range(8)]
    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda img: gc.write_image(path, img), images))
    back = gc.read_image(path)
    assert any(np.array_equal(back, img) for img in images)
    assert [p.name for p in tmp_path.iterdir()] == ["same.png"]


def png_header(width, height, depth, kind=6):
    """A PNG with a valid IHDR claiming width x height and an empty IDAT (57 bytes)."""
    import struct
    import zlib

    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, depth, kind, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"") + chunk(b"IEND", b"")


# Issue 22: read_image opens regular files only, and checks the header's claims before allocating.
def test_read_image_refuses_what_is_not_a_regular_file(tmp_path):
    import os

    os.mkfifo(tmp_path / "fifo.png")
    for target in ("/dev/zero", str(tmp_path / "fifo.png"), str(tmp_path)):
        with pytest.raises(OSError, match="not a regular file|it is a folder"):
            gc.read_image(target)


@pytest.mark.parametrize("claim", [(70000, 2, 8), (2, 70000, 8), (32000, 20000, 8), (20000, 20000, 16)])
def test_read_image_refuses_a_huge_claimed_size_before_allocating(tmp_path, claim):
    p = tmp_path / "claim.png"
    p.write_bytes(png_header(*claim))
    with pytest.raises(OSError, match=r"claim\.png.*(larger than|more than)"):
        gc.read_image(p)


def exr_header(*attributes):
    """An OpenEXR file of one scanline part: magic, version 2, the attributes (name, type,
    value bytes, or a declared size that differs from the value's), the header's end."""
    body = b""
    for name, kind, value, *declared in attributes:
        size = declared[0] if declared else len(value)
        body += name + b"\0" + kind + b"\0" + struct.pack("<I", size) + value
    return b"\x76\x2f\x31\x01" + struct.pack("<I", 2) + body + b"\0"


# Issue 22, found by the fuzzer: OpenEXR allocates an attribute at its declared size and its
# offset tables from the data window when it opens a file, so read_image checks them first.
@pytest.mark.parametrize("attributes, why", [
    ([(b"capDate", b"string", b"2026", 1 << 30)], "attribute of 1073741824 bytes runs past the end"),
    ([(b"dataWindow", b"box2i", struct.pack("<4i", 0, 0, 99999, 9))], "data window of 100000x10"),
    ([(b"dataWindow", b"box2i", struct.pack("<4i", 0, 0, 65535, 65535)),
      (b"tiles", b"tiledesc", struct.pack("<IIB", 1, 1, 0))], "4294967296 tiles"),
])
def test_read_image_refuses_an_openexr_header_that_asks_for_gigabytes(tmp_path, attributes, why):
    p = tmp_path / "bomb.exr"
    p.write_bytes(exr_header(*attributes))
    with pytest.raises(OSError, match=rf"bomb\.exr.*{why}"):
        gc.read_image(p)


def test_read_image_still_reads_a_real_openexr_file():
    img = gc.read_image(Path(__file__).parents[1] / "fuzz" / "corpus" / "image" / "gradient4.exr")
    assert img.dtype == np.float32 and img.ndim == 3 and img.shape[0] > 0
