"""The long transfer: the seed paper's four cases over a longer horizon (``octrans reproduce
--final-time 1000``: about 160 orbits, where the paper stopped at 100 rad).

Nobody has published these numbers, so each case is checked the way the 100-rad cases are
(Hamiltonian constancy, an independent propagation, ``lambda_a(tf) = -/+1``), and its rate of
change of the semimajor axis per orbit is set beside that of the same case over 100 rad
solved at the same node density.
"""
from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import octrans as oc
from octrans.refinement.switches import find_switches

from .reproduce import CASES, case_label, case_slug, plot_cases

#: nodes per radian of mean anomaly of the seed paper's mesh (400 nodes over 100 rad); the long
#: transfer uses at least this density, more for the librating cases (their librations have a
#: period of about 1.5 rad)
PAPER_DENSITY = 4.0


def default_nodes(final_time: float, librations: bool) -> int:
    """Nodes for a horizon: the paper's density for the rigid cases, twice it when librating
    (``tau_f = 1000``: 4000 and 8000 nodes)."""
    return math.ceil(PAPER_DENSITY * final_time * (2 if librations else 1))


def per_orbit_km(problem, sol, final_time: float) -> float:
    """The semimajor-axis change per orbit (2 pi of mean anomaly) over a horizon ``final_time``."""
    return problem.report(sol)["delta_a_km"] / (final_time / (2 * math.pi))


def long_case(maneuver: str, librations: bool, final_time: float, nodes: int, *, solver: str = "ipopt",
              solver_options: dict | None = None, verbose: bool = False) -> dict:
    """Solve one case over ``final_time`` and over 100 rad at the same density; its table row."""
    problem = oc.problem("tether", maneuver=maneuver, librations=librations, final_time=final_time)
    sol = oc.solve(problem, "hermite-simpson", nodes=nodes, solver=solver, solver_options=solver_options,
                   verbose=verbose)
    short = oc.problem("tether", maneuver=maneuver, librations=librations)
    short_sol = oc.solve(short, "hermite-simpson", nodes=max(round(nodes * 100.0 / final_time), 50),
                         solver=solver, solver_options=solver_options)
    check = sol.verify()
    return {
        "problem": problem, "solution": sol,
        "status": sol.status.value,
        "nodes": nodes,
        "delta_a_km": problem.report(sol)["delta_a_km"],
        "iterations": sol.stats["iterations"],
        "wall_time_s": sol.stats["wall_time"],
        "hamiltonian_variation": sol.hamiltonian_spread,
        "costate_a_tf": sol.costates["a"][-1],
        "propagation_error": check.max_error,
        "verified": check.ok,
        "switches": len(find_switches(sol, problem.compile())),
        "per_orbit_km": per_orbit_km(problem, sol, final_time),
        "per_orbit_100rad_km": per_orbit_km(short, short_sol, 100.0),
    }


COLUMNS = ("status", "nodes", "delta_a_km", "iterations", "wall_time_s", "hamiltonian_variation", "costate_a_tf",
           "propagation_error", "verified", "switches", "per_orbit_km", "per_orbit_100rad_km")


def format_long_table(rows: list[tuple[str, dict]], final_time: float) -> str:
    head = (f"| case (τ_f = {final_time:g}) | nodes | Δa [km] | iterations | time [s] | H variation | λ_a(tf) | "
            "propagation error | verify | switches | Δa per orbit [km] | per orbit over 100 rad [km] |")
    lines = [head, "|" + "---|" * 12]
    for label, r in rows:
        lines.append(f"| {label} | {r['nodes']} | {r['delta_a_km']:+.2f} | {r['iterations']} | {r['wall_time_s']:.1f} | "
                     f"{r['hamiltonian_variation']:.2e} | {r['costate_a_tf']:+.4f} | {r['propagation_error']:.1e} | "
                     f"{'ok' if r['verified'] else 'FAILED'} | {r['switches']} | {r['per_orbit_km']:+.3f} | "
                     f"{r['per_orbit_100rad_km']:+.3f} |")
    return "\n".join(lines)


def long_transfer(out: str | Path, final_time: float, *, nodes: int | None = None, solver: str = "ipopt",
                  solver_options: dict | None = None, verbose: bool = False) -> int:
    """All four cases over ``final_time``: the table (printed, ``table.md``, ``table.csv``), the
    figures and the solution files in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    rows, solutions = [], {}
    for k, (maneuver, librations) in enumerate(CASES, 1):
        label = case_label(maneuver, librations)
        n = nodes or default_nodes(final_time, librations)
        print(f"[{k}/4] {label}: tau_f = {final_time:g}, Hermite–Simpson, {n} nodes, {solver} ...", flush=True)
        row = long_case(maneuver, librations, final_time, n, solver=solver, solver_options=solver_options,
                        verbose=verbose)
        solutions[(maneuver, librations)] = (row.pop("problem"), row.pop("solution"))
        solutions[(maneuver, librations)][1].save(out / f"{case_slug(maneuver, librations)}-tf{final_time:g}.npz")
        rows.append((label, row))
        print(f"[{k}/4] {label}: {row['status']}, Δa = {row['delta_a_km']:+.2f} km, {row['iterations']} iterations, "
              f"{row['wall_time_s']:.1f} s, {row['switches']} switches", flush=True)
    n0 = next(iter(solutions.values()))[0].tether_parameters.n0
    for maneuver in ("boost", "deboost"):
        plot_cases(solutions, maneuver, out / f"long-{maneuver}-tf{final_time:g}.png", n0)
    table = format_long_table(rows, final_time)
    (out / "table.md").write_text(f"# octrans reproduce --final-time {final_time:g}\n\n{table}\n")
    with open(out / "table.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", *COLUMNS])
        for label, r in rows:
            w.writerow([label, *(r[c] for c in COLUMNS)])
    print()
    print(table)
    print()
    print(f"total time {time.perf_counter() - t_all:.1f} s")
    print(f"wrote figures, table and solutions to {out.resolve()}")
    return 0 if all(r["status"] in ("optimal", "optimal_inaccurate") for _, r in rows) else 1
