"""One BLAS thread around the engine's small dense linear algebra.

The matrices the engine factorises while it loads and plans a diagram (the screw chain's
modes, expm of a block's augmented matrix, the derived parameter sets) are at most a few
hundred rows. OpenBLAS's default of one thread per core only makes the threads contend on a
shared or loaded machine: the dual drive's modal set-up took 3.2 s with the default threads
at a load of 12 on 2 cores, 0.03 s with one (benchmarks/bench_startup.py).

    with one_thread():
        ...   # numpy / scipy linear algebra

The controller (threadpoolctl's scan of the loaded libraries) is built once per process;
libraries loaded later (scipy's own OpenBLAS) are found by a new scan when they appear.

A process forked inside the block (an isolated FMU's worker, a forked pool) leaves the limit
at one thread after it: OpenBLAS stops its thread pool at a fork, and restoring the threads
starts it again, whose threads then spin about 0.1 s on the cores the child needs (an
isolated FMU's step 1.90x fmpy's with the restore, 1.19x without: benchmarks/bench_isolation.py).
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from typing import Iterator

_controller = None
_seen: frozenset = frozenset()
_forks = 0   # processes forked from this one


def _count_fork() -> None:
    global _forks
    _forks += 1


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=_count_fork)


def controller():
    """This process's threadpoolctl controller, scanned again only when a new BLAS may have
    been loaded (numpy or scipy.linalg imported since the last scan; a scan costs 2-5 ms)."""
    global _controller, _seen
    from threadpoolctl import ThreadpoolController

    key = frozenset(m for m in ("numpy", "scipy.linalg") if m in sys.modules)
    if _controller is None or key != _seen:
        _controller, _seen = ThreadpoolController(), key
    return _controller


@contextmanager
def one_thread() -> Iterator[None]:
    """BLAS limited to one thread inside the block (the previous limits restored after, unless
    a process was forked inside it: see the module's docstring); nested uses are free."""
    limiter = controller().limit(limits=1, user_api="blas")
    forks = _forks
    try:
        yield
    finally:
        if _forks == forks:
            limiter.restore_original_limits()
