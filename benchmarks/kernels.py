"""Compiled against interpreted derivative kernels on the tether (HS + IPOPT), one line per run.

``python benchmarks/kernels.py [NODES ...]`` (default 400) solves the four cases of the seed
paper twice per mesh, with ``compile=False`` and ``compile=True``, and prints Δa, IPOPT's
iterations, the solve time, the share of it spent evaluating functions and derivatives
(IPOPT's own timers), the compile time and the Δa difference between the two.  Run it twice
to see the cache: the second run compiles nothing.
"""
import sys

import octrans as oc


def delta_a_km(problem, sol) -> float:
    return (sol.states["a"][-1] - 1.0) * problem.tether_parameters.a0 / 1e3


def main(nodes_list):
    for nodes in nodes_list:
        for maneuver in ("boost", "deboost"):
            for librations in (False, True):
                problem = oc.problem("tether", maneuver=maneuver, librations=librations)
                runs = {}
                for compile in (False, True):
                    sol = oc.solve(problem, "hermite-simpson", nodes=nodes, compile=compile)
                    runs[compile] = sol
                    st = sol.stats
                    print(f"{problem.name:24s} {nodes:5d} compile={compile!s:5s} {sol.status.value:10s} "
                          f"da {delta_a_km(problem, sol):+10.4f} km {st['iterations']:4d} its "
                          f"solve {st['solve_time']:7.2f} s evaluations {st['function_evaluation_time'] / st['solve_time']:5.1%} "
                          f"transcribe {st['transcribe_time']:6.2f} s (compile {st['kernel_compile_time']:5.1f} s, "
                          f"{st['kernels_compiled']} compiled, {st['kernels_from_cache']} cached)", flush=True)
                diff = abs(delta_a_km(problem, runs[True]) - delta_a_km(problem, runs[False]))
                print(f"{'':24s} {nodes:5d} |da(compiled) - da(interpreted)| = {diff:.1e} km; "
                      f"solve time ratio {runs[True].stats['solve_time'] / runs[False].stats['solve_time']:.2f}", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [400])
