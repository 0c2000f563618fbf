"""The ways of stepping a diagram under the kernel, registered by name, and the one place
where a run's strategy is chosen.

A strategy is a class with the interface of :class:`Strategy`, registered with
``@register("name")``; ``choose(coupling, step)`` picks the one a run's coupling options ask
for. Built in: ``plain`` (the generated Gauss-Seidel/Jacobi loop, plain.py), ``explicit``
(extrapolated inputs, node rates, power bonds: coupled.py), ``iterative`` (strong coupling
with rollback: coupled.py), ``adaptive`` (communication steps chosen by an error or energy
estimate: adaptive.py). The compiled engine's whole-C loop is one more strategy
(fmus/compiled_engine.CompiledWhole), built by that engine's entry point rather than chosen
by name here.
"""

from __future__ import annotations

from . import signals

REGISTRY: dict[str, type] = {}


def register(name: str):
    """Class decorator: make the strategy available as `name`."""
    def add(cls):
        cls.name = name
        REGISTRY[name] = cls
        return cls
    return add


def get(name: str) -> type:
    """The strategy registered as `name` (the built-in ones register when crawlerfeed.run loads)."""
    return REGISTRY[name]


def choose(coupling, step: float) -> str:
    """The strategy a run with these coupling options takes at base step `step`."""
    if coupling.step_control != "none":
        return "adaptive"
    if coupling.algorithm == "iterative":
        return "iterative"
    return "plain" if coupling.is_plain(step) else "explicit"


class Strategy:
    """What the kernel asks of a way of stepping (the defaults suit a Python strategy).

    `diagram` is planned (its blocks are stepped), `exp` the run's experiment, `record` the
    signals of the result, `coupling` the run's coupling options."""

    name = "?"
    bulk = False   # True: advance's rec takes a block of rows (2-D array), not one tuple

    def __init__(self, diagram, exp, record: list[str], coupling):
        self.diagram, self.exp, self.record, self.coupling = diagram, exp, list(record), coupling
        self.names = list(diagram.order)
        self.blocks = [diagram.nodes[n].block for n in self.names]

    def columns(self) -> dict[str, str | None]:
        """Columns recorded after the signals ({name: unit}), e.g. bond energies."""
        return {}

    def initialize(self, t0: float) -> None:
        raise NotImplementedError

    def row(self) -> list[float]:
        """The values of a row now (recorded signals, then the columns), time excluded."""
        return [signals.reader(self.names, self.blocks, s)() for s in self.record]

    def advance(self, k: int, kend: int, rec) -> tuple[int, bool]:
        """Step from base step k towards kend, calling rec(row) with (time, *row()) at every
        k % record_every == 0 (with ``bulk``: rec(rows), a 2-D array of such rows); return
        (k reached, True if the outputs went non-finite in the last step taken). A step that
        raises: StepFailed(k of that step, the error)."""
        raise NotImplementedError

    def first_non_finite(self) -> str | None:
        return signals.first_non_finite(self.names, self.blocks)

    def time_of(self, k: int) -> float:
        return self.exp.start + k * self.exp.step

    def step_of(self, t: float) -> int:
        return int(round((t - self.exp.start) / self.exp.step))

    def span_of(self, k: int) -> tuple[float, float]:
        """The times of the step from base step k that failed."""
        return self.time_of(k), self.time_of(k + 1)

    def meta(self) -> dict:
        return {}

    def terminate(self, quiet: bool) -> None:
        """Terminate every block (releasing FMU instances); when `quiet`, a block that fails
        to terminate does not raise (the first error stays the one reported)."""
        for b in self.blocks:
            try:
                b.terminate()
            except Exception:
                if not quiet:
                    raise
