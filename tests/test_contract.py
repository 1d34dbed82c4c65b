"""The plugin contract checks, run on every built-in scheme and solver."""
import pytest

from octrans.registry import lookup
from octrans.testing import check_solver, check_transcription


@pytest.mark.parametrize("name, mesh, meshes", [
    ("trapezoidal", {"nodes": 40}, [{"nodes": n} for n in (6, 11, 21, 41)]),
    ("hermite-simpson", {"nodes": 40}, [{"nodes": n} for n in (6, 11, 21, 41)]),
    ("hermite-simpson-separated", {"nodes": 40}, None),
    ("lgr", {"segments": 4, "degree": 8}, None),
    ("lg", {"segments": 4, "degree": 8}, None),
    ("lgl", {"segments": 4, "degree": 8}, None),
])
def test_builtin_transcriptions(name, mesh, meshes):
    out = check_transcription(lookup("transcription", name), mesh, meshes=meshes)
    if meshes:
        assert "measured_order" in out


@pytest.mark.parametrize("name", ["ipopt", "sqp"])
def test_builtin_solvers(name):
    check_solver(lookup("solver", name))


def test_check_catches_a_wrong_order():
    from octrans.transcriptions import Trapezoidal

    class Liar(Trapezoidal):
        name = "liar"
        order = 4

    with pytest.raises(AssertionError, match="measured order"):
        check_transcription(Liar, {"nodes": 40}, meshes=[{"nodes": n} for n in (6, 11, 21, 41)])
