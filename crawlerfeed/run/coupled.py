"""The coupling strategies: explicit (extrapolated inputs, node rates, power bonds) and
iterative (strong coupling with rollback), stepping crawlerfeed.coupling's network.

One step is a pass of the coupling algorithm (coupling/explicit.py, coupling/iterative.py)
followed by the bonds' energy update; after every step all outputs are tested for NaN/Inf,
and every ``record_every`` steps a row is recorded with the bond energies
(bonds.<name>.E_<A>, .E_<B>, .residual, in J) after the diagram's signals.
"""

from __future__ import annotations

import math

from ..coupling import ALGORITHMS
from ..coupling.energy import Energy
from ..coupling.network import Network
from . import signals
from .kernel import StepFailed
from .strategies import Strategy, register


class Coupled(Strategy):
    """A coupling algorithm `ALGORITHM` (a class with .step(k, t, h) and .iterations) over
    the diagram's network."""

    ALGORITHM: type = ALGORITHMS["plain"]

    def __init__(self, diagram, exp, record, coupling):
        super().__init__(diagram, exp, record, coupling)
        self.net = Network(diagram, coupling, exp.step)
        self.net.check_steps(exp.steps)
        self.algorithm = self.ALGORITHM(self.net, exp.master, coupling)
        self.energy = Energy(self.net, coupling.bonds)
        self.readers = [signals.reader(self.names, self.blocks, s) for s in self.record]

    def columns(self):
        return {s: "J" for s in self.energy.names()}

    def initialize(self, t0):
        self.net.initialize(t0)
        self.energy.start()

    def row(self):
        return [r() for r in self.readers] + self.energy.values()

    def advance(self, k, kend, rec):
        t0, h, every = self.exp.start, self.exp.step, self.exp.record_every
        step, update, row = self.algorithm.step, self.energy.update, self.row
        outputs = [b.y for b in self.blocks]
        isfinite = math.isfinite
        while k < kend:
            try:
                step(k, t0 + k * h, h)
            except Exception as exc:
                raise StepFailed(k, exc) from exc
            update(h)
            k += 1
            if not isfinite(sum(map(sum, outputs))):
                return k, True
            if k % every == 0:
                rec((t0 + k * h, *row()))
        return k, False

    def meta(self):
        c = self.coupling
        return {"coupling": c.algorithm, "extrapolation": c.extrapolation, "strategy": self.name,
                "iterations": self.algorithm.iterations, "bonds": self.energy.summary()}


@register("explicit")
class ExplicitStrategy(Coupled):
    ALGORITHM = ALGORITHMS["plain"]


@register("iterative")
class IterativeStrategy(Coupled):
    ALGORITHM = ALGORITHMS["iterative"]

    def initialize(self, t0):
        super().initialize(t0)
        self.net.check_rollback(t0)
