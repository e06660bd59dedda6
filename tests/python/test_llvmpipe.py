"""Coverage equality with Mesa llvmpipe on random and shared-edge triangles inside the
viewport (benchmarks/peers/raster_llvmpipe.py). Skips where llvmpipe cannot run."""

import sys
from pathlib import Path

import pytest

PEERS = Path(__file__).resolve().parents[2] / "benchmarks" / "peers"
sys.path.insert(0, str(PEERS))

llvmpipe = pytest.importorskip("llvmpipe")
if not llvmpipe.available():
    pytest.skip("llvmpipe (moderngl + Mesa EGL) is not available", allow_module_level=True)

import raster_llvmpipe  # noqa: E402


def test_coverage_equals_llvmpipe():
    res = raster_llvmpipe.coverage_check()
    assert "llvmpipe" in res.pop("renderer")
    for name, r in res.items():
        assert r["covered"] > 0.5 * r["pixels"], name
        assert r["different"] == 0, (name, r)
