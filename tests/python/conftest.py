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
