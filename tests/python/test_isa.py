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


@pytest.mark.parametrize("value", ["scalar", "avx2", "avx512", None])
def test_environment_variable_caps_the_isa(value):
    order = ["scalar", "avx2", "avx512"]
    env = {k: v for k, v in os.environ.items() if k != "GFXCORE_ISA"}
    if value is not None:
        env["GFXCORE_ISA"] = value
    out = subprocess.run([sys.executable, "-c", "import gfxcore; print(gfxcore.active_isa())"],
                         env=env, capture_output=True, text=True, check=True)
    cap = order.index(value) if value else len(order) - 1  # unset: the best supported
    assert out.stdout.strip() == order[min(cap, order.index(gc.supported_isa()))]


@pytest.mark.parametrize("value", ["avx3", "AVX2", "scalar "])
def test_an_unknown_environment_value_refuses_to_import(value):  # issue 22: it silently ran scalar
    env = {**os.environ, "GFXCORE_ISA": value}
    out = subprocess.run([sys.executable, "-c", "import gfxcore"], env=env, capture_output=True, text=True)
    assert out.returncode != 0
    assert "ImportError" in out.stderr and "GFXCORE_ISA" in out.stderr and repr(value)[1:-1] in out.stderr
    assert "scalar" in out.stderr  # the message names the accepted values


# A VEX or EVEX instruction (AVX and later) on vector registers.
AVX = r"v[a-z0-9]+\s.*%[xyz]mm"
# What only AVX-512 has: zmm registers, opmask registers and their instructions, and the
# registers xmm16-31 / ymm16-31 (EVEX-encoded 128- and 256-bit instructions).
AVX512 = r"(k[a-z]+\s|v[a-z0-9]+\s.*(%zmm|%k[0-7]|%[xy]mm(1[6-9]|2[0-9]|3[01])\b))"


def _functions_using_avx(lib: Path, pattern: str = AVX) -> set[str]:
    """Names of functions in `lib` with an instruction matching `pattern`."""
    dis = subprocess.run(["objdump", "-d", "-C", "--no-show-raw-insn", str(lib)],
                         capture_output=True, text=True, check=True).stdout
    header = re.compile(r"^[0-9a-f]+ <(.+)>:$")
    avx = re.compile(r"^\s*[0-9a-f]+:\s+" + pattern)
    found, current = set(), None
    for line in dis.splitlines():
        m = header.match(line)
        if m:
            current = m.group(1)
        elif current and avx.match(line):
            found.add(current)
    return found


@pytest.mark.skipif(shutil.which("objdump") is None, reason="objdump (binutils) not installed")
def test_avx_instructions_only_in_isa_namespaces():
    """On a CPU without AVX2, import gfxcore and the scalar kernels must run: so no
    function outside gfxcore::avx2 and gfxcore::avx512 may contain an AVX instruction (an
    inline function compiled in an AVX2 file and merged by the linker would be such a
    leak), and on one without AVX-512 the AVX2 kernels must: so no AVX-512 instruction
    outside gfxcore::avx512."""
    pkg = Path(gc.__file__).parent
    libs = [p for p in pkg.iterdir() if p.suffix == ".so"]
    assert any(p.name.startswith("libgfxcore") for p in libs), libs
    assert any(p.name.startswith("_core") for p in libs), libs
    for lib in libs:
        leaks = {f for f in _functions_using_avx(lib) if "gfxcore::avx2::" not in f and "gfxcore::avx512::" not in f}
        assert not leaks, f"{lib.name}: AVX code outside gfxcore::avx2 and gfxcore::avx512: {sorted(leaks)[:10]}"
        wide = {f for f in _functions_using_avx(lib, AVX512) if "gfxcore::avx512::" not in f}
        assert not wide, f"{lib.name}: AVX-512 code outside gfxcore::avx512: {sorted(wide)[:10]}"
    core = next(p for p in libs if p.name.split(".")[0] == "libgfxcore")
    if gc.build_info()["avx2_kernels"]:
        assert any("gfxcore::avx2::" in f for f in _functions_using_avx(core))
    if gc.build_info()["avx512_kernels"]:
        assert any("gfxcore::avx512::" in f for f in _functions_using_avx(core, AVX512))
