"""The run kernel: the one time loop every way of stepping runs under.

A run is a Strategy (strategies.py: how one step, or a chunk of them, is taken) driven by
``run(strategy)``, which owns the contract every strategy shares:

- initialise the blocks at t0 (a failure: "initialisation failed at t = ...", no rows);
- record the row at t0 and then every ``record_every`` steps (time first, the recorded
  signals, then the strategy's own columns such as bond energies);
- check every output for NaN/Inf after every step (the strategy does it in its loop and
  returns at the first bad step): the run stops naming the first non-finite output in
  execution order and the time, with the (finite) rows before it kept;
- a step that raises stops the run as "step failed in node 'x' between t = a s and t = b s"
  with the rows so far; an internal error (anything but BlockError, UserError, arithmetic and
  value errors) is not disguised;
- a block's StopRun (an FMU's terminate request) ends the run normally: status "stopped",
  its rows kept, meta["reason"] says why;
- SIGINT/SIGTERM (crawlerfeed.interrupts) stop it as SimulationInterrupted with the rows so far;
- progress on stderr, the result's meta (steps, stop, step, master, wall time, status,
  diagram, plus the strategy's meta), and every block terminated at the end (after a
  failure quietly, so that a second error does not hide the first).
"""

from __future__ import annotations

import sys
import time as _time

import numpy as np

from .. import result_stream
from ..block import BlockError, StopRun
from ..errors import UserError
from ..interrupts import as_interrupted
from ..results import Result
from . import signals

FAILURES = (BlockError, UserError, ArithmeticError, ValueError)   # a step's failure, not a bug


class SimulationError(UserError):
    """The run stopped early; `result` holds the rows recorded before it stopped."""

    def __init__(self, message: str, result: Result):
        super().__init__(message)
        self.result = result


class SimulationInterrupted(SimulationError):
    """SIGINT or SIGTERM stopped the run (`interrupt`); `result` holds the rows so far."""

    def __init__(self, message: str, result: Result, interrupt):
        super().__init__(message, result)
        self.interrupt = interrupt


class StepFailed(Exception):
    """What a strategy's ``advance`` raises when the step from base step `k` raised `error`
    (a StopRun included): the kernel decides what it means."""

    def __init__(self, k: int, error: BaseException):
        super().__init__(k, error)
        self.k, self.error = k, error


class Rows:
    """The rows a run records (time first), and the Result they make at any point.

    A Python strategy appends one tuple a row (``append``); a strategy with ``bulk = True``
    hands over whole blocks of rows as a 2-D float array (``block``), kept as they are and
    joined once when the Result is made (no Python object per value). With a result file
    being written as the run goes (crawlerfeed.result_stream) each block goes to it as well,
    a Python strategy's rows as one block per chunk."""

    def __init__(self, strategy):
        self.strategy = strategy
        self.rows: list[tuple] = []      # rows since the last block
        self.append = self.rows.append
        self.blocks: list[np.ndarray] = []
        self._in_blocks = 0
        extra = strategy.columns()
        diagram = strategy.diagram
        self.names = list(strategy.record) + list(extra)
        self.units = {s: diagram.port_unit(s) for s in strategy.record} | dict(extra)
        self.wall0 = _time.perf_counter()
        self.extra: dict = {}  # why a block ended the run early and normally (StopRun)
        self.sink = result_stream.take()
        if self.sink is not None:
            exp = strategy.exp
            self.sink.open(self.names, self.units, exp.steps // exp.record_every + 1)

    def block(self, data: np.ndarray) -> None:
        """Add the rows of `data` (n × (1 + columns), time first) after those so far."""
        if len(data) == 0:
            return
        self._flush()
        self.blocks.append(data)
        self._in_blocks += len(data)
        if self.sink is not None:
            self.sink.push(data)

    def _flush(self) -> None:
        if self.rows:
            self.blocks.append(np.array(self.rows, dtype=float).reshape(len(self.rows), len(self.names) + 1))
            self._in_blocks += len(self.rows)
            self.rows.clear()
            if self.sink is not None:
                self.sink.push(self.blocks[-1])

    def __len__(self) -> int:
        return self._in_blocks + len(self.rows)

    def last_step(self) -> int:
        """The base step of the last row recorded (how far a run that stopped early got)."""
        exp = self.strategy.exp
        return int(round((self.last_time() - exp.start) / exp.step)) if len(self) else 0

    def last_time(self) -> float:
        if self.rows:
            return self.rows[-1][0]
        return float(self.blocks[-1][-1, 0]) if self.blocks else self.strategy.exp.start

    def result(self, k: int, status: str) -> Result:
        s, exp = self.strategy, self.strategy.exp
        self._flush()
        width = len(self.names) + 1
        # one transposed copy: each column contiguous, the signals views of it
        cols = np.empty((width, len(self)))
        at = 0
        for b in self.blocks:
            cols[:, at:at + len(b)] = b.T
            at += len(b)
        meta = {"steps": k, "stop": exp.start + k * exp.step, "step": exp.step, "master": exp.master,
                "wall_s": _time.perf_counter() - self.wall0, "status": status, "diagram": str(s.diagram.path),
                **s.meta(), **self.extra}
        result = Result(cols[0], {n: cols[j + 1] for j, n in enumerate(self.names)}, self.units, meta)
        if self.sink is not None:
            self.sink.made(result)
        return result


def run(strategy, progress: bool = False, chunk: int = 5000) -> Result:
    """Run `strategy` from the experiment's start to its stop under the kernel's contract."""
    exp = strategy.exp
    t0 = exp.start
    rows = Rows(strategy)
    for block in getattr(strategy, "blocks", ()):  # blocks that adapt to the run's length (FMU model exchange)
        span = getattr(block, "run_span", None)
        if span is not None:
            span(t0, exp.stop)
    try:
        strategy.initialize(t0)
    except FAILURES as exc:
        strategy.terminate(quiet=True)
        raise SimulationError(f"initialisation failed at t = {t0:g} s: {exc}", rows.result(0, "failed")) from None
    bad = strategy.first_non_finite()
    if bad is not None:
        strategy.terminate(quiet=True)
        raise SimulationError(f"non-finite value {bad} at t = {t0:g} s (after initialisation); no rows are kept",
                              rows.result(0, "non-finite"))
    rows.append((t0,) + tuple(strategy.row()))
    if rows.sink is not None:   # blocks of a few thousand steps: the file's tail is short
        chunk = min(chunk, result_stream.STEPS)
    finished, interrupted, culprit = False, None, None
    try:
        k, bad = _advance(strategy, rows, progress, max(int(chunk), 1))
        finished = not bad
        if bad:
            culprit = strategy.first_non_finite()   # before terminate releases what it reads
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM through crawlerfeed.interrupts
        interrupted = as_interrupted(exc)
    finally:
        strategy.terminate(quiet=not finished)
    n, last = len(rows), rows.last_time()
    if interrupted is not None:
        raise SimulationInterrupted(f"interrupted by {interrupted.name} at t = {last:.6g} s; the {n} rows so far "
                                    "are kept", rows.result(rows.last_step(), "interrupted"), interrupted)
    if bad:
        raise SimulationError(f"non-finite value {culprit} at t = {strategy.time_of(k):.6g} s; "
                              f"the {n} rows to t = {last:.6g} s are kept", rows.result(k, "non-finite"))
    return rows.result(k, "stopped" if rows.extra else "ok")


def _advance(strategy, rows: Rows, progress: bool, chunk: int) -> tuple[int, bool]:
    """Advance in chunks of `chunk` base steps: (steps done, non-finite?)."""
    steps = strategy.exp.steps
    bar = progress_bar(steps, progress)
    k, bad = 0, False
    rec = rows.block if getattr(strategy, "bulk", False) else rows.append
    try:
        while k < steps and not bad:
            k_before = k
            try:
                k, bad = strategy.advance(k, min(steps, k + chunk), rec)
            except StepFailed as failed:
                if isinstance(failed.error, StopRun):  # a normal end asked for by a block
                    k, rows.extra["reason"] = strategy.step_of(failed.error.t), str(failed.error)
                    break
                raise _step_error(strategy, rows, failed) from None
            if rows.sink is not None:
                rows._flush()        # a Python strategy's rows of the chunk to the file
            if bar is not None:
                bar.update(k - k_before)
    finally:
        if bar is not None:
            bar.close()
    return k, bad


def _step_error(strategy, rows: Rows, failed: StepFailed) -> BaseException:
    exc = failed.error
    if not isinstance(exc, FAILURES):
        return exc                       # a bug, not a failed step: shown as one
    who = getattr(exc, "node", None) or signals.failing_block(exc.__traceback__)
    where = f" in node {who!r}" if who else ""
    a, b = strategy.span_of(failed.k)
    return SimulationError(f"step failed{where} between t = {a:.6g} s and t = {b:.6g} s; the {len(rows)} rows "
                           f"to t = {rows.last_time():.6g} s are kept: {exc}", rows.result(rows.last_step(), "failed"))


def progress_bar(steps: int, enabled: bool):
    """A tqdm bar on stderr over `steps`, shown only when the run lasts longer than 2 s."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=steps, unit="step", unit_scale=True, delay=2.0, file=sys.stderr,
                desc="simulating", leave=False, dynamic_ncols=True)
