"""The generated stubs ship with the package and mypy reads them."""

import subprocess
import sys
import textwrap
from pathlib import Path

import gfxcore as gc
import pytest

PKG = Path(gc.__file__).parent


def test_stub_files_installed():
    assert (PKG / "py.typed").exists()
    stub = (PKG / "_core.pyi").read_text()
    for name in ("def perspective(", "def project(", "def look_at(", "def set_max_isa("):
        assert name in stub
    assert "numpy.typing.NDArray[numpy.float32]" in stub


def _mypy(tmp_path, code):
    pytest.importorskip("mypy")
    src = tmp_path / "snippet.py"
    src.write_text(textwrap.dedent(code))
    return subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental",
                           "--cache-dir", str(tmp_path / "cache"), str(src)],
                          capture_output=True, text=True, cwd=tmp_path)


def test_mypy_accepts_correct_use(tmp_path):
    r = _mypy(tmp_path, """
        import numpy as np
        import numpy.typing as npt
        import gfxcore as gc

        P: npt.NDArray[np.float64] = gc.perspective(60.0, 1.5, 1.0, 50.0, reversed_z=True)
        pts = np.zeros((4, 3), np.float32)
        xyd: npt.NDArray[np.float32] = gc.project(pts, P @ gc.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), 64, 64)
        isa: str = gc.active_isa()
    """)
    assert r.returncode == 0, r.stdout + r.stderr


def test_mypy_rejects_misuse(tmp_path):
    r = _mypy(tmp_path, """
        import gfxcore as gc

        gc.perspective("wide", 1.5, 1.0, 50.0)
        n: int = gc.active_isa()
    """)
    assert r.returncode == 1, r.stdout + r.stderr
    assert r.stdout.count("error:") == 2, r.stdout
