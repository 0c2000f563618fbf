"""The monolithic reference: the same blocks' equations as one ODE, solved by a stiff solver.

Each block contributes its continuous form (x0, f, g). The assembled right-hand side
evaluates the outputs g in execution order (direct-feedthrough sources first), gathers every
input from them and stacks the derivatives f. scipy's implicit solvers (Radau by default)
integrate it with tight tolerances, so the co-simulation's coupling error — zero-order hold
of inputs over a communication step — can always be measured against it.
"""

from __future__ import annotations

import time as _time

import numpy as np
from scipy.integrate import solve_ivp

from .diagram import Diagram
from .errors import UserError
from .results import Result


class _Assembled:
    def __init__(self, diagram: Diagram):
        self.names = list(diagram.order)
        index = {n: i for i, n in enumerate(self.names)}
        blocks = [diagram.nodes[n].block for n in self.names]
        self.forms = []
        for n, b in zip(self.names, blocks):
            form = b.continuous()
            if form is None:
                raise UserError(f"node {n!r} ({diagram.nodes[n].type}) has no continuous form; "
                                "the reference solver cannot run this diagram")
            self.forms.append(form)
        self.sizes = [len(np.atleast_1d(f.x0)) if np.size(f.x0) else 0 for f in self.forms]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)
        self.x0 = np.concatenate([np.asarray(f.x0, float).ravel() for f in self.forms] + [np.zeros(0)])
        self.inputs = [np.array([float(v.start) for v in b.inputs]) for b in blocks]
        for i, n in enumerate(self.names):
            for k, v in diagram.nodes[n].constant_inputs.items():
                self.inputs[i][blocks[i].input_index(k)] = v
        self.gathers = [[] for _ in blocks]
        for c in diagram.connections:
            d, s = index[c.dst], index[c.src]
            self.gathers[d].append((blocks[d].input_index(c.dst_port), s, blocks[s].output_index(c.src_port)))
        self.n_out = [len(b.outputs) for b in blocks]
        self.blocks = blocks

    def outputs(self, t, x):
        ys = [None] * len(self.forms)
        for i, form in enumerate(self.forms):
            u = self.inputs[i]
            for ii, s, oi in self.gathers[i]:
                if ys[s] is not None:
                    u[ii] = ys[s][oi]
            xi = x[self.offsets[i]:self.offsets[i + 1]]
            ys[i] = np.asarray(form.g(t, xi, u), float) if self.n_out[i] else np.zeros(0)
        # inputs from blocks later in the order (no direct feedthrough): gather again
        for i in range(len(self.forms)):
            u = self.inputs[i]
            for ii, s, oi in self.gathers[i]:
                u[ii] = ys[s][oi]
        return ys

    def rhs(self, t, x):
        self.outputs(t, x)
        dx = np.empty_like(x)
        for i, form in enumerate(self.forms):
            a, b = self.offsets[i], self.offsets[i + 1]
            if b > a:
                dx[a:b] = form.f(t, x[a:b], self.inputs[i])
        return dx


def simulate_reference(diagram: Diagram, stop: float | None = None, method: str = "Radau",
                       rtol: float = 1e-8, atol: float = 1e-12, max_step: float | None = None,
                       output_interval: float | None = None) -> Result:
    """Solve the diagram as one ODE; the result has the same rows and signals as simulate()."""
    exp = diagram.experiment
    t0 = exp.start
    t1 = float(stop) if stop is not None else exp.stop
    dt = output_interval or exp.output_interval or exp.step
    n = int(round((t1 - t0) / dt))
    t_eval = t0 + dt * np.arange(n + 1)
    t_eval[-1] = min(t_eval[-1], t1)
    asm = _Assembled(diagram)
    wall0 = _time.perf_counter()
    if asm.x0.size:
        sol = solve_ivp(asm.rhs, (t0, t1), asm.x0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                        max_step=max_step or np.inf)
        if not sol.success:
            raise UserError(f"reference solver failed: {sol.message}")
        states = sol.y.T
    else:
        states = np.zeros((len(t_eval), 0))
    record = list(diagram.record)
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
    units = {s: diagram.port_unit(s) for s in record}
    meta = {"steps": len(t_eval) - 1, "stop": t1, "method": method, "rtol": rtol, "atol": atol,
            "wall_s": _time.perf_counter() - wall0, "status": "ok", "reference": True,
            "diagram": str(diagram.path)}
    return Result(t_eval, {s: data[:, j].copy() for j, s in enumerate(record)}, units, meta)
