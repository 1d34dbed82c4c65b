"""Every scheme x IPOPT with ``tolerance=`` on the published suite: status, objective error,
estimate, final mesh size, meshes and time.

    python benchmarks/refinement_table.py [TOL] [SCHEMES] [PROBLEMS] [--free-switches] [--verify]

(comma-separated; defaults 1e-6, the six built-in schemes, the suite plus the refinement cases,
the hypersensitive problem and the Alp rider; "restarted": meshes solved again from the initial
guess after their warm start failed; ``--free-switches``: ``oc.solve(..., free_switches=True)``, local schemes only;
``--verify``: a last column with ``sol.verify().ok``).
"""
import importlib
import sys
import time

from octrans_textbook.suite import REFINEMENT_CASES, SUITE, relative_error

import octrans as oc

SCHEMES = ["trapezoidal", "hermite-simpson", "hermite-simpson-separated", "lgr", "lgl", "lg"]


def main(argv):
    free, check = "--free-switches" in argv, "--verify" in argv
    argv = [a for a in argv if a not in ("--free-switches", "--verify")]
    tol = float(argv[0]) if argv else 1e-6
    schemes = argv[1].split(",") if len(argv) > 1 else SCHEMES
    cases = {**SUITE, **REFINEMENT_CASES}
    names = argv[2].split(",") if len(argv) > 2 else list(cases)
    print("| problem | scheme | status | objective error | estimate | points | meshes | restarted | time [s] |"
          + (" verify |" if check else ""))
    print("|---|---|---|---|---|---|---|---|---|" + ("---|" if check else ""))
    for name in names:
        mod, fn = cases[name]["factory"].split(":")
        problem = getattr(importlib.import_module(mod), fn)()
        for scheme in schemes:
            t0 = time.perf_counter()
            sol = oc.solve(problem, scheme, tolerance=tol, free_switches=free)
            dt = time.perf_counter() - t0
            restarted = sum(r.restarted for r in sol.mesh_history)
            print(f"| {name} | {scheme} | {sol.status.value} | {relative_error(name, sol.objective):.1e} | "
                  f"{sol.error_estimate.max:.1e} | {sol.t.size} | {len(sol.mesh_history)} | {restarted} | {dt:.2f} |"
                  + (f" {'ok' if sol.verify().ok else 'FAILED'} |" if check else ""), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
