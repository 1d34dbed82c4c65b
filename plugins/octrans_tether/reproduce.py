"""``octrans reproduce``: the seed paper's four electrodynamic-tether cases, table and figures.

Boost and deboost, each without and with librations, by compressed Hermite–Simpson on 400
uniform nodes and IPOPT — the paper's set-up (it used SNOPT) — with the paper's numbers beside
ours, then optionally the same cases on finer meshes to show the discretisation error.

The command is this plugin's, registered under the ``octrans.commands`` entry points
(:data:`command`); octrans' core names no plugin.
"""
from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

import octrans as oc
from octrans.registry import Command

from . import PAPER

CASES = [("boost", False), ("boost", True), ("deboost", False), ("deboost", True)]


def case_label(maneuver: str, librations: bool) -> str:
    return f"{maneuver}, {'librating' if librations else 'non-librating'}"


def case_slug(maneuver: str, librations: bool) -> str:
    return f"tether-{maneuver}-{'librating' if librations else 'rigid'}"


def solve_case(maneuver: str, librations: bool, nodes: int, *, field_radius: str = "orbit",
               solver: str = "ipopt", solver_options: dict | None = None, guess=None, verbose: bool = True,
               **params):
    problem = oc.problem("tether", maneuver=maneuver, librations=librations, field_radius=field_radius, **params)
    sol = oc.solve(problem, "hermite-simpson", nodes=nodes, solver=solver, solver_options=solver_options,
                    guess=guess, verbose=verbose)
    return problem, sol


def case_report(problem, sol, paper: dict) -> dict:
    """One row of the reproduction table."""
    a0_km = problem.tether_parameters.a0 / 1e3
    check = sol.verify()
    report = problem.report(sol)
    delta_a = report["delta_a_km"]
    delta_a_prop = (check.states["a"][-1] - 1.0) * a0_km
    return {
        "status": sol.status.value,
        "delta_a_km": delta_a,
        "paper_delta_a_km": paper["delta_a_km"],
        "variables": sol.stats["variables"],
        "equality_constraints": sol.stats["equality_constraints"],
        "iterations": sol.stats["iterations"],
        "wall_time_s": sol.stats["wall_time"],
        "hamiltonian_variation": sol.hamiltonian_spread,
        "paper_hamiltonian_variation": paper["hamiltonian_variation"],
        "costate_a_tf": sol.costates["a"][-1],
        "propagation_error": check.max_error,
        "propagation_worst_state": max(check.relative_errors, key=check.relative_errors.get),
        "constraint_violation": check.constraint_violation,
        "verified": check.ok,
        "objective_error": check.objective_error,
        "verify_tolerance": check.tolerance,
        "propagated_delta_a_km": delta_a_prop,
        "share_at_bound": report["share_at_bound"],
        "mean_current_A": report["mean_current_A"],
    }


def verify_notes(rows: list[tuple[str, dict]], nodes: int) -> list[str]:
    """What a failed ``verify()`` in the table means, case by case, and what to run instead."""
    failed = [(label, r) for label, r in rows if not r["verified"]]
    if not failed:
        return []
    notes = [f"verify FAILED for {label}: propagation {r['propagation_error']:.2e} (state {r['propagation_worst_state']}), "
             f"objective {r['objective_error']:.1e}, constraints {r['constraint_violation']:.1e}, against the tolerance "
             f"{r['verify_tolerance']:g}; Δa propagated {r['propagated_delta_a_km']:+.2f} km, collocated "
             f"{r['delta_a_km']:+.2f} km" for label, r in failed]
    notes.append(f"  {nodes} uniform nodes do not resolve these trajectories to verify()'s tolerance: "
                 "--refine 800 1600 shows the discretisation error, --tolerance 1e-5 refines each case (docs/tether.md)")
    return [*notes, ""]


def format_table(rows: list[tuple[str, dict]]) -> str:
    """A Markdown table of the reproduction."""
    head = ("| case | Δa [km] | paper | variables | eq. constraints | iterations | time [s] | "
            "H variation | paper | λ_a(tf) | propagation error | constraint violation | verify | Δa propagated [km] | "
            "at bound | mean I [A] |")
    sep = "|" + "---|" * 16
    lines = [head, sep]
    for label, r in rows:
        lines.append(
            f"| {label} | {r['delta_a_km']:+.1f} | {r['paper_delta_a_km']:+.1f} | {r['variables']} | "
            f"{r['equality_constraints']} | {r['iterations']} | {r['wall_time_s']:.1f} | "
            f"{r['hamiltonian_variation']:.2e} | {r['paper_hamiltonian_variation']:.2e} | {r['costate_a_tf']:+.4f} | "
            f"{r['propagation_error']:.1e} | {r['constraint_violation']:.1e} | {'ok' if r['verified'] else 'FAILED'} | "
            f"{r['propagated_delta_a_km']:+.2f} | {100 * r['share_at_bound']:.0f}% | "
            f"{r['mean_current_A']:+.2f} |"
        )
    return "\n".join(lines)


def plot_cases(solutions: dict, maneuver: str, path: Path, n0: float) -> None:
    """The paper's Fig. 1 / Fig. 2: current and elements, rigid and librating overlaid."""
    import matplotlib

    matplotlib.use("Agg", force=False)  # files only: no screen needed
    import matplotlib.pyplot as plt

    panels = [("I", "current I [A]", 1.0), ("a", "a [km]", None), ("e", "e", 1.0), ("i", "i [deg]", np.degrees(1)),
              ("Omega", "Ω [deg]", np.degrees(1)), ("omega", "ω [deg]", np.degrees(1)),
              ("theta", "θ [deg]", np.degrees(1)), ("phi", "φ [deg]", np.degrees(1))]
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for librations, style in ((False, {"color": "tab:blue", "lw": 1.0, "label": "no librations"}),
                              (True, {"color": "tab:red", "lw": 1.0, "alpha": 0.8, "label": "with librations"})):
        key = (maneuver, librations)
        if key not in solutions:
            continue
        problem, sol = solutions[key]
        a0_km = problem.tether_parameters.a0 / 1e3
        tt = np.linspace(sol.t0, sol.tf, 4000)
        vals = sol.interpolate(tt)
        for ax, (name, label, factor) in zip(axes.flat, panels):
            if name not in vals:
                continue
            y = vals[name] * (a0_km if name == "a" else factor)
            if name == "I":
                ax.step(sol.t, sol.controls["I"], where="mid", **style)
            else:
                ax.plot(tt, y, **style)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("τ = n₀ t [rad]")
    for ax in axes[0]:
        sec = ax.secondary_xaxis("top", functions=(lambda x: x / n0 / 3600.0, lambda h: h * 3600.0 * n0))
        sec.set_xlabel("t [h]", fontsize=8)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"Optimal orbit {maneuver} with an electrodynamic tether (Hermite–Simpson, {sol.t.size} nodes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def discretisation_study(solutions: dict, nodes: int, refine: list[int], **solve) -> tuple[str, dict]:
    """Each case on the finer uniform meshes ``refine``, each warm-started from the last: a table,
    and each case's solution on the last of them (as ``(problem, solution, nodes)``)."""
    lines = ["| case | " + " | ".join(f"Δa at {n} nodes [km]" for n in [nodes, *refine]) + " |",
             "|---|" + "---|" * (len(refine) + 1)]
    finest = {}
    for maneuver, librations in CASES:
        problem, sol = solutions[(maneuver, librations)]
        values = [problem.report(sol)["delta_a_km"]]
        guess = sol
        for n in refine:
            print(f"refining {case_label(maneuver, librations)} on {n} nodes ...", flush=True)
            _, fine = solve_case(maneuver, librations, n, guess=guess, verbose=False, **solve)
            values.append(problem.report(fine)["delta_a_km"])
            guess = fine
        finest[(maneuver, librations)] = (problem, guess, refine[-1])
        lines.append(f"| {case_label(maneuver, librations)} | " + " | ".join(f"{v:+.2f}" for v in values) + " |")
    return "\n".join(lines), finest


def tolerance_study(starts: dict, tolerance: float, out: Path, *, solver: str = "ipopt",
                    solver_options: dict | None = None, max_mesh_iterations: int = 10) -> str:
    """Each case refined by ``oc.solve(..., tolerance=)`` from its start ``(problem, solution,
    nodes)``: a table of Δa beside the paper's and the start's, with what the refinement
    reached; the refined solutions (with their mesh history) are saved to ``out`` as
    ``tether-...-refined.npz``.  Starting from a uniform chain's finest mesh rather than 400
    nodes matters for the librating boost: from 400 nodes its first refined mesh falls into
    the basin of a cold fine-mesh solve (+233.2 km against the chain's +239.4 km at 3200)."""
    header = ("| case | start: nodes, Δa [km] | Δa refined [km] | paper | estimate | points | meshes | status | "
              "time [s] |")
    lines = [header, "|---|" + "---|" * 8]
    for maneuver, librations in CASES:
        problem, sol, nodes = starts[(maneuver, librations)]
        label = case_label(maneuver, librations)
        print(f"refining {label} to tolerance {tolerance:g} from {nodes} nodes ...", flush=True)
        t0 = time.perf_counter()
        fine = oc.solve(problem, "hermite-simpson", nodes=nodes, guess=sol, tolerance=tolerance, solver=solver,
                        solver_options=solver_options, max_mesh_iterations=max_mesh_iterations)
        elapsed = time.perf_counter() - t0
        print(f"  {fine.status}: {fine.message}", flush=True)
        fine.save(out / f"{case_slug(maneuver, librations)}-refined.npz")
        coarse_da, fine_da = problem.report(sol)["delta_a_km"], problem.report(fine)["delta_a_km"]
        lines.append(f"| {label} | {nodes}: {coarse_da:+.2f} | {fine_da:+.2f} | "
                     f"{PAPER[(maneuver, librations)]['delta_a_km']:+.1f} | {fine.error_estimate.max:.1e} | "
                     f"{fine.t.size} | {len(fine.mesh_history)} | {fine.status} | {elapsed:.1f} |")
    return "\n".join(lines)


def reproduce(out: str | Path = "octrans-output/reproduce", nodes: int = 400, field_radius: str = "orbit",
              refine: list[int] | None = None, solver: str = "ipopt", solver_options: dict | None = None,
              verbose: bool = True, tolerance: float | None = None, max_mesh_iterations: int = 10) -> int:
    """Solve the paper's four cases, print the table, write figures and solution files to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    solutions, rows = {}, []
    t_all = time.perf_counter()
    for k, (maneuver, librations) in enumerate(CASES, 1):
        label = case_label(maneuver, librations)
        print(f"[{k}/4] {label}: compressed Hermite–Simpson, {nodes} nodes, {solver} ...", flush=True)
        problem, sol = solve_case(maneuver, librations, nodes, field_radius=field_radius, solver=solver,
                                  solver_options=solver_options, verbose=verbose)
        solutions[(maneuver, librations)] = (problem, sol)
        row = case_report(problem, sol, PAPER[(maneuver, librations)])
        rows.append((label, row))
        print(f"[{k}/4] {label}: {sol.status}, Δa = {row['delta_a_km']:+.2f} km (paper {row['paper_delta_a_km']:+.1f}),"
              f" {row['iterations']} iterations, {row['wall_time_s']:.1f} s", flush=True)
        sol.save(out / f"{case_slug(maneuver, librations)}.npz")

    n0 = next(iter(solutions.values()))[0].tether_parameters.n0
    for maneuver, fig in (("boost", "fig1-boost.png"), ("deboost", "fig2-deboost.png")):
        plot_cases(solutions, maneuver, out / fig, n0)
    table = format_table(rows)
    with open(out / "table.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", *rows[0][1].keys()])
        for label, r in rows:
            w.writerow([label, *r.values()])

    refine_table, starts = "", {key: (problem, sol, nodes) for key, (problem, sol) in solutions.items()}
    if refine:
        refine_table, starts = discretisation_study(solutions, nodes, refine, field_radius=field_radius,
                                                    solver=solver, solver_options=solver_options)
    tolerance_table = tolerance_study(starts, tolerance, out, solver=solver, solver_options=solver_options,
                                      max_mesh_iterations=max_mesh_iterations) if tolerance else ""

    notes = verify_notes(rows, nodes)
    text = [f"# octrans reproduce: electrodynamic tether, field_radius={field_radius!r}", "", table, "", *notes]
    if refine_table:
        text += ["## Discretisation study (warm-started refinements)", "", refine_table, ""]
    if tolerance_table:
        text += [f"## Mesh refinement to tolerance={tolerance:g}", "", tolerance_table, ""]
    (out / "table.md").write_text("\n".join(text))
    print()
    print(table)
    for note in notes:
        print(note)
    for extra in (refine_table, tolerance_table):
        if extra:
            print()
            print(extra)
    print()
    print(f"total time {time.perf_counter() - t_all:.1f} s")
    print(f"wrote figures, table and solutions to {out.resolve()}")
    return 0 if all(r["status"] in ("optimal", "optimal_inaccurate") for _, r in rows) else 1


def _add_arguments(p) -> None:
    from octrans.cli import _param

    p.add_argument("--out", "-o", default="octrans-output/reproduce")
    p.add_argument("--nodes", "-n", type=int, default=400)
    p.add_argument("--field-radius", default="orbit", choices=["orbit", "initial", "initial-position"],
                   help="dipole field at the orbit radius (default), frozen at a0, or at the initial position's radius")
    p.add_argument("--quiet", "-q", action="store_true", help="no solver line per iteration")
    p.add_argument("--refine", type=int, nargs="*", default=None,
                   help="also solve on these node counts to show the discretisation error (e.g. 800 1600)")
    p.add_argument("--solver", default="ipopt")
    p.add_argument("--option", "-O", type=_param, action="append", help="solver option NAME=VALUE")
    p.add_argument("--tolerance", type=float, default=None,
                   help="also refine each case until the error estimate is below this (e.g. 1e-5), from its "
                        "--nodes solution or, with --refine, from the finest uniform one, and print the refined "
                        "Δa beside the paper's and the start's")
    p.add_argument("--max-mesh-iterations", type=int, default=10, help="meshes each --tolerance refinement may solve")
    p.add_argument("--final-time", type=float, default=None,
                   help="the four cases over this horizon instead (e.g. 1000: about 160 orbits), at the paper's node "
                        "density, twice it when librating, unless --nodes is given; writes its own table and figures")


def _run(args) -> int:
    if args.final_time is not None and args.final_time != 100.0:
        from .long_transfer import long_transfer

        if args.final_time <= 0 or args.refine or args.tolerance:
            raise oc.DefinitionError("--final-time must be positive and is not combined with --refine or --tolerance")
        nodes = args.nodes if args.nodes != 400 else None
        return long_transfer(args.out, args.final_time, nodes=nodes, solver=args.solver,
                             solver_options=dict(args.option or []), verbose=not args.quiet)
    return reproduce(out=args.out, nodes=args.nodes, field_radius=args.field_radius, refine=args.refine,
                     solver=args.solver, solver_options=dict(args.option or []), verbose=not args.quiet,
                     tolerance=args.tolerance, max_mesh_iterations=args.max_mesh_iterations)


#: ``octrans reproduce``, registered in pyproject.toml under ``octrans.commands``
command = Command(help="the seed paper's four tether cases, table and figures", add_arguments=_add_arguments,
                  run=_run)
