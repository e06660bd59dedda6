import errno
import os
import subprocess

import gfxcore as gc
import pytest

ISAS = ["scalar", "avx2", "avx512"]


@pytest.fixture(params=ISAS)
def isa(request):
    """Runs a test once per ISA variant this machine supports; restores the cap after."""
    name = request.param
    if ISAS.index(name) > ISAS.index(gc.supported_isa()):
        pytest.skip(f"{name} is not supported on this CPU/build")
    gc.set_max_isa(name)
    assert gc.active_isa() == name
    yield name
    gc.set_max_isa("avx512")



def fill(folder):
    """Fills the file system of `folder` to the last byte (a file named filler)."""
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        while True:
            os.write(fd, bytes(4096))
    except OSError as e:
        assert e.errno == errno.ENOSPC, e
    finally:
        os.close(fd)


@pytest.fixture
def small_disk(tmp_path):
    """A folder on a 64 KiB tmpfs of its own, unmounted after the test (mounting needs
    root: skips elsewhere). The fill_disk fixture then makes every further write fail."""
    folder = tmp_path / "small"
    folder.mkdir()
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(folder)],
                           capture_output=True, text=True)
    except FileNotFoundError:
        pytest.skip("no mount command")
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture
def fill_disk():
    """fill(folder), for a test that puts files on small_disk before it fills it."""
    return fill


@pytest.fixture
def full_disk(small_disk):
    """small_disk, already full."""
    fill(small_disk)
    return small_disk
