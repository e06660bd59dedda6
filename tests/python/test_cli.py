"""The gfxcore command."""

import os
import re
import subprocess
import sys
from pathlib import Path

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


DATA = Path(__file__).resolve().parents[1] / "data" / "gltf"
TRIANGLE = DATA / "Triangle" / "glTF" / "Triangle.gltf"


def test_max_framebuffer_size_is_the_renderers_limit():
    import gfxcore as gc

    limit = gc.MAX_FRAMEBUFFER_SIZE
    gc.Rasterizer(limit, 1)
    with pytest.raises(ValueError, match=str(limit)):
        gc.Rasterizer(limit + 1, 1)


# Issue 25: the command's rough edges.

def test_a_gltf_without_meshes_is_a_one_line_error_naming_the_file(tmp_path):
    path = tmp_path / "empty.gltf"
    path.write_text('{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}]}')
    r = run("render", str(path), "-o", str(tmp_path / "out.png"), check=False)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert str(path) in r.stderr and "no instance" in r.stderr
    assert not (tmp_path / "out.png").exists()


def test_a_folder_as_the_scene_is_an_error_naming_it(tmp_path):
    folder = tmp_path / "scene.gltf"
    folder.mkdir()
    r = run("render", str(folder), "-o", str(tmp_path / "out.png"), check=False)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr == f"gfxcore render: load_gltf: cannot open '{folder}': it is a folder\n"


@pytest.mark.parametrize("command", ["render", "demo"])
def test_sizes_past_the_renderers_limit_are_refused_by_the_command(command):
    import gfxcore as gc

    limit = gc.MAX_FRAMEBUFFER_SIZE
    r = run(command, "--size", f"{limit + 1}x10", check=False)
    assert r.returncode == 2 and f"usage: gfxcore {command}" in r.stderr
    assert f"width and height must be in 1..{limit}" in r.stderr


def test_a_size_too_large_for_the_supersampled_frame_is_refused_before_rendering():
    import gfxcore as gc

    limit = gc.MAX_FRAMEBUFFER_SIZE
    r = run("render", "--size", f"{limit // 2 + 1}x10", "--supersample", "2", check=False)
    assert r.returncode == 2 and "usage: gfxcore render" in r.stderr
    assert "--supersample 2" in r.stderr and str(limit) in r.stderr


@pytest.mark.parametrize("command", ["render", "demo"])
def test_a_negative_size_gets_the_size_error(command):
    r = run(command, "--size", "-5x10", check=False)
    assert r.returncode == 2 and "width and height must be in 1.." in r.stderr and "'-5x10'" in r.stderr


def test_mode_help_lists_the_modes_and_the_default():
    out = " ".join(run("render", "--help").stdout.split())  # argparse wraps lines
    help_text = out[out.index("--mode"):out.index("--size {")] if "--size {" in out else out[out.index("--mode"):]
    assert "raster (" in help_text and "raytrace (" in help_text and "hybrid (" in help_text
    assert "default hybrid" in help_text


@pytest.mark.parametrize("command", ["render", "demo"])
def test_an_unknown_flag_gets_the_subcommands_usage(command):
    r = run(command, "--bogus", check=False)
    assert r.returncode == 2
    assert r.stderr.startswith(f"usage: gfxcore {command}")
    assert f"gfxcore {command}: error: unrecognized arguments: --bogus" in r.stderr


@pytest.mark.parametrize("value, unit, text", [
    (0, "rays", "0 rays"),
    (12, "triangles/s", "12 triangles/s"),
    (12345, "triangles/s", "12.3 k triangles/s"),
    (999.4, "rays/s", "999 rays/s"),
    (999.6, "rays/s", "1 k rays/s"),  # not "1e+03 rays/s"
    (4_561_000, "rays/s", "4.56 M rays/s"),
    (999_960_000, "rays/s", "1 G rays/s"),
    (2.5e9, "triangles/s", "2.5 G triangles/s"),
])
def test_quantities_keep_three_significant_digits(value, unit, text):
    from gfxcore.cli import _quantity

    assert _quantity(value, unit) == text


def test_a_tiny_scenes_statistics_are_not_rounded_to_zero(tmp_path):
    out = run("render", str(TRIANGLE), "-o", str(tmp_path / "t.png"), "--size", "16x16", "--mode", "hybrid").stdout
    assert " 0.0 " not in out and " 0.00 " not in out
    rates = re.findall(r"\(([0-9.]+) ([kMG] )?(triangles|rays)/s\)", out)
    assert len(rates) == 3  # build, raster, trace
    assert all(float(v) > 0 for v, _, _ in rates)


def test_a_missing_camera_index_says_how_many_cameras_there_are(tmp_path):
    import gfxcore as gc
    from gfxcore._render import resolve_camera

    scene = gc.RenderScene()
    scene.add_camera(gc.Camera.look_at(eye=(0, 0, 3), target=(0, 0, 0), yfov=45))
    with pytest.raises(IndexError, match="the scene has 1 camera; there is no camera 1"):
        resolve_camera(scene, 1)
    r = run("render", str(TRIANGLE), "-o", str(tmp_path / "t.png"), "--camera", "0", check=False)
    assert r.returncode == 2 and "the scene has no camera; there is no camera 0" in r.stderr


def test_output_cut_short_by_a_closed_pipe_ends_quietly():
    read_end, write_end = os.pipe()
    os.close(read_end)  # as `gfxcore info | head -0` leaves it
    try:
        r = subprocess.run([sys.executable, "-m", "gfxcore", "info"], stdout=write_end, stderr=subprocess.PIPE,
                           text=True)
    finally:
        os.close(write_end)
    assert r.stderr == "" and r.returncode == 141


# Issue 22: the output path is checked before the work, and a failed write is an error.

@pytest.mark.parametrize("output, why", [
    ("missing/out.png", "does not exist"),
    ("out.unknown_ext", "format writer"),
    ("/dev/full", "format writer"),
])
@pytest.mark.parametrize("command", ["render", "demo"])
def test_a_bad_output_path_is_refused_before_rendering(tmp_path, command, output, why):
    path = output if output.startswith("/") else str(tmp_path / output)
    # The scene does not exist either: the output's error shows that it was checked first.
    args = [command, str(tmp_path / "no-such-scene.gltf")] if command == "render" else [command]
    r = run(*args, "-o", path, "--size", "16x16", check=False)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == f"gfxcore {command}: cannot write '{path}': " + r.stderr.split(f"'{path}': ", 1)[1]
    assert why in r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1


@pytest.mark.parametrize("command", ["render", "demo"])
def test_a_full_disk_is_an_error_not_a_written_file(full_disk, command):
    path = full_disk / "out.png"
    args = [command, str(TRIANGLE)] if command == "render" else [command]
    r = run(*args, "-o", str(path), "--size", "64x64", check=False)
    assert r.returncode == 2 and "wrote" not in r.stdout
    assert f"gfxcore {command}: cannot write '{path}'" in r.stderr and "No space left on device" in r.stderr
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_help_cut_short_by_a_closed_pipe_ends_quietly():
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        r = subprocess.run([sys.executable, "-m", "gfxcore", "render", "--help"], stdout=write_end,
                           stderr=subprocess.PIPE, text=True)
    finally:
        os.close(write_end)
    # argparse drops a help text it cannot write (exit 0); were it buffered, the flush fails (141).
    assert r.stderr == "" and r.returncode in (0, 141)
