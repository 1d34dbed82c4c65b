"""The documentation site: its runnable pages, the example plugin, and a strict mkdocs build.

``python`` code blocks of the reference pages run in order in one namespace, as
``tests/test_docs.py`` does for the tutorials; blocks with attributes (```` ```python title=... ````,
used to display a file included by a snippet) are shown, not run.
"""
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import octrans as oc

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = ["concepts.md", "transcriptions.md", "plugins.md"]


@pytest.mark.parametrize("name", PAGES)
def test_page_runs(name, tmp_path, monkeypatch):
    from test_docs import run_blocks

    run_blocks(DOCS / name, tmp_path, monkeypatch)


# ----------------------------------------------------------------------------- the example plugin
def test_example_plugin_is_registered():
    from octrans_example import BackwardEuler, zermelo

    from octrans.registry import lookup

    assert "backward-euler" in oc.transcriptions()
    assert "zermelo" in oc.problems()
    assert lookup("transcription", "backward-euler") is BackwardEuler
    assert lookup("problem", "zermelo") is zermelo
    assert BackwardEuler.order == 1


def test_zermelo_known_optimum():
    from octrans_example import KNOWN_OPTIMA, zermelo_solution

    # the closed form at the defaults V = 1, w = 1/2, target (1, 1): T = (sqrt(7) - 1) / 1.5
    assert KNOWN_OPTIMA["zermelo"] == pytest.approx((math.sqrt(7.0) - 1.0) / 1.5, rel=1e-15)
    sol = oc.solve(oc.problem("zermelo"), "hermite-simpson", nodes=30)
    assert sol.success
    assert abs(sol.tf - KNOWN_OPTIMA["zermelo"]) < 1e-6
    exact = zermelo_solution()
    assert np.allclose(sol.controls["theta"], exact["theta"], atol=1e-6)
    assert np.allclose(sol.costates["x"], exact["lambda_x"], atol=1e-6)
    assert np.allclose(sol.costates["y"], exact["lambda_y"], atol=1e-6)
    assert np.allclose(sol.hamiltonian, -1.0, atol=1e-6)


def test_zermelo_rejects_a_current_faster_than_the_boat():
    with pytest.raises(oc.DefinitionError, match="current"):
        oc.problem("zermelo", current=1.5)


def test_backward_euler_measured_order():
    from octrans_textbook import linear_quadratic_solution

    lq = oc.problem("linear-quadratic")
    nodes = np.array([11, 21, 41, 81])
    err = {"states": [], "objective": [], "costates": []}
    for n in nodes:
        s = oc.solve(lq, "backward-euler", nodes=int(n), solver_options={"tol": 1e-12})
        assert s.success
        exact = linear_quadratic_solution(s.t)
        err["states"].append(np.max(np.abs(s.states["x"] - exact["x"])))
        err["objective"].append(abs(s.objective - exact["objective"]))
        err["costates"].append(np.max(np.abs(s.costates["x"] - exact["lambda"])))
    logh = np.log(1.0 / (nodes - 1))
    for what, e in err.items():
        slope = np.polyfit(logh, np.log(e), 1)[0]
        assert abs(slope - 1.0) < 0.2, f"backward Euler {what}: measured order {slope:.2f}, expected 1"


def test_backward_euler_reports_the_first_interval_control():
    # u_0 enters no backward-Euler defect; the solution reports u_1 there
    sol = oc.solve(oc.problem("zermelo"), "backward-euler", nodes=20)
    assert sol.success
    assert sol.controls["theta"][0] == sol.controls["theta"][1]
    assert sol.verify().max_error < 1e-8


# ----------------------------------------------------------------------------- the site
def _nav_files(config: str) -> list[str]:
    return re.findall(r"^\s*-\s*[^:\n]+:\s*(\S+\.md)\s*$", config, flags=re.MULTILINE)


def test_mkdocs_build_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings_handlers.python")
    config = ROOT / "mkdocs.yml"
    missing = [f for f in _nav_files(config.read_text()) if not (DOCS / f).is_file()]
    assert not missing, f"pages in the mkdocs.yml nav do not exist: {missing}"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    out = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(tmp_path / "site")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert (tmp_path / "site" / "api" / "index.html").is_file()
    assert "backward_euler_interval" in (tmp_path / "site" / "plugins" / "index.html").read_text()
