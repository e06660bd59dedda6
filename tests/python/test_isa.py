"""ISA selection, and containment of AVX code in the AVX2 variant files."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import gfxcore as gc
import pytest


def test_cap_and_names():
    order = ["scalar", "avx2", "avx512"]
    assert gc.supported_isa() in order
    try:
        for name in order:
            gc.set_max_isa(name)
            assert gc.active_isa() == order[min(order.index(name), order.index(gc.supported_isa()))]
    finally:
        gc.set_max_isa("avx512")
    with pytest.raises(ValueError, match="scalar"):
        gc.set_max_isa("sse9")


def test_environment_variable_forces_scalar():
    env = dict(os.environ, GFXCORE_ISA="scalar")
    out = subprocess.run([sys.executable, "-c", "import gfxcore; print(gfxcore.active_isa())"],
                         env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "scalar"


def _functions_using_avx(lib: Path, registers: str = "[xyz]mm") -> set[str]:
    """Names of functions in `lib` with VEX/EVEX-encoded (AVX and later) instructions on
    `registers` (zmm: AVX-512's; ymm and xmm may be AVX-512 too, with EVEX encodings)."""
    dis = subprocess.run(["objdump", "-d", "-C", "--no-show-raw-insn", str(lib)],
                         capture_output=True, text=True, check=True).stdout
    header = re.compile(r"^[0-9a-f]+ <(.+)>:$")
    avx = re.compile(r"^\s*[0-9a-f]+:\s+v[a-z0-9]+\s.*%" + registers)
    found, current = set(), None
    for line in dis.splitlines():
        m = header.match(line)
        if m:
            current = m.group(1)
        elif current and avx.match(line):
            found.add(current)
    return found


@pytest.mark.skipif(shutil.which("objdump") is None, reason="objdump (binutils) not installed")
def test_avx_instructions_only_in_avx2_namespace():
    """On a CPU without AVX2, import gfxcore and the scalar kernels must run: so no
    function outside gfxcore::avx2 may contain an AVX instruction (an inline function
    compiled in an AVX2 file and merged by the linker would be such a leak)."""
    pkg = Path(gc.__file__).parent
    libs = [p for p in pkg.iterdir() if p.suffix == ".so"]
    assert any(p.name.startswith("libgfxcore") for p in libs), libs
    assert any(p.name.startswith("_core") for p in libs), libs
    for lib in libs:
        leaks = {f for f in _functions_using_avx(lib) if "gfxcore::avx2::" not in f and "gfxcore::avx512::" not in f}
        assert not leaks, f"{lib.name}: AVX code outside gfxcore::avx2 and gfxcore::avx512: {sorted(leaks)[:10]}"
        wide = {f for f in _functions_using_avx(lib, "zmm") if "gfxcore::avx512::" not in f}
        assert not wide, f"{lib.name}: AVX-512 code outside gfxcore::avx512: {sorted(wide)[:10]}"
    core = next(p for p in libs if p.name.startswith("libgfxcore"))
    if gc.build_info()["avx2_kernels"]:
        assert any("gfxcore::avx2::" in f for f in _functions_using_avx(core))
    if gc.build_info()["avx512_kernels"]:
        assert any("gfxcore::avx512::" in f for f in _functions_using_avx(core, "zmm"))
