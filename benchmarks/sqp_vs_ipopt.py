"""SQP against IPOPT on the tether (4 cases, 400 nodes) and the brachistochrone, one line per run.

``python benchmarks/sqp_vs_ipopt.py`` prints the figures of the tables in docs/solvers.md:
status, Δa (tether), objective, relative objective difference to IPOPT, iterations, solve time
and the KKT residual of :mod:`octrans.kkt` (the same function for both solvers).
"""
import octrans as oc
from octrans.solvers.sqp import SQP

# our SQP as it comes, and its plain active-set SQP alone (no interior start, no face steps)
TETHER_SOLVERS = [("ipopt", "ipopt", {}), ("sqp", "sqp", {}), ("sqp-plain", "sqp", {**SQP.PLAIN, "max_iter": 400})]


def line(sol, ref: float) -> str:
    rel = abs(sol.objective - ref) / abs(ref)
    return (f"{sol.status.value:18s} objective {sol.objective:.12f} (rel. diff. {rel:.1e}) "
            f"{sol.stats['iterations']:4d} iterations {sol.stats['solve_time']:7.2f} s "
            f"KKT {sol.kkt_residuals().max:.1e}")


def main():
    for maneuver in ("boost", "deboost"):
        for librations in (False, True):
            problem = oc.problem("tether", maneuver=maneuver, librations=librations)
            ref = None
            for label, solver, options in TETHER_SOLVERS:
                sol = oc.solve(problem, "hermite-simpson", nodes=400, solver=solver, solver_options=options)
                ref = sol.objective if ref is None else ref
                da = (sol.states["a"][-1] - 1) * problem.tether_parameters.a0 / 1e3
                print(f"{problem.name:24s} {label:13s} da {da:+9.3f} km {line(sol, ref)}", flush=True)
    problem = oc.problem("brachistochrone")
    for scheme, nodes in (("trapezoidal", 40), ("trapezoidal", 200), ("hermite-simpson", 40), ("hermite-simpson", 200)):
        ref = None
        for solver in ("ipopt", "sqp"):
            sol = oc.solve(problem, scheme, nodes=nodes, solver=solver)
            ref = sol.objective if ref is None else ref
            print(f"brachistochrone {scheme:15s} {nodes:4d} {solver:6s} {line(sol, ref)}", flush=True)


if __name__ == "__main__":
    main()
