"""Where independent simulations run: in this process, on a local process pool, or on a Dask
distributed cluster. One constructor for every analysis that runs many diagrams (sweeps,
critical-speed bisections, reproduce):

    with make_executor(jobs, scheduler) as ex:
        futures = [ex.submit(fn, *args) for args in tasks]

Each is a `concurrent.futures.Executor`; `ex.slots` is how many tasks run at once (the pool's
workers, or the cluster's worker threads). The tasks must be top-level functions of picklable
arguments; their results do not depend on where they ran (each loads its diagram itself).

Every task runs with the BLAS thread pools limited to one thread (`single_threaded`): the
parallelism is across tasks, and BLAS threads on top of busy workers oversubscribe the cores
(2 pool workers each running 2 OpenBLAS threads on 2 cores were 2.5x slower than one process
in series); it also makes a task's arithmetic the same on every executor.
"""

from __future__ import annotations

import os
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from .errors import UserError


def single_threaded(fn, args, kwargs):
    """fn(*args, **kwargs) with one BLAS/OpenMP thread (top-level: it travels to the workers;
    the process's controller is crawlerfeed.blas's, scanned once, not a task)."""
    from .blas import controller

    with controller().limit(limits=1):
        return fn(*args, **kwargs)


class SerialExecutor(Executor):
    """Runs each task at submit time, in this process (jobs = 1: easy to debug and profile)."""

    slots = 1
    where = "serial"

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(single_threaded(fn, args, kwargs))
        except BaseException as exc:  # delivered through the future, as a pool would
            if isinstance(exc, KeyboardInterrupt):
                raise
            future.set_exception(exc)
        return future


class PoolExecutor(ProcessPoolExecutor):
    """A process pool of `jobs` workers that cancels what is still queued when it is shut
    down after an error or Ctrl-C."""

    where = "pool"

    def __init__(self, jobs: int):
        super().__init__(max_workers=jobs)
        self.slots = jobs

    @property
    def forks(self) -> bool:
        """Whether the workers are forked from this process (started at the first submit):
        then what this process loaded before is theirs without loading it again."""
        return self._mp_context.get_start_method() == "fork"

    def submit(self, fn, /, *args, **kwargs) -> Future:
        return super().submit(single_threaded, fn, args, kwargs)

    def __exit__(self, exc_type, exc, tb):
        self.shutdown(wait=True, cancel_futures=exc_type is not None)
        return False


class DaskExecutor(Executor):
    """Tasks on a Dask distributed cluster through `distributed.Client.get_executor`; the
    client is closed at shutdown (the cluster itself stays up)."""

    where = "dask"

    def __init__(self, address: str, timeout: float = 20.0):
        address = scheduler_address(address)
        try:
            from distributed import Client
        except ImportError:
            raise UserError("--scheduler needs Dask distributed: pip install 'crawlerfeed[dask]'") from None
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(f"--scheduler {address}: cannot connect to a Dask scheduler ({exc})") from None
        self.address = address
        self._executor = self.client.get_executor(pure=False)

    @property
    def slots(self) -> int:
        """The cluster's worker threads now (workers may join or leave during a study)."""
        workers = self.client.scheduler_info().get("workers", {})
        return max(1, sum(w.get("nthreads", 1) for w in workers.values()))

    def submit(self, fn, /, *args, **kwargs) -> Future:
        return self._executor.submit(single_threaded, fn, args, kwargs)

    def share(self, obj):
        """`obj` sent to the cluster once (a Future that tasks take as an argument: it goes to one
        worker, the others fetch it from there when their first task needs it)."""
        return self.client.scatter(obj, broadcast=False, hash=False)

    def warm(self, fn) -> None:
        """fn() once on every worker now (imports a fresh worker needs), not waited for."""
        self._warming = [self.client.submit(fn, workers=[address], allow_other_workers=False, pure=False)
                         for address in self.client.scheduler_info().get("workers", {})]   # kept: not cancelled

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self.client.status == "closed":
            return
        self._executor.shutdown(wait=wait and not cancel_futures)  # wait=False cancels what is left
        self.client.close()

    def __exit__(self, exc_type, exc, tb):
        self.shutdown(wait=True, cancel_futures=exc_type is not None)
        return False


_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def scheduler_address(text: str) -> str:
    """A Dask scheduler address, SCHEME://HOST:PORT (tcp, tls, ws, wss, ucx, inproc) or
    HOST:PORT (tcp), checked before any connection is tried: a wrong one is refused at once."""
    import re

    address = str(text).strip()
    m = re.fullmatch(r"(?:([a-z]+)://)?(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+)(?::(\d{1,5}))?/?", address)
    ok = m is not None and (m.group(1) or "tcp") in _SCHEMES and (m.group(3) is not None or m.group(1) == "inproc")
    if ok and m.group(3) is not None:
        ok = 1 <= int(m.group(3)) <= 65535
    if not ok:
        raise UserError(f"--scheduler {text!r}: expected a Dask scheduler address SCHEME://HOST:PORT, e.g. "
                        f"tcp://scheduler-host:8786 (schemes {', '.join(_SCHEMES)})")
    return address


def default_jobs() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def make_executor(jobs: int | None = None, scheduler: str | None = None) -> Executor:
    """A Dask executor when `scheduler` (e.g. 'tcp://scheduler-host:8786') is given, else a process
    pool of `jobs` workers (default: the cores), or the serial executor for jobs = 1."""
    if scheduler is not None:
        return DaskExecutor(scheduler)
    jobs = default_jobs() if jobs is None else int(jobs)
    if jobs < 1:
        raise UserError(f"--jobs must be at least 1, got {jobs}")
    return SerialExecutor() if jobs == 1 else PoolExecutor(jobs)
