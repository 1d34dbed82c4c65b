import subprocess
import sys
from importlib.metadata import entry_points

import pytest

import octrans as oc
from octrans import registry


def test_listing():
    assert {"trapezoidal", "hermite-simpson", "hermite-simpson-separated"} <= set(oc.transcriptions())
    assert "ipopt" in oc.solvers()
    assert {"brachistochrone", "double-integrator"} <= set(oc.problems())


def test_plugin_found_through_installed_entry_points():
    names = {ep.name: ep.value for ep in entry_points(group="octrans.problems")}
    assert names.get("brachistochrone") == "octrans_textbook:brachistochrone"
    assert names.get("double-integrator") == "octrans_textbook:double_integrator"


def test_broken_plugin_warns_and_others_still_load(monkeypatch):
    registry.clear_cache()
    monkeypatch.setitem(registry.BUILTIN["problem"], "broken", "no_such_module_xyz:thing")
    try:
        with pytest.warns(RuntimeWarning, match="broken"):
            names = oc.problems()
        assert "broken" not in names and "brachistochrone" in names
    finally:
        registry.BUILTIN["problem"].pop("broken", None)
        registry.clear_cache()


def test_transcription_by_class_or_instance(brachistochrone):
    from octrans.transcriptions import HermiteSimpson

    a = oc.solve(brachistochrone, HermiteSimpson, nodes=20)
    b = oc.solve(brachistochrone, HermiteSimpson(nodes=20))
    assert a.objective == pytest.approx(b.objective, rel=1e-12)


def _run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "octrans", *args], capture_output=True, text=True, timeout=timeout)


def test_cli_list():
    r = _run("list")
    assert r.returncode == 0
    assert "hermite-simpson" in r.stdout and "ipopt" in r.stdout and "brachistochrone" in r.stdout


def test_cli_solve_brachistochrone(tmp_path):
    r = _run("solve", "brachistochrone", "--transcription", "hermite-simpson", "--nodes", "40",
             "--solver", "ipopt", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "iter" in out and "objective" in out  # IPOPT's line per iteration, then the summary
    assert "final time     1.80160" in out
    assert (tmp_path / "brachistochrone.npz").exists() and (tmp_path / "brachistochrone.png").exists()
    sol = oc.load(tmp_path / "brachistochrone.npz")
    assert sol.tf == pytest.approx(1.8016031224530813, rel=1e-5)


def test_cli_solve_says_what_a_failed_verify_means():
    """COPS' hanging chain with LGR on its default mesh: IPOPT's optimum is below the catenary's
    energy (closed form), a spike of the unbounded control; the summary says verify failed and
    what to run."""
    from octrans_textbook.applications import hanging_chain_optimum

    r = _run("solve", "hanging-chain", "-t", "lgr", "-q")
    assert r.returncode == 0, r.stderr
    objective = float(next(line.split()[1] for line in r.stdout.splitlines() if line.startswith("objective")))
    assert objective < hanging_chain_optimum() * (1 - 1e-2)
    assert "verify         FAILED" in r.stdout and "refine it (--tolerance" in r.stdout


def test_cli_reports_errors_cleanly():
    r = _run("solve", "nope")
    assert r.returncode == 2
    assert "unknown problem 'nope'" in r.stderr and "Traceback" not in r.stderr


def test_cli_solver_options():
    ok = _run("solve", "double-integrator", "--solver", "sqp", "-O", "tol=1e-10", "-O", "face_step=True", "-q")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    bad = _run("solve", "double-integrator", "--solver", "sqp", "-O", "tolerance=1e-10", "-q")
    assert bad.returncode != 0
    assert "tolerance" in bad.stderr and "tol" in bad.stderr and "Traceback" not in bad.stderr
