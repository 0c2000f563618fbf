"""``linearize``: a diagram (file, Spec or planned Diagram) linearised at an operating point,
as a result with A, B, C, D, its modes, loop margins and a python-control export.

Operating point: ``steady=True`` (or a speed in m/s) the steady sliding state of the commanded
feed, the speed read from the parameter ``speed_parameter`` (default command.speed) unless
given; ``at=T`` the state at time T of the reference solution (T = the start: the initial
state). Loops: ``loop="node.port"`` names a connection by either end (the input port when an
output feeds several); the loop is broken there (crawlerfeed.linear.margins).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import UserError
from . import margins as _margins
from .assembly import Assembled
from ..blas import one_thread
from .model import LinearModel, linear_model
from .modes import modes
from .operating import at_time, steady as steady_point

SPEED_PARAMETER = "command.speed"


def planned(model, parameters=None, with_parameters=None):
    """A Diagram from a path, a Spec or a Diagram, with `parameters` {"node.param": value} set
    (on a Spec by `with_parameters(spec, parameters)`, crawlerfeed.api's, given by the caller)."""
    from ..diagram import Diagram, load_diagram, plan

    if isinstance(model, (str, Path)):
        return load_diagram(model, dict(parameters or {}))
    if isinstance(model, Diagram):
        if parameters:
            raise UserError("parameters can be set on a diagram file or a spec, not on a planned Diagram")
        return model
    if parameters:
        if with_parameters is None:
            raise UserError("setting parameters on a spec needs crawlerfeed.with_parameters (with_parameters=)")
        model = with_parameters(model, parameters)
    return plan(model)


def speed_of(diagram, parameter: str) -> float:
    """The value [SI] of the parameter "node.param" of the diagram."""
    node, _, name = parameter.partition(".")
    if node not in diagram.nodes or name not in getattr(diagram.nodes[node].block, "p", {}):
        raise UserError(f"the steady state needs the feed speed: no parameter {parameter!r} in "
                        f"{Path(diagram.path).name}; give the speed (steady=V) or the parameter holding it")
    return float(diagram.nodes[node].block.p[name])


def loop_ends(diagram, port: str) -> tuple[str, str]:
    """(source output, destination input) of the connection named by either end."""
    node, dot, name = port.partition(".")
    if not dot:
        raise UserError(f"expected a loop break point 'node.port', got {port!r}")
    into = [c for c in diagram.connections if (c.dst, c.dst_port) == (node, name)]
    out_of = [c for c in diagram.connections if (c.src, c.src_port) == (node, name)]
    found = into or out_of
    if not found:
        raise UserError(f"no connection at {port!r} to break the loop at (name a connected input port, "
                        "e.g. motorA.omega_fb)")
    if len(found) > 1:
        raise UserError(f"{port!r} feeds {len(found)} inputs ({', '.join(f'{c.dst}.{c.dst_port}' for c in found)}); "
                        "name the input port to break the loop at")
    c = found[0]
    return f"{c.src}.{c.src_port}", f"{c.dst}.{c.dst_port}"


class Linearization:
    """The linearised diagram: A, B, C, D (SI) with states/inputs/outputs by name, its modes,
    loop margins and python-control export. ``model`` is the LinearModel."""

    def __init__(self, diagram, asm: Assembled, model: LinearModel):
        self.diagram, self._asm, self.model = diagram, asm, model

    A = property(lambda self: self.model.A)
    B = property(lambda self: self.model.B)
    C = property(lambda self: self.model.C)
    D = property(lambda self: self.model.D)
    states = property(lambda self: self.model.states)
    inputs = property(lambda self: self.model.inputs)
    outputs = property(lambda self: self.model.outputs)

    @property
    def eigenvalues(self) -> np.ndarray:
        return self.model.eigenvalues()

    @property
    def modes(self) -> list[dict]:
        """Each mode: eigenvalue, growth rate, frequencies, damping ratio, the states taking part."""
        return modes(self.model.A, self.model.states)

    def loop(self, port: str, opened=()) -> LinearModel:
        """The open loop broken at the connection at `port`: input the break point, output the
        signal that fed it (L = -G). `opened`: further connections (by either end) held at
        their operating values, e.g. the position feedback for the bare velocity loop."""
        src, dst = loop_ends(self.diagram, port)
        held = [loop_ends(self.diagram, p)[1] for p in opened]
        return linear_model(self._asm, self.model.t, self.model.x, [dst], [src], cut=[dst, *held],
                            units=self.diagram.port_unit, point=self.model.point)

    def margins(self, loop: str, opened=(), omega=None) -> dict:
        """Gain and phase margins and crossover frequencies of the loop broken at `loop` (the
        connections `opened` held), and how many poles of that open loop are unstable (when
        any are, the margins alone do not tell stability: count encirclements, Nyquist)."""
        lm = self.loop(loop, opened)
        unstable = int((lm.eigenvalues().real > _margins.UNSTABLE).sum())
        return {"loop": loop, "opened": list(opened), "open_loop_unstable_poles": unstable,
                **_margins.margins(lm, omega)}

    def to_control(self, model: LinearModel | None = None):
        """A control.StateSpace (python-control, ``pip install crawlerfeed[control]``) of this
        linearisation or of `model` (e.g. ``self.loop(...)``), its signals named node:port
        (python-control reserves the dot)."""
        try:
            import control
        except ImportError:
            raise UserError("to_control needs python-control: pip install 'crawlerfeed[control]'") from None
        m = model or self.model
        def names(xs):
            return [x.replace(".", ":", 1) for x in xs] or None

        return control.ss(m.A, m.B, m.C, m.D, states=names(m.states), inputs=names(m.inputs),
                          outputs=names(m.outputs))

    def __repr__(self):
        m = self.model
        return (f"<Linearization of {Path(self.diagram.path).name} at {m.point}: {len(m.states)} states, "
                f"{len(m.inputs)} inputs, {len(m.outputs)} outputs>")


def linearize(model, *, at: float | None = None, steady=None, speed_parameter: str = SPEED_PARAMETER,
              inputs=(), outputs=(), parameters=None, with_parameters=None) -> Linearization:
    """Linearise a diagram (path, Spec or Diagram) at steady sliding (default; ``steady=V`` for
    a speed of its own) or at time ``at`` of the reference solution. inputs/outputs: "node.port";
    parameters: {"node.param": value} (on a Spec through `with_parameters`, see ``planned``).
    BLAS keeps one thread inside (crawlerfeed.blas): the matrices are ~100 states, and on 2
    loaded cores the default threads made the screw's products 55 ms a linearisation, not 2."""
    with one_thread():
        return _linearize(model, at, steady, speed_parameter, inputs, outputs, parameters, with_parameters)


def _linearize(model, at, steady, speed_parameter, inputs, outputs, parameters, with_parameters) -> Linearization:
    diagram = planned(model, parameters, with_parameters)
    asm = Assembled(diagram)
    if at is not None and steady is not None and steady is not False:
        raise UserError("choose one operating point: a time (--at) or steady sliding (--steady)")
    t0 = diagram.experiment.start
    if at is not None:
        x, t = at_time(asm, t0, float(at)), float(at)
        point = f"t = {t:g} s"
    else:
        V = speed_of(diagram, speed_parameter) if steady is None or steady is True else float(steady)
        x, t = steady_point(asm, V, t0), t0
        point = f"steady sliding at {V * 1e3:g} mm/s"
    return Linearization(diagram, asm, linear_model(asm, t, x, inputs, outputs, units=diagram.port_unit,
                                                    point=point))
