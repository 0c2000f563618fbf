"""How an FMU instance is stepped, one class per FMI interface (chosen once, in FMUBlock).

Each interface is a small object over the block (its instance ``inst``, its PortIO ``io``,
its u and y) with the same four calls: ``start(t0)`` after exitInitializationMode,
``outputs(t)`` (direct feedthrough: inputs in, outputs out), ``step(t, h)`` (advance to
t + h; returns the time of a terminate request or None), and ``state()``/``restore(s)``
for rollback.

- ``CoSimulation``: the FMU's doStep (FMI 3 without event mode), as one foreign call where
  possible (fmu_io.FastStep);
- ``ModelExchangeRun``: fmu_me integrates the FMU's ODE with its events; continuous inputs
  in Continuous-Time Mode, changed discrete inputs in Event Mode;
- ``ScheduledExecution``: the model partitions of the input clocks due in the step are
  activated (fmu_clocks), after the inputs are set.
"""

from __future__ import annotations

from .fmu_io import FastStep
from .fmu_me import ModelExchange


class _Interface:
    """What the interfaces share: instantiation by the `cs` flag, no extra state."""

    name = kind_attr = ""
    cs = False
    has_states = False   # continuous states and derivatives an ODE solver or a linearisation can read

    @classmethod
    def instantiate(cls, inst, name: str, token: str, resources, logging: bool) -> None:
        inst.instantiate(name, cls.cs, token, resources, logging)

    def __init__(self, block):
        self.b = block

    def start(self, t0: float) -> float | None:
        return None

    def outputs(self, t: float) -> bool:
        self.b._io.push(self.b.u, t)
        return False

    def state(self) -> dict:
        return {}

    def restore(self, s: dict) -> None:
        pass


class CoSimulation(_Interface):
    name, kind_attr, cs = "co_simulation", "coSimulation", True

    def __init__(self, block):
        super().__init__(block)
        self.fast = FastStep.make(block._inst, block._io, not block.can_state)

    def step(self, t: float, h: float) -> float | None:
        b = self.b
        if self.fast is not None:
            term, last = self.fast.step(b.u, b.y, t, h)
        else:
            b._io.push(b.u, t)
            term, last = b._inst.do_step(t, h, not b.can_state)
            if not term or last >= t + h - 1e-9 * max(1.0, abs(t + h)):
                b._io.pull(b.y, t)
        return last if term else None


class ModelExchangeRun(_Interface):
    name, kind_attr = "model_exchange", "modelExchange"
    has_states = True

    def __init__(self, block):
        super().__init__(block)
        self.me: ModelExchange | None = None
        self._held = None

    def start(self, t0: float) -> float | None:
        b = self.b
        nx, nz = b._inst.counts() if b.major == 3 else (b.md.numberOfContinuousStates, b.md.numberOfEventIndicators)
        self.me = ModelExchange(b._inst, nx, nz, b.me_options, b._who, not b.can_state, b.span)
        self._held = None
        return self.me.start(t0)

    def _inputs(self, t: float) -> bool:
        """Continuous inputs in Continuous-Time Mode; changed discrete inputs in Event Mode.
        True when the FMU asked to terminate at that event."""
        b, io = self.b, self.b._io
        b._inst.set_time(t)
        held = [b.u[i] for g in io.continuous for i in g.index]
        if held != self._held:
            self._held = held
            self.me.inputs_changed()
        io.push(b.u, t, io.continuous)
        if io.discrete_changed(b.u):
            return self.me.in_event_mode(t, lambda: io.push(b.u, t, io.discrete)) is not None
        return False

    def outputs(self, t: float) -> bool:
        return self._inputs(t)

    def step(self, t: float, h: float) -> float | None:
        if self._inputs(t):
            return t
        t_stop = self.me.advance(t, t + h, h)
        self.b._io.pull(self.b.y, t)
        return t_stop

    def state(self) -> dict:
        return {"me": self.me.state()}

    def restore(self, s: dict) -> None:
        self.me.restore(s["me"])


class ScheduledExecution(_Interface):
    name, kind_attr = "scheduled_execution", "scheduledExecution"

    @classmethod
    def instantiate(cls, inst, name: str, token: str, resources, logging: bool) -> None:
        inst.instantiate(name, False, token, resources, logging, scheduled=True)

    def __init__(self, block):
        from .fmu_clocks import Schedule, read_clocks

        super().__init__(block)
        self.schedule = Schedule(read_clocks(block.path), block.clock_ticks, block._who)
        names = [p.name for p in block.desc.outputs]
        self._clock_index = [names.index(c.name) if c.name in names else None for c in self.schedule.outputs]

    def _run(self, t: float, t_end: float, first: bool) -> None:
        b = self.b
        b._io.push(b.u, t)
        ticked = self.schedule.run(b._inst, b._t0, t, t_end, first)
        b._io.pull(b.y, t_end)
        for i, tick in zip(self._clock_index, ticked):
            if i is not None:
                b.y[i] = 1.0 if tick else 0.0

    def start(self, t0: float) -> float | None:
        self._run(t0, t0, True)  # the ticks at the start time
        return None

    def step(self, t: float, h: float) -> float | None:
        self._run(t, t + h, False)
        return None

    def state(self) -> dict:
        return {"pending": list(self.schedule.pending)}

    def restore(self, s: dict) -> None:
        self.schedule.pending = list(s["pending"])


INTERFACES = {c.name: c for c in (CoSimulation, ModelExchangeRun, ScheduledExecution)}
