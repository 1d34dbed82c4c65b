"""Refinement cost against one solve on its final mesh (issue: answers to a stated accuracy, "at most
3x a single solve on its final mesh").

``python benchmarks/refinement_cost.py [PROBLEM:SCHEME ...]`` refines each case to 1e-6 and then
solves its final mesh cold (the default guess) and warm (from the refined solution), one line
per case with the three times, iterations and the ratios.
"""
import sys
import time

import numpy as np

import octrans as oc

cases = [("brachistochrone", "trapezoidal"), ("double-integrator", "hermite-simpson"), ("hypersensitive", "hermite-simpson"),
         ("hypersensitive", "lgr"), ("orbit-raising", "hermite-simpson"), ("shared-capacity", "hermite-simpson"), ("rocket-car", "lgr")]
if len(sys.argv) > 1: cases = [tuple(c.split(":")) for c in sys.argv[1:]]
for name, scheme in cases:
    p = oc.problem(name)
    t = time.perf_counter(); sol = oc.solve(p, scheme, tolerance=1e-6); T = time.perf_counter() - t
    info = sol._nlp.info
    if "degree" in info:
        kw = {"degree": [int(d) for d in np.atleast_1d(info["degree"])], "breaks": info["breaks"]}
    else:
        kw = {"mesh": info["tau"]}
    t = time.perf_counter(); cold = oc.solve(p, scheme, **kw); Tc = time.perf_counter() - t
    t = time.perf_counter(); warm = oc.solve(p, scheme, guess=sol, **kw); Tw = time.perf_counter() - t
    print(f"{name:18s} {scheme:16s} refine {T:6.2f}s ({len(sol.mesh_history)} meshes, {sum(h.iterations for h in sol.mesh_history)} its) | "
          f"final mesh cold {Tc:6.2f}s ({cold.stats['iterations']} its, {cold.status.value}) ratio {T/Tc:4.1f} | warm {Tw:5.2f}s ({warm.stats['iterations']} its) ratio {T/Tw:4.1f}", flush=True)
