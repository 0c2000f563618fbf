"""The coupled network a strategy steps: blocks in execution order, links, rates, histories.

A link is one connection ``src.port -> dst.input`` with its extrapolation order; a node's
rate m is its step in base steps (a node of rate m steps at k = 0, m, 2m, ... over m h). The
history holds every node's outputs at its last communication points (time in base steps),
so that a held input is the mean over the consumer's step of the polynomial through them
(extrapolation.py). Across rates with ``rate_transition: hold`` the order is 0: the consumer
holds the latest published value (a sample-and-hold, as a digital controller sees it).

Rollback (``save``/``restore``) captures every block's state (the protocol's get/set state,
FMI get/setFMUstate) and the histories. ``pack``/``unpack`` read and write all block states
and history values as one vector; only linear surrogate blocks support them (stability.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..block import Block, BlockError
from ..errors import UserError
from ..diagram.coupling import Coupling
from .extrapolation import History, weights


@dataclass
class Link:
    index: int            # position in the diagram's connections
    src: int
    port: int             # source output index
    dst: int
    input: int            # destination input index
    order: int
    text: str


class Network:
    def __init__(self, diagram, coupling: Coupling, h: float):
        self.names = list(diagram.order)
        index = {n: i for i, n in enumerate(self.names)}
        self.blocks: list[Block] = [diagram.nodes[n].block for n in self.names]
        self.h = h
        self.rates = [coupling.rate(n, h) for n in self.names]
        self.hyperperiod = math.lcm(*self.rates) if self.rates else 1
        self.links: list[Link] = []
        for j, c in enumerate(diagram.connections):
            s, d = index[c.src], index[c.dst]
            order = coupling.order(c.dst, c.dst_port)
            if self.rates[s] != self.rates[d] and coupling.rate_transition == "hold":
                order = 0
            self.links.append(Link(j, s, self.blocks[s].output_index(c.src_port), d,
                                   self.blocks[d].input_index(c.dst_port), order, str(c)))
        self.into = [[L for L in self.links if L.dst == i] for i in range(len(self.blocks))]
        self.constants = [[(b.input_index(k), v) for k, v in diagram.nodes[n].constant_inputs.items()]
                          for n, b in zip(self.names, self.blocks)]
        self.feedthrough = [any(deps for deps in b.feedthrough().values()) for b in self.blocks]
        self.max_order = max([L.order for L in self.links], default=0)
        self.history = History(len(self.blocks), 3)   # three values: order 2 and the predictors
        self.held = [0.0] * len(self.links)          # the value each link held over its last step

    def check_steps(self, steps: int) -> None:
        """Refuse a run whose base steps are not a whole number of the nodes' common period."""
        if steps % self.hyperperiod:
            raise UserError(f"the run's {steps} steps are not a whole number of the nodes' common period "
                            f"({self.hyperperiod} base steps)")

    # -- values ----------------------------------------------------------------------------
    def held_value(self, L: Link, k: int) -> float:
        """Input of link L over its consumer's step from base step k."""
        if L.order == 0:
            v = self.blocks[L.src].y[L.port]
        else:
            v = self.history.mean(L.src, L.port, L.order, k, k + self.rates[L.dst])
        self.held[L.index] = v
        return v

    def point_value(self, L: Link, time: int) -> float:
        if L.order == 0:
            return self.blocks[L.src].y[L.port]
        return self.history.mean(L.src, L.port, L.order, time, time)

    def guessed_mean(self, L: Link, k: int, guess: float) -> float:
        """Held input of a link whose source has not stepped, given its guessed value at k + 1
        (iterative coupling): the mean over [k, k + 1] of the polynomial through the guess and
        the source's history."""
        if L.order == 0:
            v = guess
        else:
            pts = [(k + 1, guess)] + [(T, y[L.port]) for T, y in self.history.entries[L.src][:L.order]]
            w = weights(tuple(float(T - k) for T, _ in pts), 0.0, 1.0)
            v = sum(wj * yj for wj, (_, yj) in zip(w, pts))
        self.held[L.index] = v
        return v

    # -- life cycle --------------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        """Constants, then inputs gathered and outputs computed at t0 (as the plain master)."""
        for b, consts in zip(self.blocks, self.constants):
            for ii, v in consts:
                b.u[ii] = v
        for _ in range(2):
            for i, b in enumerate(self.blocks):
                for L in self.into[i]:
                    b.u[L.input] = self.blocks[L.src].y[L.port]
                b.initialize(t0) if _ == 0 else b.compute_outputs(t0)
        for i, b in enumerate(self.blocks):
            self.history.push(i, 0, b.y)
        for L in self.links:
            self.held[L.index] = self.blocks[L.src].y[L.port]

    def save(self):
        return [b.get_state() for b in self.blocks], self.history.snapshot()

    def restore(self, saved) -> None:
        states, hist = saved
        for b, s in zip(self.blocks, states):
            b.set_state(s)
        self.history.restore(hist)

    def check_rollback(self, t0: float, user: str = "the iterative coupling") -> None:
        """Refuse blocks that cannot roll back (naming the node and what needs it, `user`):
        get_state must succeed, and a step repeated from a restored state must give the
        same outputs."""
        for name, b in zip(self.names, self.blocks):
            try:
                s = b.get_state()
                b.do_step(t0, self.h)
                first = list(b.y)
                b.set_state(s)
                b.do_step(t0, self.h)
                again = list(b.y)
                b.set_state(s)
            except (BlockError, UserError, NotImplementedError) as exc:
                raise UserError(f"node {name!r} cannot roll back a step, so {user} cannot use it: {exc}") from None
            if any(not (a == c or abs(a - c) <= 1e-12 * max(abs(a), abs(c))) for a, c in zip(first, again)):
                raise UserError(f"node {name!r} ({type(b).__name__}) does not restore its state exactly "
                                f"(a repeated step gives other outputs), so {user} cannot use it")
