"""Sweeps: grids, the results folder, resuming, failures, Dask distributed, chains, plots, CLI.

Zermelo's problem (plugins/octrans_example) has a closed-form optimum for every current, so
each cell's objective is checked against an independent number, not just against another run.
"""
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from octrans_example import zermelo_solution

import octrans as oc
from octrans.sweeps import Grid, ResultStore, parse_axis, parse_values

#: Hermite–Simpson on 20 nodes solves Zermelo's constant-heading optimum to rounding (the
#: heading is constant, so every scheme's interpolant is exact); measured 1e-12
ZERMELO_DIGITS = 1e-8


def _zermelo_tf(current):
    return zermelo_solution(current=current)["tf"]


# ----------------------------------------------------------------------------- values and grids
def test_parse_values_ranges_and_lists():
    values = parse_values("current_max", "3.0:4.0:11")
    assert len(values) == 11 and values[0] == 3.0 and values[-1] == 4.0
    assert np.allclose(np.diff(values), 0.1)
    assert parse_values("nodes", "20:80:4") == (20, 40, 60, 80)
    assert all(isinstance(v, int) for v in parse_values("nodes", "20:80:4"))
    assert np.allclose(parse_values("tolerance", "1e-4:1e-8:5:log"), [1e-4, 1e-5, 1e-6, 1e-7, 1e-8])
    assert parse_values("maneuver", "boost,deboost") == ("boost", "deboost")
    assert parse_values("librations", "True,False") == (True, False)
    assert parse_values("costs", "(1.0,2.0),(1.0,4.0)") == ((1.0, 2.0), (1.0, 4.0))
    assert parse_axis("current=0.5") == ("current", (0.5,))


@pytest.mark.parametrize("text, match", [("3.0:4.0:x", "START:STOP:COUNT"), ("a:b:3", "START:STOP:COUNT"),
                                         ("1:2:3:cubic", "log"), ("0:1:3:log", "positive"), ("", "needs values")])
def test_parse_values_rejects(text, match):
    with pytest.raises(oc.DefinitionError, match=match):
        parse_values("current_max", text)


def test_grid_checks_names_before_running(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(oc.DefinitionError, match="no parameter 'curent'.*current"):
        oc.sweep("zermelo", {"curent": [0.1, 0.2]}, out=out)
    with pytest.raises(oc.UnknownNameError, match="rk4"):
        oc.sweep("zermelo", {"transcription": ["rk4"]}, out=out)
    with pytest.raises(oc.DefinitionError, match="nodes must be a positive integer"):
        oc.sweep("zermelo", {"nodes": [10, 0]}, out=out)
    with pytest.raises(oc.DefinitionError, match="tolerance"):
        oc.sweep("zermelo", {"current": [0.1]}, tolerance=-1.0, out=out)
    with pytest.raises(oc.UnknownNameError, match="no-such-problem"):
        oc.sweep("no-such-problem", {}, out=out)
    with pytest.raises(oc.SweepError, match="chain='speed' is not an axis"):
        oc.sweep("zermelo", {"current": [0.1, 0.2]}, chain="speed", out=out)
    assert not out.exists()


def test_grid_cells_and_keys():
    g = Grid("zermelo", {"current": [0.1, 0.2], "transcription": ["trapezoidal", "lgr"]}, {"nodes": 10})
    cells = g.cells()
    assert len(g) == len(cells) == 4
    assert cells[1].values == {"current": 0.1, "transcription": "lgr", "nodes": 10}
    assert len({c.key for c in cells}) == 4
    again = Grid("zermelo", {"transcription": ["trapezoidal", "lgr"]}, {"current": 0.1, "nodes": 10}).cells()
    assert {c.key for c in again} <= {c.key for c in cells}  # the same cell has the same key in any grid


# ----------------------------------------------------------------------------- local runs
def test_sweep_rows_against_the_closed_form_and_resume(tmp_path):
    currents = [0.0, 0.25, 0.5]
    result = oc.sweep("zermelo", {"current": currents, "transcription": ["hermite-simpson", "lgr"]}, nodes=20,
                      out=tmp_path, progress=False)
    assert len(result.rows) == 6 and result.ran == 6 and not result.failed
    for row in result.rows:
        assert row["status"] == "optimal"
        assert abs(row["objective"] - _zermelo_tf(row["current"])) < ZERMELO_DIGITS
        assert row["known_optimum"] == pytest.approx(_zermelo_tf(row["current"]), rel=1e-15)
        assert row["relative_error"] < ZERMELO_DIGITS and row["verified"]
    sol = result.solution(3)
    assert sol.objective == result.rows[3]["objective"]
    table = list(__import__("csv").DictReader(open(tmp_path / "results.csv")))
    assert [float(r["current"]) for r in table] == [c for c in currents for _ in range(2)]
    assert not list(tmp_path.rglob("*.tmp"))
    again = oc.sweep("zermelo", {"current": currents, "transcription": ["hermite-simpson", "lgr"]}, nodes=20,
                     out=tmp_path, progress=False)
    assert again.ran == 0 and again.skipped == 6
    assert [r["objective"] for r in again.rows] == [r["objective"] for r in result.rows]
    bigger = oc.sweep("zermelo", {"current": [*currents, 0.75], "transcription": ["hermite-simpson", "lgr"]},
                      nodes=20, out=tmp_path, progress=False)
    assert bigger.ran == 2 and len(bigger.rows) == 8


def test_verify_can_be_skipped(tmp_path):
    result = oc.sweep("zermelo", {"current": [0.5]}, nodes=10, verify=False, out=tmp_path, progress=False)
    assert result.rows[0]["success"] and "propagation_error" not in result.rows[0]


def test_a_cell_that_raises_is_a_row(tmp_path):
    # current >= speed: the zermelo factory raises DefinitionError for that cell only
    result = oc.sweep("zermelo", {"current": [0.5, 2.0]}, transcription="trapezoidal", nodes=10, out=tmp_path,
                      progress=False)
    ok, bad = result.rows
    assert ok["status"] == "optimal"
    assert bad["status"] == "error" and not bad["success"]
    assert "DefinitionError" in bad["exception"] and "current must satisfy" in bad["exception"]
    assert "Traceback" in bad["traceback"]
    assert result.failed == [bad]
    assert json.loads((tmp_path / "cells" / f"{bad['key']}.json").read_text())["status"] == "error"


def test_time_limit_reaches_the_solver(tmp_path):
    result = oc.sweep("tether", {"maneuver": ["boost"]}, nodes=200, time_limit=0.01, out=tmp_path,
                      progress=False)
    (row,) = result.rows
    assert row["status"] == "time_limit" and not row["success"]


def test_report_values_of_a_plugin(tmp_path):
    result = oc.sweep("tether", {"current_max": [2.0, 4.0]}, nodes=30, out=tmp_path, progress=False)
    for k, row in enumerate(result.rows):
        sol = result.solution(k)
        a0_km = oc.problem("tether").tether_parameters.a0 / 1e3
        assert row["report.delta_a_km"] == pytest.approx((sol.states["a"][-1] - 1.0) * a0_km, rel=1e-12)
        assert row["report.mean_current_A"] == pytest.approx(np.mean(sol.controls["I"]), rel=1e-12)
    # more current, more boost
    assert result.rows[1]["report.delta_a_km"] > result.rows[0]["report.delta_a_km"] > 0


def test_problem_report_checks():
    p = oc.problem("zermelo")
    with pytest.raises(oc.DefinitionTypeError, match="add_report"):
        p.add_report("tf")
    p.add_report(lambda sol: 3.0)
    with pytest.raises(oc.DefinitionTypeError, match="must return a dict"):
        p.report(None)


def test_chain_warm_starts_along_an_axis(tmp_path):
    currents = [0.0, 0.2, 0.4, 0.6]
    result = oc.sweep("zermelo", {"current": currents, "transcription": ["trapezoidal", "hermite-simpson"]},
                      nodes=20, chain="current", out=tmp_path, progress=False)
    by_line = {}
    for row in result.rows:
        by_line.setdefault(row["transcription"], []).append(row)
    for rows in by_line.values():
        assert [r["chain_position"] for r in rows] == [0, 1, 2, 3]
        assert [r["warm_start"] for r in rows] == [False, True, True, True]
        assert len({r["pid"] for r in rows}) == 1
    for row in result.rows:
        if row["transcription"] == "hermite-simpson":
            assert abs(row["objective"] - _zermelo_tf(row["current"])) < ZERMELO_DIGITS


def test_local_processes_match_this_process(tmp_path):
    axes = {"current": [0.0, 0.3], "transcription": ["trapezoidal", "lgr"]}
    here = oc.sweep("zermelo", axes, nodes=12, out=tmp_path / "a", progress=False)
    there = oc.sweep("zermelo", axes, nodes=12, out=tmp_path / "b", jobs=2, progress=False)
    assert [r["objective"] for r in here.rows] == pytest.approx([r["objective"] for r in there.rows], rel=1e-12)
    assert {r["pid"] for r in there.rows}.isdisjoint({os.getpid()})


# ----------------------------------------------------------------------------- killed runs
def test_the_temporaries_of_a_killed_writer_are_removed_and_a_live_ones_kept(tmp_path):
    """A run killed between writing a file and renaming it leaves ``.<name>.<pid>.<random>.tmp``
    (CI caught ``.results.csv.*.tmp`` after a resumed run); the next store over the folder
    deletes those whose process is gone and keeps those of a live one."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    store = ResultStore(tmp_path / "sweep")
    stale = [tmp_path / "sweep" / f".results.csv.{dead.pid}.abc123.tmp",
             store.cells_dir / f".k1.json.{dead.pid}.x_y.tmp",
             tmp_path / "sweep" / ".results.md.old_name.tmp"]  # no pid: an older octrans's name
    live = [tmp_path / "sweep" / f".results.csv.{os.getpid()}.q9.tmp",
            tmp_path / "sweep" / f".results.csv.{os.getppid()}.q8.tmp"]
    for path in stale + live:
        path.write_text("partial")
    assert sorted(store.remove_stale_temporaries()) == sorted(stale)
    assert all(p.exists() for p in live) and not any(p.exists() for p in stale)


def test_a_killed_run_loses_nothing_and_resumes(tmp_path):
    """Kill the CLI after its first rows: every written row is whole, and a re-run finishes the rest."""
    out = tmp_path / "sweep"
    args = [sys.executable, "-m", "octrans", "sweep", "zermelo", "--param", "current=0.0:0.6:7", "--nodes", "60",
            "--transcription", "lgr", "--out", str(out), "-q"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "cells").glob("*.json"))) < 2:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    first = {p.stem: json.loads(p.read_text()) for p in (out / "cells").glob("*.json")}  # every file parses
    assert 2 <= len(first) < 7
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(p.read_text()) for p in (out / "cells").glob("*.json")]
    assert len(rows) == 7
    for row in rows:
        assert abs(row["objective"] - _zermelo_tf(row["current"])) < ZERMELO_DIGITS
        if row["key"] in first:
            assert row["pid"] == first[row["key"]]["pid"]  # not run again
    assert not list(out.rglob("*.tmp"))


# ----------------------------------------------------------------------------- Dask distributed
TWELVE = {"current": [0.0, 0.2, 0.4, 0.6], "transcription": ["trapezoidal", "hermite-simpson", "lgr"]}


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        yield c


def test_dask_grid_matches_the_local_table(tmp_path, cluster):
    local = oc.sweep("zermelo", TWELVE, nodes=16, out=tmp_path / "local", progress=False)
    dask = oc.sweep("zermelo", TWELVE, nodes=16, out=tmp_path / "dask", scheduler=cluster.scheduler_address,
                    progress=False)
    assert len(dask.rows) == 12 and not dask.failed
    assert [(r["current"], r["transcription"], r["status"]) for r in dask.rows] == \
        [(r["current"], r["transcription"], r["status"]) for r in local.rows]
    assert [r["objective"] for r in dask.rows] == pytest.approx([r["objective"] for r in local.rows], rel=1e-10)
    assert len({r["pid"] for r in dask.rows}) == 2
    again = oc.sweep("zermelo", TWELVE, nodes=16, out=tmp_path / "dask", scheduler=cluster.scheduler_address,
                     progress=False)
    assert again.ran == 0


def test_dask_records_a_cell_that_raises(tmp_path, cluster):
    result = oc.sweep("zermelo", {"current": [0.5, 2.0]}, nodes=10, out=tmp_path, scheduler=cluster.scheduler_address,
                      progress=False)
    assert [r["status"] for r in result.rows] == ["optimal", "error"]
    assert "current must satisfy" in result.rows[1]["exception"]


def test_a_killed_worker_loses_no_cell(tmp_path):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "killed"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c, \
            distributed.Client(c) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill_one_worker():
            deadline = time.time() + 120
            while time.time() < deadline and len(list((out / "cells").glob("*.json"))) < 3:
                time.sleep(0.02)
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

        killer = threading.Thread(target=kill_one_worker)
        killer.start()
        result = oc.sweep("zermelo", TWELVE, nodes=80, out=out, scheduler=c.scheduler_address, progress=False)
        killer.join()
    assert killed
    assert len(result.rows) == 12 and not result.failed
    for row in result.rows:
        assert abs(row["objective"] - _zermelo_tf(row["current"])) < 1e-6


def test_dask_local_cluster_argument(tmp_path):
    result = oc.sweep("zermelo", {"current": [0.1, 0.3]}, transcription="trapezoidal", nodes=10, dask="local:2",
                      out=tmp_path, progress=False)
    assert "LocalCluster of 2 workers" in result.backend and not result.failed


def test_unreachable_scheduler_is_a_clear_error_in_ten_seconds(tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(oc.SweepError, match="could not reach the Dask scheduler at 'tcp://127.0.0.1:9'"):
        oc.sweep("zermelo", {"current": [0.1]}, scheduler="tcp://127.0.0.1:9", out=tmp_path, progress=False)
    assert time.perf_counter() - t0 < 10.0


def test_bad_dask_arguments(tmp_path, monkeypatch):
    with pytest.raises(oc.DefinitionError, match="local:N"):
        oc.sweep("zermelo", {"current": [0.1]}, dask="local:two", out=tmp_path)
    with pytest.raises(oc.DefinitionError, match="not both"):
        oc.sweep("zermelo", {"current": [0.1]}, dask="local:2", scheduler="tcp://x:1", out=tmp_path)
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if the extra were not installed
    with pytest.raises(oc.SweepError, match=r"pip install -e \"\.\[distributed\]\""):
        oc.sweep("zermelo", {"current": [0.1]}, dask="local:2", out=tmp_path)


# ----------------------------------------------------------------------------- plots and CLI
def test_plot_lines_heat_map_and_failed_cells(tmp_path):
    from octrans.sweeps.plot import plot_sweep

    result = oc.sweep("zermelo", {"current": [0.0, 0.5, 1.5], "speed": [1.0, 2.0]}, transcription="trapezoidal",
                      nodes=10, out=tmp_path, progress=False)
    assert len(result.failed) == 1  # current 1.5 >= speed 1.0
    for kwargs, name in (({}, "lines.png"), ({"x": "current", "y": "speed"}, "heat.png")):
        path = plot_sweep(result, tmp_path / name, **kwargs)
        assert path.stat().st_size > 10_000
    with pytest.raises(oc.DefinitionError, match="no column 'report.nothing'"):
        plot_sweep(result, tmp_path / "x.png", value="report.nothing")


def test_sweep_cli(tmp_path):
    out = tmp_path / "cli"
    r = subprocess.run([sys.executable, "-m", "octrans", "sweep", "zermelo", "--param", "current=0.0,0.5",
                        "--transcription", "trapezoidal,lgr", "--nodes", "10", "--out", str(out), "--plot"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "4 cells: 4 solved, 0 failed" in r.stdout
    assert (out / "sweep.png").exists() and (out / "results.md").exists()
    r = subprocess.run([sys.executable, "-m", "octrans", "sweep", "zermelo", "--param", "curent=0.0,0.5",
                        "--out", str(tmp_path / "bad")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no parameter 'curent'" in r.stderr
    assert not (tmp_path / "bad").exists()
    r = subprocess.run([sys.executable, "-m", "octrans", "sweep", "zermelo", "--param", "current=0:1:x",
                        "--out", str(tmp_path / "bad")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "START:STOP:COUNT" in r.stderr


def test_plugin_command_is_registered():
    r = subprocess.run([sys.executable, "-m", "octrans", "reproduce", "--help"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and "--refine" in r.stdout
    from octrans import registry

    assert registry.BUILTIN["problem"] == {}  # the core names no problem plugin
    assert isinstance(registry.lookup("command", "reproduce"), registry.Command)


def test_known_optimum_reaches_compare():
    from octrans.compare import known_optimum

    assert known_optimum("zermelo", {"current": 0.25}) == pytest.approx(_zermelo_tf(0.25), rel=1e-15)
    assert known_optimum("rocket-car", {"x0": 2.0}) == pytest.approx(1.0 + 2.0 * math.sqrt(2.5), rel=1e-15)
    assert known_optimum("brachistochrone", {"g": 9.0}) is None


def test_result_store_is_whole_after_write(tmp_path):
    store = ResultStore(tmp_path)
    assert store.done() == set()
    Path(tmp_path / "cells" / ".x.json.123.tmp").write_text("{half")
    assert store.done() == set()  # a temporary file is not a finished cell


# ----------------------------------------------------------------------------- review fixes
def test_keys_do_not_depend_on_order_int_or_float_or_fixed():
    a = Grid("zermelo", {"current": [0, 0.5], "speed": [1, 2]}).cells()
    b = Grid("zermelo", {"speed": [1.0, 2.0], "current": [0.0, 0.5]}).cells()
    assert {c.key for c in a} == {c.key for c in b}
    one = Grid("zermelo", {"current": [0.5]}, {"speed": 2}).cells()[0]
    assert one.key in {c.key for c in a}
    assert parse_values("tolerance", "1e-3:1e-5:3:log")[-1] == 1e-5  # rounded, so a typed 1e-5 is the same cell
    with pytest.raises(oc.DefinitionError, match="repeats a value"):
        Grid("zermelo", {"current": [0.5, 0.50]})


def test_restart_runs_everything_again(tmp_path):
    axes = {"current": [0.1, 0.2]}
    oc.sweep("zermelo", axes, nodes=10, out=tmp_path, progress=False)
    again = oc.sweep("zermelo", axes, nodes=10, out=tmp_path, restart=True, progress=False)
    assert again.ran == 2 and again.skipped == 0


def test_a_failing_report_keeps_the_solve(tmp_path, monkeypatch):
    import octrans.api

    build = octrans.api.problem

    def with_reports(name, **params):
        p = build(name, **params)
        p.add_report(lambda sol: {"series": np.linspace(0.0, 1.0, 3)})  # an array: saved as a list
        p.add_report(lambda sol: 1 / 0)
        return p

    monkeypatch.setattr(octrans.api, "problem", with_reports)
    (row,) = oc.sweep("zermelo", {"current": [0.5]}, nodes=10, out=tmp_path, progress=False).rows
    assert row["status"] == "optimal" and row["verified"]
    assert "ZeroDivisionError" in row["report_error"]


def test_lost_tasks_are_retried_by_the_next_run(tmp_path, monkeypatch):
    from octrans.sweeps import run

    def lost(task, options):
        raise RuntimeError("worker died")

    monkeypatch.setattr(run, "run_cells", lost)
    first = oc.sweep("zermelo", {"current": [0.1, 0.2]}, nodes=10, out=tmp_path, progress=False)
    assert [r["status"] for r in first.rows] == ["lost", "lost"] and "worker died" in first.rows[0]["exception"]
    assert not list((tmp_path / "cells").glob("*.json"))
    monkeypatch.undo()
    second = oc.sweep("zermelo", {"current": [0.1, 0.2]}, nodes=10, out=tmp_path, progress=False)
    assert second.ran == 2 and not second.failed


def test_time_limit_needs_a_solver_that_has_one(tmp_path, monkeypatch):
    from octrans.solvers.ipopt import Ipopt

    monkeypatch.setattr(Ipopt, "time_limit_option", None)
    with pytest.raises(oc.SweepError, match="solver 'ipopt' has no time limit option"):
        oc.sweep("zermelo", {"current": [0.1]}, time_limit=5.0, out=tmp_path)


def test_a_parameter_named_like_a_sweep_argument_goes_through_fixed(tmp_path):
    with pytest.raises(oc.DefinitionError, match="no parameter 'out'"):
        oc.sweep("zermelo", {"current": [0.1]}, fixed={"out": 1.0}, out=tmp_path)
