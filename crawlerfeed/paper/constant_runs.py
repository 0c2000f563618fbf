"""Constant-feed runs judged by the envelope criterion (crawlerfeed.paper.creep), one per speed,
from rest or from steady sliding, in a process pool or in this process.

From rest: the command starts at t = 0 with the table standing. From steady sliding: the feed
first runs at a speed known to slide smoothly (`from_speed`, above the boundary) for HOLD s,
then comes down to the judged speed V along a smooth step (3τ² − 2τ³) of DESCENT s, slow
against the stick-slip cycle (≈ 1 Hz), so that the drive arrives at V on (or very near) its
steady sliding state; the criterion judges the run from the end of the descent on. This needs
a feed_profile command (parameters from_speed, switch_time, switch_duration).

Every run loads the diagram itself from its path and overrides (nothing is pickled but names
and numbers), sets the speed parameter, runs the analyses' engine (crawlerfeed.compiled
default_engine) and, while the envelope is undecided, runs again twice as long, up to
`extensions` times, after which the envelope's trend decides.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import Executor
from typing import Any, Mapping, Sequence

from ..errors import UserError
from .signals import FEED_SPEED as DEFAULT_PARAM, TABLE_VELOCITY as DEFAULT_SIGNAL

OUTPUT_INTERVAL = 2e-4  # s: 17 samples per period of the 295 Hz chain mode
EXTENSIONS = 3  # an undecided run is repeated up to 3 times, twice as long each time
REST, SLIDING = "rest", "sliding"
HOLD, DESCENT = 4.0, 4.0  # s: at from_speed (the start-up settles in ≈ 2-2.6 s there), then down to V
SLIDING_PARAMS = ("from_speed", "switch_time", "switch_duration")


def has_port(diagram, signal: str) -> bool:
    node, _, port = signal.partition(".")
    if node not in diagram.nodes:
        return False
    blk = diagram.nodes[node].block
    return port in [v.name for v in list(blk.outputs) + list(blk.inputs)]


def can_start_sliding(diagram, param: str) -> bool:
    """The speed parameter's node is a command that can come down from another speed."""
    node = diagram.nodes.get(param.split(".", 1)[0])
    return node is not None and all(p in [v.name for v in node.block.PARAMETERS] for p in SLIDING_PARAMS)


def run_constant_feed(path: str, overrides: Mapping[str, Any], param: str, speed: float,
                      signal: str = DEFAULT_SIGNAL, stop: float | None = None,
                      output_interval: float | None = OUTPUT_INTERVAL, extensions: int = EXTENSIONS,
                      start: str = REST, from_speed: float | None = None, prefix: float | None = None) -> dict:
    """One run at commanded `speed` [m/s] (module docstring); `stop` is the judged length [s]
    (default: the diagram's stop time). The metrics of crawlerfeed.paper.creep as a dict, with
    'status', 'engine', 'start' and 'wall_s'. Top-level (picklable) for a process pool.

    `prefix` (< stop): also the dict the run of length `prefix` gives, under 'prefix_run', from
    this run's first `prefix` seconds (a run's first steps do not depend on its stop time): its
    own metrics when they decide, else this run's (what it would have extended to), or None when
    neither decides."""
    from .creep import constant_feed_arrays
    from ..diagram import load_diagram
    from ..compiled import SimulationError, default_engine, simulate

    over = dict(overrides)
    over[param] = float(speed)
    t0 = 0.0
    if start == SLIDING:
        node = param.split(".", 1)[0]
        t0 = HOLD + DESCENT
        over.update({f"{node}.from_speed": float(from_speed), f"{node}.switch_time": HOLD,
                     f"{node}.switch_duration": DESCENT})
    diagram = load_diagram(path, over)
    if not has_port(diagram, signal):
        raise UserError(f"{path}: signal {signal!r} is not a port of the diagram")
    if start == SLIDING and not can_start_sliding(diagram, param):
        raise UserError(f"{path}: node of {param!r} cannot start from sliding (needs {', '.join(SLIDING_PARAMS)})")
    engine = default_engine()
    wall0 = time.perf_counter()
    length = float(stop) if stop is not None else diagram.experiment.stop
    for k in range(extensions + 1):
        try:
            result = simulate(diagram, stop=t0 + length, output_interval=output_interval, record=[signal],
                              engine=engine)
        except SimulationError as exc:
            return {"speed": float(speed), "ripple": math.inf, "creeping": True, "reason": "failed",
                    "status": "failed", "message": str(exc), "start": start, "engine": engine,
                    "wall_s": time.perf_counter() - wall0}
        t, v = result.time, result[signal]
        m = t >= t0 - 1e-9
        metrics = constant_feed_arrays(t[m] - t0, v[m], speed, final=k == extensions)
        if k == 0 and prefix is not None:
            head = m & (t <= t0 + prefix + 1e-9)
            first = constant_feed_arrays(t[head] - t0, v[head], speed, final=extensions == 0)
        if metrics.creeping is not None:
            break
        length *= 2.0
    d = metrics.as_dict()
    d.update(status="ok", start=start, engine=result.meta.get("engine", engine), wall_s=time.perf_counter() - wall0)
    if prefix is not None:
        if first.creeping is not None:
            d["prefix_run"] = dict(first.as_dict(), status="ok", start=start, engine=d["engine"], wall_s=d["wall_s"])
        elif k == 0 and extensions >= 2:   # the shorter run would have been extended to this one
            d["prefix_run"] = dict(d)
        else:
            d["prefix_run"] = None
    return d


class DiagramEvaluator:
    """Runs for a diagram file: ``at(stop, start, from_speed)`` is an evaluate(speeds) for the
    bisection. One simulation per speed, in a process pool when jobs > 1 (or when an executor is
    given), in this process otherwise; a run already made (same speed, length and start) is
    reused, since it is deterministic."""

    def __init__(self, path: str, overrides: Mapping[str, Any] | None = None, param: str = DEFAULT_PARAM,
                 signal: str = DEFAULT_SIGNAL, stop: float | None = None,
                 output_interval: float | None = OUTPUT_INTERVAL, jobs: int | None = None,
                 executor: Executor | None = None):
        self.path, self.overrides, self.param = str(path), dict(overrides or {}), param
        self.signal, self.stop, self.output_interval = signal, stop, output_interval
        self.jobs = jobs or os.cpu_count() or 1
        self.executor, self._own = executor, False
        self.cache: dict[tuple, dict] = {}

    def __enter__(self):
        if self.executor is None and self.jobs > 1:
            from ..executors import make_executor

            self.executor, self._own = make_executor(self.jobs), True
        return self

    def __exit__(self, *exc):
        if self._own and self.executor is not None:
            self.executor.shutdown(cancel_futures=True)
            self.executor, self._own = None, False

    def submit(self, fn, *args, **kw):
        """fn(*args) in the pool (a future), or None without one."""
        return self.executor.submit(fn, *args, **kw) if self.executor is not None else None

    def runs(self, stop: float | None, start: str = REST) -> list[dict]:
        """The runs made at length `stop` from `start`, in evaluation order."""
        return [r for (_, s, st, _), r in self.cache.items() if s == stop and st == start]

    def at(self, stop: float | None = None, start: str = REST, from_speed: float | None = None):
        def evaluate(speeds: Sequence[float]) -> list[dict]:
            keys = [(float(v), stop, start, from_speed) for v in speeds]
            todo = [k for k in dict.fromkeys(keys) if k not in self.cache]
            self.cache.update(zip(todo, self._runs([k[0] for k in todo], stop, start, from_speed)))
            return [self.cache[k] for k in keys]
        return evaluate

    def prefetch(self, speeds: Sequence[float], stop: float, prefix: float) -> None:
        """Runs from rest at `speeds` of length `stop` that also give the runs of length `prefix`
        (run_constant_feed's `prefix`): a search that will ask for both (the doubling check)
        makes each simulation once. A shorter run its longer one cannot tell is left to be made."""
        todo = [float(v) for v in speeds if (float(v), stop, REST, None) not in self.cache]
        for v, d in zip(todo, self._runs(todo, stop, REST, None, prefix)):
            short = d.pop("prefix_run", None)
            self.cache[(v, stop, REST, None)] = d
            if short is not None:
                self.cache.setdefault((v, prefix, REST, None), short)

    def _runs(self, speeds, stop, start, from_speed, prefix=None) -> list[dict]:
        """run_constant_feed at each speed, in the pool when there is one, in order."""
        args = [(self.path, self.overrides, self.param, v, self.signal, stop, self.output_interval, EXTENSIONS,
                 start, from_speed, prefix) for v in speeds]
        if self.executor is None:
            return [run_constant_feed(*a) for a in args]
        return [f.result() for f in [self.executor.submit(run_constant_feed, *a) for a in args]]

    def __call__(self, speeds: Sequence[float]) -> list[dict]:
        return self.at(self.stop)(speeds)


def check_diagram(path: str, overrides: Mapping[str, Any], param: str, signal: str) -> None:
    """Fail early (in this process, with the diagram's own error messages) on a bad setup."""
    from ..diagram import load_diagram

    diagram = load_diagram(path, overrides)
    if "." not in param:
        raise UserError(f"--param {param!r}: expected node.parameter")
    node, pname = param.split(".", 1)
    if node not in diagram.nodes:
        raise UserError(f"--param {param!r}: no node {node!r} in {path}")
    if pname not in [v.name for v in diagram.nodes[node].block.PARAMETERS]:
        raise UserError(f"--param {param!r}: node {node!r} has no parameter {pname!r}")
    if not has_port(diagram, signal):
        raise UserError(f"--signal {signal!r}: not a port of {path}")
