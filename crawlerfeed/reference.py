"""The monolithic reference: the same blocks' equations as one ODE, solved by a stiff solver.

Each block contributes its continuous form (x0, f, g). The assembled right-hand side
evaluates the outputs g in execution order (direct-feedthrough sources first), gathers every
input from them and stacks the derivatives f. scipy's implicit solvers (Radau by default)
integrate it with tight tolerances, so the co-simulation's coupling error — zero-order hold
of inputs over a communication step — can always be measured against it.

Jacobian: the implicit solvers need df/dx of the whole ODE, assembled from each block's own
derivatives through the wiring (crawlerfeed.linear.assembly, shared with the linearisation).
Only the Newton iteration uses it; the solution's accuracy is set by rtol/atol.

BLAS threads are limited to one during the solve: the matrices are small (~100 states), and
on a machine whose cores are busy, threaded LU factorisations of that size ran ~20x slower.
"""

from __future__ import annotations

import sys
import time as _time

import numpy as np
from threadpoolctl import threadpool_limits

from .diagram import Diagram, Spec, prepare
from .errors import UserError
from .linear.assembly import Assembled
from .results import Result


IMPLICIT = ("Radau", "BDF", "LSODA")
_Assembled = Assembled  # the name this module had for it


def simulate_reference(model: Spec | Diagram, stop: float | None = None, method: str = "Radau",
                       rtol: float = 1e-8, atol: float = 1e-12, max_step: float | None = None,
                       output_interval: float | None = None, record=None, progress: bool = False,
                       max_wall: float | None = None) -> Result:
    """Solve the diagram as one ODE; the result has the same rows and signals as simulate().
    With `progress`, a bar on stderr follows the solver's time and tells the time left
    (shown once the solve has lasted two seconds, and redrawn every second even while the
    solver's time stands still, as on a stiff loop). `max_wall` [s]: stop the solve after
    that much wall time with a SimulationError holding the rows solved so far."""
    from .master import SimulationError

    for name, tol in (("rtol", rtol), ("atol", atol)):
        if not (isinstance(tol, (int, float)) and 0 < tol < 1):
            raise UserError(f"--{name} {tol!r}: expected a tolerance between 0 and 1, e.g. 1e-8")
    if max_wall is not None and not (max_wall > 0 and np.isfinite(max_wall)):
        raise UserError(f"--max-wall {max_wall!r}: expected a positive, finite number of seconds")
    diagram, record, exp = prepare(model, record, stop=stop, output_interval=output_interval)
    t0, t1 = exp.start, exp.stop
    dt = exp.output_interval or exp.step
    n = int(round((t1 - t0) / dt))
    t_eval = t0 + dt * np.arange(n + 1)
    t_eval[-1] = min(t_eval[-1], t1)
    asm = Assembled(diagram)
    wall0 = _time.perf_counter()
    stats, status, why = {}, "ok", None
    if asm.x0.size:
        extra = {"jac": asm.jac} if method in IMPLICIT else {}
        watch = _Watch(t0, t1, method, progress, wall0, max_wall)
        try:
            with threadpool_limits(limits=1, user_api="blas"):
                states, stats = _solve(watch.wrap(asm.rhs), asm.x0, t_eval, t1, method, watch,
                                       rtol=rtol, atol=atol, max_step=max_step or np.inf, **extra)
        except _WallLimit as stopped:
            states, stats, status = stopped.states, stopped.stats, "failed"
            why = (f"--reference stopped at the wall-time limit of {max_wall:g} s, at t = {stopped.t:.6g} s of "
                   f"{t1:g} s (the solver's step was {stopped.h:.3g} s: a stiff loop; loosen --rtol/--atol or "
                   "raise --max-wall)")
        finally:
            watch.close(done=status == "ok")
    else:
        states = np.zeros((len(t_eval), 0))
    t_rows = t_eval[:len(states)]
    data = _recorded(asm, record, t_rows, states)
    units = {s: diagram.port_unit(s) for s in record}
    meta = {"steps": max(len(t_rows) - 1, 0), "stop": float(t_rows[-1]) if len(t_rows) else t0, "method": method,
            "rtol": rtol, "atol": atol, "wall_s": _time.perf_counter() - wall0, "status": status, "reference": True,
            "diagram": str(diagram.path), **stats}
    result = Result(t_rows, {s: data[:, j].copy() for j, s in enumerate(record)}, units, meta)
    if why:
        raise SimulationError(why, result)
    return result


class _WallLimit(Exception):
    """The solve ran out of wall time: the rows solved so far (states) and where it stood."""

    def __init__(self, t: float, h: float):
        self.t, self.h, self.states, self.stats = t, h, None, {}


def _solve(rhs, x0, t_eval, t1: float, method, watch, **options):
    """solve_ivp's loop (the same steps and interpolated rows), step by step so that the
    watch sees each one: (states at t_eval, solver counts). SolverError -> UserError."""
    import scipy.integrate

    rows: list[np.ndarray] = []
    k, solver = 0, None

    def counts():
        if solver is None:
            return {}
        return {"nfev": int(solver.nfev), "njev": int(solver.njev), "nlu": int(solver.nlu)}

    try:  # the limit can strike in the solver's set-up too (its first step size calls rhs)
        solver = getattr(scipy.integrate, method)(rhs, t_eval[0], x0, t1, **options)
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise UserError(f"reference solver failed: {message}")
            hi = int(np.searchsorted(t_eval, solver.t, side="right"))
            if hi > k:
                rows.append(solver.dense_output()(t_eval[k:hi]).T)
                k = hi
            watch.stepped(solver.t, solver.step_size)
    except _WallLimit as stopped:
        stopped.states = np.vstack(rows) if rows else np.zeros((0, len(x0)))
        stopped.stats = counts()
        raise
    return np.vstack(rows), counts()


class _Watch:
    """The solve's progress bar (over simulated time) and its wall-time limit, advanced from
    the solver's steps and the right-hand side's calls."""

    def __init__(self, t0: float, t1: float, method: str, progress: bool, wall0: float, max_wall: float | None):
        self.t0, self.done, self.wall0, self.max_wall = t0, 0.0, wall0, max_wall
        self.t, self.h, self.drawn = t0, 0.0, wall0
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=t1 - t0, unit="s", delay=2.0, file=sys.stderr, leave=False, dynamic_ncols=True,
                            desc=f"reference ({method})", bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                            "t = {n:.3g} of {total:.3g} s [{elapsed} so far, about {remaining} left]{postfix}")

    def wrap(self, rhs):
        def tracked(t, x):
            self.tick()
            return rhs(t, x)

        return tracked

    def stepped(self, t: float, h: float | None) -> None:
        self.t, self.h = t, h or 0.0
        if self.bar is not None and t - self.t0 > self.done:
            self.bar.update(t - self.t0 - self.done)
            self.done = t - self.t0
        self.tick()

    def tick(self) -> None:
        """Wall-time limit; a redraw every second (the elapsed time moves on a stiff solve)."""
        now = _time.perf_counter()
        if self.max_wall is not None and now - self.wall0 > self.max_wall:
            raise _WallLimit(self.t, self.h)
        if self.bar is not None and now - self.drawn >= 1.0 and now - self.wall0 >= 2.0:
            self.drawn = now
            self.bar.set_postfix_str(f"solver step {self.h:.2g} s", refresh=False)
            self.bar.refresh()

    def close(self, done: bool = False):
        if self.bar is None:
            return
        if done and self.bar.total > self.done:  # the last stages fall short of the end time
            self.bar.update(self.bar.total - self.done)
        self.bar.close()


def _recorded(asm: Assembled, record: list[str], t_eval, states) -> np.ndarray:
    """The recorded signals at the solution's rows: outputs from g, inputs as gathered."""
    where = []
    for s in record:
        node, port = s.split(".", 1)
        i = asm.names.index(node)
        outs = [v.name for v in asm.blocks[i].outputs]
        where.append((i, True, outs.index(port)) if port in outs
                     else (i, False, [v.name for v in asm.blocks[i].inputs].index(port)))
    data = np.empty((len(t_eval), len(record)))
    for r, (t, x) in enumerate(zip(t_eval, states)):
        ys = asm.outputs(t, x)
        for j, (i, is_out, k) in enumerate(where):
            data[r, j] = ys[i][k] if is_out else asm.inputs[i][k]
    return data
