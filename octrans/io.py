"""Saving and loading solutions: ``.npz`` arrays (bit-exact) plus JSON metadata."""
from __future__ import annotations

import json
import platform
from pathlib import Path

import numpy as np

from .errors import SolutionFileError
from .status import Status

SCHEMA_VERSION = 1
_MAGIC = "octrans-solution"


def _versions() -> dict[str, str]:
    import casadi
    import scipy

    from . import __version__

    return {"octrans": __version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "casadi": casadi.__version__, "python": platform.python_version()}


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, (str, int, float, bool)) or obj is None:
        return obj
    return str(obj)


def save(solution, path) -> None:
    """Write ``solution`` to ``path`` (``.npz``; the suffix is added if missing)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    arrays = {"t": solution.t}
    for group in ("states", "controls", "costates"):
        for name, arr in getattr(solution, group).items():
            arrays[f"{group}/{name}"] = arr
    if solution.hamiltonian is not None:
        arrays["hamiltonian"] = solution.hamiltonian
    for name, arr in solution.dense.items():
        arrays[f"dense/{name}"] = arr
    meta = {
        "format": _MAGIC,
        "schema_version": SCHEMA_VERSION,
        "versions": _versions(),
        "problem": solution.problem_name,
        "transcription": solution.transcription,
        "success": solution.success,
        "status": solution.status.value,
        "message": solution.message,
        "objective": solution.objective,
        "sense": solution.sense,
        "parameters": solution.parameters,
        "state_names": list(solution.states),
        "control_names": list(solution.controls),
        "costate_names": list(solution.costates),
        "stats": _jsonable(solution.stats),
        "metadata": _jsonable(solution.metadata),
    }
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **arrays)


def load(path):
    """Read a solution written by :meth:`Solution.save`."""
    from .solution import Solution

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such solution file: {path}")
    try:
        data = np.load(path, allow_pickle=False)
        meta = json.loads(bytes(data["__meta__"]).decode("utf-8"))
    except Exception as exc:  # noqa: BLE001
        raise SolutionFileError(f"{path} is not an octrans solution file ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != _MAGIC:
        raise SolutionFileError(f"{path} is not an octrans solution file")
    version = meta.get("schema_version")
    if not isinstance(version, int) or version > SCHEMA_VERSION:
        raise SolutionFileError(
            f"{path} has solution schema version {version}; this octrans reads versions up to "
            f"{SCHEMA_VERSION}: upgrade octrans"
        )
    group = lambda g, names: {n: data[f"{g}/{n}"] for n in names}
    dense = {k.split("/", 1)[1]: data[k] for k in data.files if k.startswith("dense/")}
    return Solution(
        problem_name=meta["problem"], transcription=meta["transcription"], success=meta["success"],
        status=Status(meta["status"]), message=meta["message"], objective=meta["objective"],
        t=data["t"], states=group("states", meta["state_names"]), controls=group("controls", meta["control_names"]),
        parameters=meta["parameters"], costates=group("costates", meta["costate_names"]),
        hamiltonian=data["hamiltonian"] if "hamiltonian" in data.files else None,
        stats=meta["stats"], dense=dense, sense=meta["sense"],
        metadata={**meta["metadata"], "versions": meta["versions"], "schema_version": version},
    )
