import json

import numpy as np
import pytest

import octrans as oc


def test_round_trip_is_bit_exact(tmp_path, brachistochrone):
    sol = oc.solve(brachistochrone, "hermite-simpson", nodes=20)
    sol.save(tmp_path / "b.npz")
    back = oc.load(tmp_path / "b.npz")
    assert back.status == sol.status and back.success == sol.success
    assert back.objective == sol.objective
    assert np.array_equal(back.t, sol.t)
    for group in ("states", "controls", "costates"):
        for k, v in getattr(sol, group).items():
            assert np.array_equal(getattr(back, group)[k], v)
    assert np.array_equal(back.hamiltonian, sol.hamiltonian)
    tt = np.linspace(sol.t0, sol.tf, 33)
    a, b = sol.interpolate(tt), back.interpolate(tt)
    for k in a:
        assert np.array_equal(a[k], b[k])
    assert back.metadata["versions"]["octrans"] == oc.__version__
    assert back.metadata["schema_version"] == 1
    # a loaded solution can be verified against its problem
    assert back.verify(problem=brachistochrone).max_error < 1e-5
    with pytest.raises(ValueError, match="problem="):
        back.verify()


def test_not_a_solution_file(tmp_path):
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(3))
    with pytest.raises(oc.SolutionFileError, match="not an octrans solution"):
        oc.load(bad)
    txt = tmp_path / "y.npz"
    txt.write_text("hello")
    with pytest.raises(oc.SolutionFileError, match="not an octrans solution"):
        oc.load(txt)


def test_newer_schema_is_refused(tmp_path, brachistochrone):
    sol = oc.solve(brachistochrone, "trapezoidal", nodes=10)
    sol.save(tmp_path / "s.npz")
    data = dict(np.load(tmp_path / "s.npz"))
    meta = json.loads(bytes(data["__meta__"]).decode())
    meta["schema_version"] = 99
    data["__meta__"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "new.npz", **data)
    with pytest.raises(oc.SolutionFileError, match="schema version 99.*upgrade octrans"):
        oc.load(tmp_path / "new.npz")
