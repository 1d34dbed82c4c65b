"""Method comparison: every scheme × solver × mesh on a problem, against a reference.

``octrans compare PROBLEM --transcriptions a,b --solvers x,y --nodes 20,40,80`` or
:func:`compare` from Python.  The reference is the problem's known optimum where its plugin
publishes one (``KNOWN_OPTIMA`` in the plugin module), else a converged Hermite–Simpson
solution on a fine mesh, computed once and cached in the output folder.
"""
from __future__ import annotations

import csv
import importlib
import json
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import api, registry
from .errors import DefinitionError

PSEUDOSPECTRAL_DEGREE = 8


@dataclass
class Case:
    problem: str
    transcription: str
    solver: str
    nodes: int
    objective: float
    error: float
    propagation_error: float
    hamiltonian_spread: float
    variables: int
    constraints: int
    iterations: int
    wall_time: float
    transcribe_time: float
    solve_time: float
    evaluation_time: float
    status: str


def mesh_arguments(transcription: str, nodes: int, degree: int = PSEUDOSPECTRAL_DEGREE) -> dict[str, int]:
    """``nodes=`` for local schemes; about ``nodes`` collocation points for pseudospectral ones."""
    cls = registry.lookup("transcription", transcription)
    if "nodes" in cls.mesh_arguments:
        return {"nodes": int(nodes)}
    return {"segments": max(1, round(nodes / degree)), "degree": degree}


def known_optimum(problem_name: str, params: dict) -> float | None:
    """The plugin's published optimum for ``problem_name`` with default parameters, if any."""
    if params:
        return None
    target = registry.BUILTIN["problem"].get(problem_name)
    if target is None:
        return None
    module = importlib.import_module(target.split(":")[0])
    return getattr(module, "KNOWN_OPTIMA", {}).get(problem_name)


def _run_case(problem_name: str, params: dict, transcription: str, solver: str, nodes: int, degree: int,
              reference: float) -> tuple[dict, dict]:
    problem = api.problem(problem_name, **params)
    sol = api.solve(problem, transcription, solver=solver, **mesh_arguments(transcription, nodes, degree))
    try:
        prop = sol.verify().max_error if sol.success else float("nan")
    except Exception:  # noqa: BLE001 - a failed check is reported, not raised
        prop = float("nan")
    st = sol.stats
    case = Case(problem_name, transcription, solver, int(sol.t.size), sol.objective,
                abs(sol.objective - reference) / max(abs(reference), 1e-300), prop, sol.hamiltonian_spread,
                st["variables"], st["constraints"], st["iterations"], st["wall_time"], st["transcribe_time"],
                st["solve_time"], st.get("function_evaluation_time", float("nan")), sol.status.value)
    tt = np.linspace(sol.t0, sol.tf, 600)
    controls = {k: v.tolist() for k, v in sol.interpolate(tt).items() if k in sol.controls}
    return asdict(case), {"t": tt.tolist(), "controls": controls}


def reference_value(problem_name: str, params: dict, out: Path, nodes: int) -> tuple[float, str]:
    """Known optimum, or a fine Hermite–Simpson solution (cached in ``out``)."""
    known = known_optimum(problem_name, params)
    if known is not None:
        return float(known), "known optimum"
    cache = out / f"reference-{problem_name}.json"
    key = {"problem": problem_name, "params": params, "nodes": nodes}
    if cache.exists():
        data = json.loads(cache.read_text())
        if data.get("key") == key:
            return float(data["objective"]), f"Hermite–Simpson on {nodes} nodes (cached)"
    print(f"reference: solving {problem_name} with Hermite–Simpson on {nodes} nodes ...", flush=True)
    problem = api.problem(problem_name, **params)
    coarse = api.solve(problem, "hermite-simpson", nodes=max(nodes // 8, 20))
    sol = api.solve(problem, "hermite-simpson", nodes=nodes, guess=coarse if coarse.success else None)
    if not sol.success:
        raise DefinitionError(f"the reference solve failed ({sol.status}): {sol.message}")
    cache.write_text(json.dumps({"key": key, "objective": sol.objective}))
    return float(sol.objective), f"Hermite–Simpson on {nodes} nodes"


def compare(problem: str, transcriptions: Sequence[str] = ("trapezoidal", "hermite-simpson"),
            solvers: Sequence[str] = ("ipopt",), nodes: Sequence[int] = (20, 40, 80), *,
            params: dict[str, Any] | None = None, degree: int = PSEUDOSPECTRAL_DEGREE, jobs: int = 1,
            out: str | Path = "octrans-output/compare", reference_nodes: int | None = None,
            figures: bool = True) -> list[Case]:
    """Run the grid, write ``table.csv``, ``table.md`` and figures to ``out``; return the cases."""
    params = dict(params or {})
    for t in transcriptions:
        registry.lookup("transcription", t)
    for s in solvers:
        registry.lookup("solver", s)
    if not nodes or any(int(n) < 2 for n in nodes):
        raise DefinitionError(f"nodes must be a list of integers >= 2, got {list(nodes)}")
    if jobs < 1:
        raise DefinitionError(f"jobs must be >= 1, got {jobs}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ref, ref_kind = reference_value(problem, params, out, reference_nodes or 8 * max(nodes))
    grid = [(t, s, n) for t in transcriptions for s in solvers for n in nodes]
    rows: list[dict] = []
    traces: dict[tuple, dict] = {}
    t0 = time.perf_counter()

    def progress(k, case):
        bar = "#" * int(30 * k / len(grid))
        print(f"\r[{bar:<30s}] {k}/{len(grid)}  {case['transcription']}/{case['solver']}/{case['nodes']}: "
              f"{case['status']}, error {case['error']:.1e}   ", end="", flush=True)

    if jobs == 1:
        for k, (t, s, n) in enumerate(grid, 1):
            case, trace = _run_case(problem, params, t, s, n, degree, ref)
            rows.append(case)
            traces[(t, s, n)] = trace
            progress(k, case)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_run_case, problem, params, t, s, n, degree, ref): (t, s, n) for t, s, n in grid}
            for k, fut in enumerate(as_completed(futures), 1):
                case, trace = fut.result()
                rows.append(case)
                traces[futures[fut]] = trace
                progress(k, case)
        order = {g: i for i, g in enumerate(grid)}
        rows.sort(key=lambda r: order.get((r["transcription"], r["solver"], _requested(r, nodes)), 0))
    print(f"\ndone in {time.perf_counter() - t0:.1f} s; reference {ref:.12g} ({ref_kind})")
    cases = [Case(**r) for r in rows]
    write_tables(cases, out, ref, ref_kind)
    if figures:
        write_figures(cases, traces, out, problem)
    print(f"wrote {out / 'table.md'}, {out / 'table.csv'} and figures to {out.resolve()}")
    return cases


def _requested(row, nodes):
    return min(nodes, key=lambda n: abs(n - row["nodes"]))


COLUMNS = ("transcription", "solver", "nodes", "objective", "error", "propagation_error", "hamiltonian_spread",
           "variables", "constraints", "iterations", "wall_time", "transcribe_time", "solve_time",
           "evaluation_time", "status")


def write_tables(cases: list[Case], out: Path, ref: float, ref_kind: str) -> str:
    with open(out / "table.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for c in cases:
            w.writerow([getattr(c, k) for k in COLUMNS])
    lines = [f"Reference objective {ref:.12g} ({ref_kind}).", "",
             ("| scheme | solver | nodes | objective | rel. error | propagation | H spread | vars | cons | iters | "
              "time [s] | transcribe | solve | evaluations | status |"), "|" + "---|" * 15]
    for c in cases:
        lines.append(f"| {c.transcription} | {c.solver} | {c.nodes} | {c.objective:.10g} | {c.error:.1e} | "
                     f"{c.propagation_error:.1e} | {c.hamiltonian_spread:.1e} | {c.variables} | {c.constraints} | "
                     f"{c.iterations} | {c.wall_time:.3f} | {c.transcribe_time:.3f} | {c.solve_time:.3f} | "
                     f"{c.evaluation_time:.3f} | {c.status} |")
    text = "\n".join(lines) + "\n"
    (out / "table.md").write_text(text)
    print(text)
    return text


def write_figures(cases: list[Case], traces: dict, out: Path, problem: str) -> None:
    from .plotting import _pyplot

    plt = _pyplot()
    methods = sorted({(c.transcription, c.solver) for c in cases})
    floor = 1e-16
    for xkey, fname, xlabel in (("wall_time", "error-vs-time.png", "wall time [s]"),
                                ("nodes", "error-vs-nodes.png", "nodes")):
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        for tr, so in methods:
            sel = sorted((c for c in cases if c.transcription == tr and c.solver == so and c.status.startswith("optimal")),
                         key=lambda c: getattr(c, xkey))
            if sel:
                ax.loglog([getattr(c, xkey) for c in sel], [max(c.error, floor) for c in sel], "o-", label=f"{tr} / {so}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("relative error of the objective")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        ax.set_title(f"{problem}: {'cost against accuracy' if xkey == 'wall_time' else 'convergence'}")
        fig.tight_layout()
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    for (tr, so, n), trace in sorted(traces.items()):
        if n != max(k[2] for k in traces if k[0] == tr and k[1] == so):
            continue
        for name, vals in trace["controls"].items():
            ax.plot(trace["t"], vals, lw=1, label=f"{name}: {tr} / {so} / {n}")
    ax.set_xlabel("t")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{problem}: controls on the finest mesh of each method")
    fig.tight_layout()
    fig.savefig(out / "controls.png", dpi=110)
    plt.close(fig)


def main_args(args) -> int:
    params = dict(args.param or [])
    compare(args.problem, [s for s in args.transcriptions.split(",") if s], [s for s in args.solvers.split(",") if s],
            [int(n) for n in args.nodes.split(",") if n], params=params, degree=args.degree, jobs=args.jobs,
            out=args.out, reference_nodes=args.reference_nodes)
    return 0

