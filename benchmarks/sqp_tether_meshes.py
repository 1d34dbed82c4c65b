"""SQP against IPOPT on the tether's four cases at finer meshes, one line per solve.

``python benchmarks/sqp_tether_meshes.py [NODES ...]`` (default 800 1600) solves each case with
Hermite–Simpson by IPOPT and then by the SQP (its defaults: the tether asks for the ``bang-bang``
preset), each cold from the default guess, and prints Δa, the objective, iterations, wall
time and the solver's own time (``stats["solve_time"]``, without the transcription); the SQP's
lines add the ratio of the two wall times and the SQP's relative objective difference to
IPOPT's (positive: worse, for the boost's maximisation too).  The figures of docs/solvers.md
("The tether at 800 and 1600 nodes") come from one run.  ``--repeats K``: the best of K solves
by each solver, one after the other (``python benchmarks/sqp_tether_meshes.py 400 --repeats 2``
for the 400-node ratios of docs/solvers.md, session 17; ``--repeats 3`` and the SQP's solver
times for session 27's table).
"""
import sys
import time

from octrans_tether import tether_report

import octrans as oc


def solve(problem, nodes: int, solver: str, repeats: int = 1):
    """The last solution, the best wall time and the best solver time (``stats["solve_time"]``)."""
    best, best_solve = float("inf"), float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        sol = oc.solve(problem, "hermite-simpson", nodes=nodes, solver=solver)
        best = min(best, time.perf_counter() - t)
        best_solve = min(best_solve, sol.stats["solve_time"])
    return sol, best, best_solve


def main(argv):
    repeats = 1
    if "--repeats" in argv:
        k = argv.index("--repeats")
        repeats, argv = int(argv[k + 1]), argv[:k] + argv[k + 2:]
    for nodes in [int(a) for a in argv] or [800, 1600]:
        for maneuver in ("boost", "deboost"):
            for librations in (False, True):
                problem = oc.problem("tether", maneuver=maneuver, librations=librations)
                sense = problem.compile().sense
                ip, t_ip, s_ip = solve(problem, nodes, "ipopt", repeats)
                sq, t_sq, s_sq = solve(problem, nodes, "sqp", repeats)
                for label, sol, wall, solve_time in (("ipopt", ip, t_ip, s_ip), ("sqp", sq, t_sq, s_sq)):
                    da = tether_report(sol, problem.tether_parameters)["delta_a_km"]
                    line = (f"{nodes:5d} {problem.name:24s} {label:5s} {sol.status.value:10s} da {da:+9.4f} km "
                            f"objective {sol.objective:.10f} {sol.stats['iterations']:4d} it {wall:6.1f} s "
                            f"(solver {solve_time:6.2f} s)")
                    if label == "sqp":
                        worse = sense * (sol.objective - ip.objective) / abs(ip.objective)
                        line += f"  SQP/IPOPT {t_sq / t_ip:.1f}, worse by {worse:+.1e}"
                    print(line, flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
