"""Where a sweep's tasks run: in this process, in local processes, or on Dask distributed.

All three are ``concurrent.futures`` executors, so the sweep's loop is one piece of code:
:class:`InlineExecutor` (one task at a time, here), ``ProcessPoolExecutor`` (``jobs=N``) and
the executor of a ``distributed.Client`` (``Client.get_executor``) — on a cluster at
``scheduler=ADDRESS``, or on a ``LocalCluster`` of N worker processes (``dask="local:N"``).

Each worker solves with one BLAS/OpenMP thread: parallel solves on threaded BLAS
oversubscribe the cores (distributed's nannies set the same variables by default, see its
``distributed.nanny.pre-spawn-environ`` setting).
"""
from __future__ import annotations

import contextlib
import os
import socket
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context

from ..errors import DefinitionError, OctransError

#: one thread per worker for every threading runtime numpy, scipy and CasADi may load
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                     "VECLIB_MAXIMUM_THREADS": "1", "NUMEXPR_NUM_THREADS": "1"}
#: seconds to wait for a Dask scheduler before saying it cannot be reached (the issue asks for
#: a clear error within 10 s; the TCP probe and the client's handshake share this budget)
CONNECT_TIMEOUT = 8.0
#: the TCP probe's part of :data:`CONNECT_TIMEOUT`
PROBE_SHARE = 0.5
#: characters of the client's exception kept in the error message
MESSAGE_CHARS = 200
#: times Dask re-runs a task whose worker died, before it gives the cell up (distributed's
#: ``allowed-failures`` is 3 by default; a task's own exceptions are rows, so these are deaths)
TASK_RETRIES = 2


class SweepError(OctransError, RuntimeError):
    """A sweep could not start: no Dask, an unreachable scheduler, a bad ``dask=`` value."""


class InlineExecutor(Executor):
    """Runs each task when submitted, in this process (``jobs=1``: tracebacks stay readable)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            future.set_exception(exc)
        return future


@dataclass
class Backend:
    """An executor, how many tasks it runs at once, and what to close when done."""

    executor: Executor
    slots: int
    description: str
    closer: contextlib.ExitStack

    def close(self) -> None:
        self.closer.close()


def _distributed():
    try:
        import distributed
    except ImportError:
        raise SweepError("running a sweep on Dask needs dask and distributed: pip install -e \".[distributed]\" "
                         "(or pip install \"dask[distributed]\")") from None
    return distributed


def _parse_local(dask: str) -> int:
    kind, _, count = dask.partition(":")
    if kind != "local" or not count.isdigit() or int(count) < 1:
        raise DefinitionError(f"dask= takes 'local:N' (a LocalCluster of N worker processes), got {dask!r}; "
                              "for a running cluster give scheduler='tcp://HOST:8786'")
    return int(count)


@contextlib.contextmanager
def _environment(values: dict[str, str]):
    """``values`` set in this process's environment while the block runs, then restored."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def local_processes(jobs: int) -> Backend:
    """``jobs`` spawned processes, each started with one BLAS thread.

    The pool starts its processes as tasks arrive, so the single-thread environment stays set
    in this process (whose own BLAS is loaded already) for the pool's lifetime.  Spawned, not
    forked: a script that calls a parallel sweep needs the ``if __name__ == "__main__":`` guard.
    """
    if jobs == 1:
        return Backend(InlineExecutor(), 1, "this process", contextlib.ExitStack())
    with contextlib.ExitStack() as stack:
        stack.enter_context(_environment(SINGLE_THREAD_ENV))
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn"))
        stack.callback(pool.shutdown, wait=False, cancel_futures=True)
        return Backend(pool, jobs, f"{jobs} local processes", stack.pop_all())


def _unreachable(scheduler: str, why: str) -> SweepError:
    return SweepError(f"could not reach the Dask scheduler at {scheduler!r} ({why}); is it running, and is the "
                      "address tcp://HOST:PORT?")


def _probe(scheduler: str, timeout: float) -> None:
    """Open and close a TCP connection to a ``tcp://HOST:PORT`` scheduler: refused at once, or
    timed out, rather than inside the client."""
    address = scheduler.removeprefix("tcp://")
    host, _, port = address.rpartition(":")
    if "://" in address or not port.isdigit():
        return  # another protocol (tls://, ucx://, ...): left to distributed
    try:
        socket.create_connection((host.strip("[]") or "localhost", int(port)), timeout=timeout).close()
    except OSError as exc:
        raise _unreachable(scheduler, f"{type(exc).__name__}: {exc}") from None


def _connect(distributed, scheduler: str):
    """A client of the scheduler, the probe and the handshake within :data:`CONNECT_TIMEOUT` in all."""
    deadline = time.monotonic() + CONNECT_TIMEOUT
    _probe(scheduler, CONNECT_TIMEOUT * PROBE_SHARE)
    try:
        return distributed.Client(scheduler, timeout=max(deadline - time.monotonic(), 1.0), set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - whatever answered there is not a Dask scheduler we can use
        raise _unreachable(scheduler, f"{type(exc).__name__}: {str(exc)[:MESSAGE_CHARS]}") from None


def dask_cluster(*, dask: str | None = None, scheduler: str | None = None) -> Backend:
    """A ``LocalCluster`` (``dask="local:N"``) or the cluster at ``scheduler``."""
    distributed = _distributed()
    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            client = _connect(distributed, scheduler)
            description = f"Dask cluster at {scheduler}"
        else:
            n = _parse_local(dask)
            cluster = stack.enter_context(distributed.LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", env=SINGLE_THREAD_ENV))
            client = distributed.Client(cluster, set_as_default=False)
            description = f"Dask LocalCluster of {n} workers"
        stack.callback(client.close)
        slots = max(1, sum(client.nthreads().values()))
        executor = client.get_executor(retries=TASK_RETRIES, pure=False)
        return Backend(executor, slots, description, stack.pop_all())


def backend(*, jobs: int = 1, dask: str | None = None, scheduler: str | None = None) -> Backend:
    """The executor a sweep asked for (module docstring)."""
    if dask is not None and scheduler is not None:
        raise DefinitionError("give dask='local:N' or scheduler=ADDRESS, not both")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise DefinitionError(f"jobs must be a positive integer, got {jobs!r}")
    if dask is None and scheduler is None:
        return local_processes(jobs)
    if dask is not None:
        _parse_local(dask)
    return dask_cluster(dask=dask, scheduler=scheduler)
