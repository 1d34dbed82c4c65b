"""The ``octrans`` command line: ``list``, ``solve``, ``reproduce``, ``compare``."""
from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

from . import api
from .errors import OctransError


def _param(text: str) -> tuple[str, object]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--param and --option take NAME=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def _describe(kind: str, name: str) -> str:
    """One line about a registered entry: the class's or the built problem's description."""
    from . import registry

    try:
        obj = registry.lookup(kind, name)
        if kind == "problem":
            return obj().description
        return getattr(obj, "description", "") or (obj.__doc__ or "").strip().splitlines()[0]
    except Exception:  # noqa: BLE001 - a listing must not fail on one entry
        return ""


def cmd_list(args) -> int:
    for title, kind, names in (("transcriptions", "transcription", api.transcriptions()),
                               ("solvers", "solver", api.solvers()), ("problems", "problem", api.problems())):
        print(f"{title}:")
        for n in names:
            print(f"  {n:28s} {_describe(kind, n)}".rstrip())
    return 0


def cmd_solve(args) -> int:
    params = dict(args.param or [])
    problem = api.problem(args.problem, **params)
    mesh = {}
    if args.nodes is not None:
        mesh["nodes"] = args.nodes
    if args.segments is not None:
        mesh["segments"] = args.segments
    if args.degree is not None:
        mesh["degree"] = args.degree
    print(f"solving {args.problem} with {args.transcription} {mesh or ''} and {args.solver} ...", flush=True)
    if args.tolerance is not None:
        mesh.update(tolerance=args.tolerance, max_mesh_iterations=args.max_mesh_iterations)
    sol = api.solve(problem, transcription=args.transcription, solver=args.solver,
                    solver_options=dict(args.option or []), verbose=not args.quiet, **mesh)
    sys.stdout.flush()
    print()
    if sol.mesh_history:
        print(mesh_table(sol))
        print()
    print(sol.summary())
    if sol.success:
        print(f"verify         {sol.verify().summary()}")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        from .plotting import plot_solution

        sol.save(out / f"{args.problem}.npz")
        plot_solution(sol, out / f"{args.problem}.png")
        print(f"wrote {out / (args.problem + '.npz')} and {out / (args.problem + '.png')}")
    if args.plot:
        if not sol.mesh_history:
            print("--plot shows a refinement: give --tolerance too", file=sys.stderr)
        else:
            from .plotting import plot_refinement

            path = Path(args.out or ".") / f"{args.problem}-refinement.png"
            plot_refinement(sol, path)
            print(f"wrote {path}")
    return 0 if sol.success else 1


def mesh_table(sol) -> str:
    """One line per mesh of a refinement."""
    lines = [f"{'mesh':>4s} {'points':>7s} {'max error':>10s} {'mean error':>10s} {'objective':>18s} "
             f"{'iter':>5s} {'time (s)':>9s} {'switches':>8s}"]
    for i, r in enumerate(sol.mesh_history, 1):
        lines.append(f"{i:4d} {r.size:7d} {r.max_error:10.2e} {r.mean_error:10.2e} {r.objective:18.12g} "
                     f"{r.iterations:5d} {r.wall_time:9.3f} {r.switches:8d}")
    return "\n".join(lines)


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    return reproduce(out=args.out, nodes=args.nodes, field_radius=args.field_radius, refine=args.refine,
                     solver=args.solver, solver_options=dict(args.option or []), verbose=not args.quiet)


def cmd_compare(args) -> int:
    from .compare import main_args

    return main_args(args)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="octrans", description="Optimal control by direct transcription.")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="registered transcriptions, solvers and problems")
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("solve", help="solve a registered problem")
    p.add_argument("problem")
    p.add_argument("--transcription", "-t", default="hermite-simpson")
    p.add_argument("--nodes", "-n", type=int, default=None)
    p.add_argument("--segments", type=int, default=None)
    p.add_argument("--degree", type=int, default=None)
    p.add_argument("--solver", "-s", default="ipopt")
    p.add_argument("--option", "-O", type=_param, action="append", help="solver option NAME=VALUE")
    p.add_argument("--param", "-p", type=_param, action="append", help="problem parameter NAME=VALUE")
    p.add_argument("--out", "-o", default=None, help="folder for the solution file and a figure")
    p.add_argument("--quiet", "-q", action="store_true", help="no line per iteration")
    p.add_argument("--tolerance", type=float, default=None,
                   help="refine the mesh until the relative error estimate is below this (e.g. 1e-6)")
    p.add_argument("--max-mesh-iterations", type=int, default=10, help="meshes a refinement may solve")
    p.add_argument("--plot", action="store_true",
                   help="with --tolerance: a figure of mesh density and error estimate per mesh")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("reproduce", help="the seed paper's four tether cases, table and figures")
    p.add_argument("--out", "-o", default="octrans-output/reproduce")
    p.add_argument("--nodes", "-n", type=int, default=400)
    p.add_argument("--field-radius", default="orbit", choices=["orbit", "initial", "initial-position"],
                   help="dipole field at the orbit radius (default), frozen at a0, or at the initial position's radius")
    p.add_argument("--quiet", "-q", action="store_true", help="no solver line per iteration")
    p.add_argument("--refine", type=int, nargs="*", default=None,
                   help="also solve on these node counts to show the discretisation error (e.g. 800 1600)")
    p.add_argument("--solver", default="ipopt")
    p.add_argument("--option", "-O", type=_param, action="append", help="solver option NAME=VALUE")
    p.set_defaults(func=cmd_reproduce)
    p = sub.add_parser("compare", help="schemes x solvers x meshes on a problem, against a reference")
    p.add_argument("problem")
    p.add_argument("--transcriptions", default="trapezoidal,hermite-simpson,lgr")
    p.add_argument("--solvers", default="ipopt")
    p.add_argument("--nodes", default="10,20,40,80", help="comma-separated node counts")
    p.add_argument("--degree", type=int, default=8, help="degree of the pseudospectral segments")
    p.add_argument("--param", "-p", type=_param, action="append", help="problem parameter NAME=VALUE")
    p.add_argument("--jobs", "-j", type=int, default=1, help="cases in parallel processes")
    p.add_argument("--reference-nodes", type=int, default=None)
    p.add_argument("--out", "-o", default="octrans-output/compare")
    p.set_defaults(func=cmd_compare)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except OctransError as exc:
        print(f"octrans: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
