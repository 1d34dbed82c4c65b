"""IPOPT's options on the long tether transfer, one line per setting (docs/performance.md).

``python benchmarks/ipopt_options.py [NODES] [FINAL_TIME] [--librations] [--deboost]`` (default
2000 nodes, τ_f = 1000, rigid boost, compiled kernels) prints iterations, wall time and Δa for
each setting of :data:`SETTINGS`; ``--sequence 1000,4000`` instead solves the meshes in turn,
each warm-started from the last; ``--settings I,J`` runs only those of :data:`SETTINGS`.
"""
import sys
import time

import octrans as oc

SETTINGS = [
    {},
    {"nlp_scaling_method": "none"},
    {"mu_init": 1e-3},
    {"bound_mult_init_method": "mu-based"},
    {"mu_linear_decrease_factor": 0.1},
    {"mu_strategy": "adaptive"},
    {"mu_strategy": "adaptive", "mu_oracle": "probing"},
    {"mu_strategy": "adaptive", "adaptive_mu_globalization": "never-monotone-mode"},
    {"mu_superlinear_decrease_power": 1.2},
]


def run(problem, meshes, options) -> str:
    t0, sol, its = time.perf_counter(), None, []
    for nodes in meshes:
        sol = oc.solve(problem, "hermite-simpson", nodes=nodes, guess=sol, solver_options=options)
        its.append(sol.stats["iterations"])
    return (f"{options!s:55s} {sol.status.value:10s} Δa {problem.report(sol)['delta_a_km']:+10.3f} km "
            f"iterations {'+'.join(map(str, its)):>10s} wall {time.perf_counter() - t0:7.1f} s")


def _take(argv, flag):
    """The value after ``flag`` in ``argv`` (or None) and ``argv`` without both."""
    if flag not in argv:
        return None, argv
    i = argv.index(flag)
    return argv[i + 1], argv[:i] + argv[i + 2:]


def main(argv):
    sequence, argv = _take(argv, "--sequence")
    chosen, argv = _take(argv, "--settings")
    librations, deboost = "--librations" in argv, "--deboost" in argv
    argv = [a for a in argv if a not in ("--librations", "--deboost")]
    nodes = int(argv[0]) if argv else 2000
    final_time = float(argv[1]) if len(argv) > 1 else 1000.0
    problem = oc.problem("tether", maneuver="deboost" if deboost else "boost", librations=librations,
                         final_time=final_time)
    if sequence:
        print(run(problem, [int(n) for n in sequence.split(",")], {}), flush=True)
        return
    settings = [SETTINGS[int(i)] for i in chosen.split(",")] if chosen else SETTINGS
    for options in settings:
        print(run(problem, [nodes], options), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
