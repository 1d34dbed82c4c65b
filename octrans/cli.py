"""The ``octrans`` command line: ``list``, ``solve``, ``compare``, ``sweep``, and plugins' commands."""
from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

from . import api
from .errors import OctransError
from .refinement.loop import MeshRecord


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
    print(f"solving {args.problem} with {args.transcription}{f' {mesh}' if mesh else ''} and {args.solver} ...", flush=True)
    if args.tolerance is not None:
        mesh.update(tolerance=args.tolerance, max_mesh_iterations=args.max_mesh_iterations, max_nodes=args.max_nodes)
    if args.free_switches:
        mesh["free_switches"] = True
    compile_mode = {"auto": "auto", "on": True, "off": False, None: None}[args.compile]
    sol = api.solve(problem, transcription=args.transcription, solver=args.solver,
                    solver_options=dict(args.option or []), verbose=not args.quiet, compile=compile_mode, **mesh)
    sys.stdout.flush()
    print()
    if sol.stats.get("kernels_compiled") or sol.stats.get("kernels_from_cache"):
        print(f"kernels        {sol.stats['kernels_compiled']} compiled in {sol.stats['kernel_compile_time']:.1f} s, "
              f"{sol.stats['kernels_from_cache']} from the cache, {sol.stats['kernels_interpreted']} interpreted")
    if sol.mesh_history:
        print(mesh_table(sol))
        print()
    print(sol.summary())
    if sol.success:
        _print_verify(sol)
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


def _print_verify(sol) -> None:
    """``sol.verify()``'s summary, and after a failure what it means and what to run instead."""
    check = sol.verify()
    print(f"verify         {check.summary()}")
    if check.ok:
        return
    if not sol.mesh_history:
        print("               the solver's optimum is not a trajectory of the problem to that tolerance on this "
              "mesh: refine it (--tolerance 1e-6), or try another --transcription")
    else:
        print("               the refined mesh's error estimate did not see this: check the mesh table above, "
              "tighten --tolerance, or try another --transcription")


def mesh_table(sol) -> str:
    """One line per mesh of a refinement."""
    records = sol.mesh_history
    return "\n".join([MeshRecord.HEADING] + [r.line(i, last=i == len(records)) for i, r in enumerate(records, 1)])


def cmd_sweep(args) -> int:
    from .sweeps import parse_axis, sweep

    axes, fixed = {}, {}
    given = list(args.param or [])
    for flag in ("transcription", "solver", "nodes", "segments", "degree", "tolerance"):
        if getattr(args, flag) is not None:
            given.append(f"{flag}={getattr(args, flag)}")
    for text in given:
        name, values = parse_axis(text)
        if name in axes or name in fixed:
            raise OctransError(f"{name!r} is given twice")
        if len(values) == 1:
            fixed[name] = values[0]
        else:
            axes[name] = values
    if args.resume and args.restart:
        raise OctransError("--resume runs what is missing and --restart runs everything: give one of them")
    for flag in ("x", "y"):
        name = getattr(args, flag)
        if name is not None and name not in axes:
            raise OctransError(f"--{flag} {name!r} is not an axis of the sweep; "
                               f"its axes: {', '.join(axes) or '(none)'}")
    result = sweep(args.problem, axes, fixed=fixed, out=args.out, chain=args.chain, jobs=args.jobs, dask=args.dask,
                   scheduler=args.scheduler, time_limit=args.time_limit, verify=not args.no_verify,
                   restart=args.restart, progress=not args.quiet)
    print(result.table())
    print(f"wrote {Path(args.out) / 'results.csv'}, {Path(args.out) / 'results.md'} and the solutions")
    if args.plot:
        path = result.plot(Path(args.out) / "sweep.png", value=args.plot_value, x=args.x, y=args.y)
        print(f"wrote {path}")
    return 0 if not result.failed else 1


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
    p.add_argument("--max-nodes", type=int, default=api.MAX_NODES,
                   help=f"largest mesh a refinement may build (default {api.MAX_NODES})")
    p.add_argument("--free-switches", action="store_true",
                   help="with --tolerance and a local scheme: switch times as NLP variables")
    p.add_argument("--compile", choices=("auto", "on", "off"), default=None,
                   help="compile the derivative kernels to machine code (default: OCTRANS_COMPILE, else auto)")
    p.add_argument("--plot", action="store_true",
                   help="with --tolerance: a figure of mesh density and error estimate per mesh")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("compare", help="schemes x solvers x meshes on a problem, against a reference")
    p.add_argument("problem")
    p.add_argument("--transcriptions", default="trapezoidal,hermite-simpson,lgr")
    p.add_argument("--solvers", default="ipopt")
    p.add_argument("--nodes", default="10,20,40,80", help="comma-separated node counts")
    p.add_argument("--degree", type=int, default=8, help="degree of the pseudospectral segments")
    p.add_argument("--param", "-p", type=_param, action="append", help="problem parameter NAME=VALUE")
    p.add_argument("--jobs", "-j", type=int, default=1, help="cases in parallel processes")
    p.add_argument("--dask", default=None, metavar="local:N", help="run on a Dask LocalCluster of N workers")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on the Dask cluster at tcp://HOST:PORT")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    p.add_argument("--reference-nodes", type=int, default=None)
    p.add_argument("--tolerance", type=float, default=None,
                   help="refine each cell from --nodes until the error estimate is below this: work to an accuracy")
    p.add_argument("--out", "-o", default="octrans-output/compare")
    p.set_defaults(func=cmd_compare)
    _sweep_parser(sub)
    _plugin_commands(sub)
    return ap


def _plugin_commands(sub) -> None:
    """The ``octrans.commands`` entry points (e.g. the tether plugin's ``reproduce``)."""
    import warnings

    from . import registry

    for name in registry.available("command"):
        if name in sub.choices:
            warnings.warn(f"plugin command {name!r} clashes with octrans' own and is left out", RuntimeWarning,
                          stacklevel=2)
            continue
        command = registry.lookup("command", name)
        if not isinstance(command, registry.Command):
            warnings.warn(f"plugin command {name!r} is not an octrans.registry.Command and is left out",
                          RuntimeWarning, stacklevel=2)
            continue
        p = sub.add_parser(name, help=command.help)
        command.add_arguments(p)
        p.set_defaults(func=command.run)


def _sweep_parser(sub) -> None:
    p = sub.add_parser("sweep", help="a grid of solves over a problem's parameters, here or on Dask",
                       description="Solve PROBLEM on every combination of the values given. VALUES is A,B,C "
                                   "(Python literals, else strings) or START:STOP:COUNT (both ends included; "
                                   "append :log for geometric spacing). A single value is fixed for every cell.")
    p.add_argument("problem")
    p.add_argument("--param", "-p", action="append", metavar="NAME=VALUES",
                   help="a problem parameter and its values, e.g. current_max=3.0:4.0:11 or maneuver=boost,deboost")
    for flag, example in (("transcription", "hermite-simpson,lgr"), ("solver", "ipopt,sqp"), ("nodes", "50,100"),
                          ("segments", "5,10"), ("degree", "4:8:3"), ("tolerance", "1e-4:1e-8:3:log")):
        p.add_argument(f"--{flag}", default=None, metavar="VALUES", help=f"e.g. {example}")
    p.add_argument("--chain", default=None, metavar="NAME",
                   help="warm-start each solve from its neighbour along this axis (one task per line)")
    p.add_argument("--jobs", "-j", type=int, default=1, help="local processes (default 1: this process)")
    p.add_argument("--dask", default=None, metavar="local:N", help="run on a Dask LocalCluster of N workers")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on the Dask cluster at tcp://HOST:PORT")
    p.add_argument("--time-limit", type=float, default=None, help="seconds per solve")
    p.add_argument("--no-verify", action="store_true", help="skip sol.verify() (about as long as the solve)")
    p.add_argument("--out", "-o", default="octrans-output/sweep", help="results folder (re-running resumes it)")
    p.add_argument("--resume", action="store_true",
                   help="run only the cells not yet in --out (what a re-run always does; the flag says so)")
    p.add_argument("--restart", action="store_true", help="discard the rows already in --out and run every cell")
    p.add_argument("--plot", action="store_true", help="draw a value against the axes to OUT/sweep.png")
    p.add_argument("--plot-value", default=None, metavar="COLUMN",
                   help="the value drawn (default: the problem's first report value, else the objective)")
    p.add_argument("--x", default=None, help="the axis along x (default: the first numeric axis)")
    p.add_argument("--y", default=None, help="a second axis: a heat map over x and y")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except OctransError as exc:
        print(f"octrans: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
