"""An FMU (FMI 2.0 or 3.0, co-simulation or model exchange) as a block of the diagram.

``FMUBlock(name, path, params, options)`` describes the FMU (fmu_archive), extracts it,
loads its binary and instantiates it (fmu_api), sets the parameters (fmu_params) and speaks
the block protocol: inputs u and outputs y in SI (fmu_io converts every numeric FMI type at
the edge), direct feedthrough from ModelStructure, get/set state through the FMU's own
get/setFMUState when it declares canGetAndSetFMUState.

How the instance is stepped is the interface's object (fmu_interfaces): co-simulation (the
FMU's doStep; FMI 3 instantiated with eventModeUsed = false, so in Step Mode right after
initialisation), model exchange (fmu_me integrates it with its events) or scheduled execution
(fmu_clocks activates the model partitions of its input clocks).

A terminate request of the FMU (fmi2Discard with fmi2Terminated, fmi3DoStep's
terminateSimulation, or from event handling) ends the run normally (block.StopRun): the step
that reached the request is kept when it completed, and the run ends at its end.

The instance is the one seam to the binary: ``_open`` makes an fmu_api.Fmi2/Fmi3 over the
extracted library, and everything else (PortIO, ModelExchange, get/set state) calls only its
methods. Running the FMU in a worker process (isolation, fmus/isolated.py) builds this block
there and serves the block protocol to a proxy.
"""

from __future__ import annotations

import ctypes
import os
import weakref
from pathlib import Path
from typing import Any, Mapping

from crawlerfeed.block import Block, BlockError, StopRun, Variable

from .fmu_api import Fmi2, Fmi3
from .fmu_archive import Extraction, describe_fmu
from .fmu_errors import FMICallError, FMUError, FMUFileError, FMUParameterError, FMUPlatformError  # noqa: F401
from .fmu_errors import FMUStepError, FMUVersionError  # noqa: F401 - the import's errors, from one place
from .fmu_interfaces import INTERFACES
from .fmu_io import PortIO
from .fmu_params import node_options, parameter_values
from .fmu_ports import start_value, start_values

# Binaries that corrupt the heap when the process exits normally with them loaded: PythonFMU
# (0.7) frees its interpreter state from a C++ static destructor and reads it again from its
# ELF destructor (a use after free, seen with fmpy alone as well). A process that loaded one
# ends with os._exit after flushing (crawlerfeed.cli.entry_point, tests/conftest.py).
_EXIT_HAZARDS: set[str] = set()
_KIND = {"Real": "real", "Float64": "real", "Float32": "real", "Boolean": "boolean", "String": "string"}


def loaded_unsafe_at_exit() -> list[str]:
    """The FMUs loaded in this process whose binaries are unsafe at a normal exit."""
    return sorted(_EXIT_HAZARDS)


def _declared(v, value) -> Variable:
    kind = "real_array" if v.shape else _KIND.get(v.type, "integer")
    bounds = {}
    if kind in ("real", "integer") and v.type != "Enumeration":
        for b in ("min", "max"):
            try:
                bounds[b] = float(getattr(v, b)) if getattr(v, b, None) not in (None, "") else None
            except (TypeError, ValueError):
                bounds[b] = None
    return Variable(v.name, "parameter", None, value, v.description or "", kind, (), v.variability != "fixed",
                    **bounds)


def _release(holder: dict) -> None:
    """Free the FMU states and the instance (not after fmiFatal), delete the extraction."""
    inst = holder.pop("inst", None)
    for s in holder.pop("states", set()):
        if inst is not None and not holder.get("fatal"):
            inst.free_state(s)
    if inst is not None and not holder.get("fatal"):
        inst.free_instance()
    ext = holder.pop("extraction", None)
    if ext is not None:
        ext.close()


class FMUBlock(Block):
    """An FMU as a block: y = the FMU's outputs after doStep(t, h) (or its ODE integrated
    over [t, t+h], or its clocks' partitions in (t, t+h]) with the inputs held. Ports, units,
    parameters and feedthrough from modelDescription.xml; the stepping from the interface's
    object (fmu_interfaces), chosen once here."""

    type_name = ""          # not a registry type: a diagram node names the file with `fmu:`
    description = "an FMU (FMI 2.0/3.0 co-simulation, model exchange or scheduled execution)"

    def __init__(self, name: str, path: str | os.PathLike, params: Mapping[str, Any] | None = None,
                 options: Mapping[str, Any] | None = None, *, logging: bool = False):
        self.path = Path(path)
        self._who = who = f"FMU node '{name}' ({self.path.name})"
        d = self.desc = describe_fmu(self.path)
        self.md, self.major = d.md, d.major
        self.interface, self.me_options, self.clock_ticks = node_options(options, d, who)
        self.span: float | None = None  # the run's stop - start (s), told by run_span
        self._given = parameter_values(params or {}, d, who)  # the values the node sets, in the FMU's units
        self._member = d.binary(self.interface)
        if str(d.md.generationTool or "").startswith("PythonFMU"):
            _EXIT_HAZARDS.add(str(self.path))
        self.not_ports, self.notes = dict(d.not_ports), list(d.notes)
        kind = getattr(d.md, INTERFACES[self.interface].kind_attr)
        self.can_state = bool(getattr(kind, "canGetAndSetFMUstate", False))
        self._logging, self._stop, self._state, self._t0 = logging, None, "closed", 0.0
        self._holder: dict = {}
        self._finalizer = weakref.finalize(self, _release, self._holder)
        super().__init__(name, params)  # p, the one range check, ports, u and y; then setup() opens it

    # -- the Block structure, from the model description ---------------------------------------
    @property
    def PARAMETERS(self) -> tuple[Variable, ...]:  # noqa: N802 - the Block declaration's name
        """The FMU's parameters as block Variables: start values, min and max in the FMU's
        units, so that Block's one range check (check_parameters) checks the node's values."""
        return tuple(_declared(v, self.p[k]) for k, v in self.desc.parameters.items() if k in self.p)

    def parameter_values(self, name: str, params: Mapping[str, Any] | None) -> dict[str, Any]:
        """Every parameter of the FMU: the node's value (converted) or the FMU's start value."""
        values = {k: start_values(v) if v.shape else start_value(v) for k, v in self.desc.parameters.items()}
        return {**{k: x for k, x in values.items() if x is not None}, **self._given}

    def declare_ports(self):
        return list(self.desc.ports["inputs"]), list(self.desc.ports["outputs"])

    def setup(self) -> None:
        self._open()

    # -- instance ------------------------------------------------------------------------------
    def _open(self) -> None:
        """Extract, load, instantiate, set the parameters."""
        ext = Extraction(self.path, self.name)
        self._holder["extraction"] = ext
        inst = (Fmi2 if self.major == 2 else Fmi3)(ext.file(self._member), self._who)
        self._inst, self._holder["inst"], self._holder["states"] = inst, inst, set()
        run = INTERFACES[self.interface]
        try:
            run.instantiate(inst, self.name, self.md.guid or "", ext.resources, self._logging)
            self._state = "instantiated"
            self._apply_parameters()
        except FMICallError as exc:
            raise FMUError(f"{self._who}: {exc}") from None
        self._io = PortIO(inst, self.desc.inputs, self.desc.outputs, self._who)
        self.stepping = run(self)

    def _apply_parameters(self) -> None:
        inst = self._inst
        for k, val in self._given.items():
            v = self.desc.parameters[k]
            items = val if isinstance(val, list) else [val]  # an array parameter: all its values
            vals = inst.array(v.type, len(items), [x.encode() if isinstance(x, str) else x for x in items])
            try:
                inst.set(v.type, (ctypes.c_uint32 * 1)(v.valueReference), 1, vals, len(items))
            except FMICallError as exc:
                raise FMUParameterError(f"{self._who}: setting parameter {k!r} = {val!r} failed: {exc}") from None

    def _failed(self, exc: FMICallError, t: float) -> FMUStepError:
        self._state = "failed"
        if exc.status >= 4:
            self._holder["fatal"] = True
        return exc.at(self._who, t)

    # -- life cycle ----------------------------------------------------------------------------
    def run_span(self, start: float, stop: float) -> None:
        """The run about to start goes from `start` to `stop` (s): model exchange bounds CVode's
        step by a fiftieth of it (fmu_me), as fmpy does."""
        self.span = stop - start if stop > start else None

    def initialize(self, t0: float) -> None:
        if self._state != "instantiated":  # a new run: a fresh instance
            self._close_instance()
            self._open()
        self._stop, self._t0 = None, t0
        inst = self._inst
        try:
            inst.enter_initialization_mode(t0)
            self._io.push(self.u, t0)
            inst.exit_initialization_mode()
            self._request_stop(self.stepping.start(t0), t0, t0)
            self._state = "initialized"
            self._io.pull(self.y, t0)
        except FMICallError as exc:
            raise FMUStepError(f"{self._who}: initialisation failed: {self._failed(exc, t0)}") from None

    def _request_stop(self, t_stop: float | None, t: float, t_end: float) -> None:
        """A terminate request at t_stop in the step [t, t_end]: a completed step ends the run
        at the next step, one cut short ends it now (at t)."""
        if t_stop is None:
            return
        self._stop = f"{self._who}: the FMU requested to terminate the simulation at t = {t_stop:.9g} s"
        if t_stop < t_end - 1e-9 * max(1.0, abs(t_end)):
            raise StopRun(self._stop + "; the run ends at the last completed step", t)

    def compute_outputs(self, t: float) -> None:
        if self._feed and self._stop is None:
            try:
                if self.stepping.outputs(t):  # a terminate request at an input event: do_step ends the run
                    self._stop = f"{self._who}: the FMU requested to terminate the simulation at t = {t:.9g} s"
                    return
                self._io.pull(self.y, t)
            except FMICallError as exc:
                raise self._failed(exc, t) from None

    @property
    def _feed(self) -> bool:
        return any(v.depends_on for v in self.outputs)

    def _step_size(self, t: float, h: float) -> float:
        """The communication step size passed to the FMU: h, unless t + h misses the master's
        next grid point t_k+1 = t0 + (k+1) h by a rounding; then t_k+1 - t_k (as fmpy passes it
        at every step), so that the FMU's own t + h_k is the master's next point bit for bit
        (FMI 3 §4.2.1). A missed point is what an FMU stepping internally while t < t_end
        (Roberts, Euler steps of 1e-6 s) turns into one internal step more or less; keeping h
        where it lands keeps FMUs that re-discretise on a changed step on their one step."""
        t0 = self._t0
        k = round((t - t0) / h)
        if t0 + k * h == t:
            end = t0 + (k + 1) * h
            if t + h != end:
                return end - t
        return h

    def do_step(self, t: float, h: float) -> None:
        if self._stop is not None:
            raise StopRun(self._stop, t)
        h = self._step_size(t, h)
        try:
            t_stop = self.stepping.step(t, h)
        except FMICallError as exc:
            raise self._failed(exc, t) from None
        if t_stop is not None and t_stop <= t:  # at the step's start (an input event)
            self._stop = f"{self._who}: the FMU requested to terminate the simulation at t = {t:.9g} s"
            raise StopRun(self._stop, t)
        self._request_stop(t_stop, t, t + h)

    # -- rollback ------------------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        if not self.can_state:
            raise BlockError(f"{self._who}: the FMU does not support getting and setting its state "
                             "(canGetAndSetFMUState is false)")
        ptr = self._inst.get_state()
        self._holder["states"].add(ptr)
        return {"fmu_state": ptr, "u": list(self.u), "y": list(self.y), "stop": self._stop, "run": self.stepping.state()}

    def set_state(self, state: Mapping[str, Any]) -> None:
        if not self.can_state:
            raise BlockError(f"{self._who}: the FMU does not support getting and setting its state")
        self._inst.set_state(state["fmu_state"])
        self.u[:], self.y[:], self._stop = state["u"], state["y"], state["stop"]
        self.stepping.restore(state["run"])
        self._state = "initialized"

    def terminate(self) -> None:
        """fmiTerminate (when the instance may take it), then free it and delete the files."""
        if self._state == "initialized":
            try:
                self._inst.terminate()
            except FMICallError:
                pass  # ending anyway; the run's own error (if any) is what the user needs
        self._close_instance()

    def _close_instance(self) -> None:
        _release(self._holder)
        self._state = "closed"

    def close(self) -> None:
        """Free the instance and delete the extracted files."""
        self._finalizer()
        self._state = "closed"

    def continuous(self):
        """Model exchange: the FMU's states and derivatives as an ODE (fmu_linear); a
        co-simulation FMU is refused there, naming the node."""
        from .fmu_linear import continuous_form

        return continuous_form(self, self._inst, self._io, self._state == "initialized", self._who)

    def missing_port_reason(self, name: str) -> str | None:
        """Why `name` is no port of this node although the FMU has such a variable, or None."""
        return self.not_ports.get(name)

    def __repr__(self):
        return f"<FMU {self.path.name} as {self.name!r}>"
