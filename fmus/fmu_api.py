"""A thin, faithful mirror of the FMI 2.0 and 3.0 C APIs over ctypes, one class per version.

Each method is one FMI function with the standard's arguments; every status goes through
``_call``, the one check (as FMPy's ``_call``): above fmiWarning it raises
:class:`FMICallError` with the function's name and the FMU's last messages (its logger is
per instance). The binary is loaded here with ``ctypes.CDLL`` from the extracted folder, so
raw function pointers for the C fast step come from the same place (``address``).

Version differences the import needs, behind one set of names (``Fmi2``/``Fmi3``):
instantiate / enter_initialization_mode(t0) / exit_initialization_mode / do_step(t, h) ->
(terminate, last_successful_time) / the model-exchange calls (set_time, get_derivatives,
update_discrete_states -> EventInfo, ...) / typed get/set of values / FMU states.
"""

from __future__ import annotations

import ctypes
import functools
from collections import deque
from ctypes import POINTER, byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_uint32, c_void_p
from dataclasses import dataclass
from pathlib import Path

from .fmu_errors import FMICallError, FMUError, FMUWarning
from .fmu_fast import FORWARD, LogEnv, fmi2_logger_proxy

VP, SZ, U32P = c_void_p, c_size_t, POINTER(c_uint32)
F2_TYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": c_char_p}
F3_TYPES = {"Float32": ctypes.c_float, "Float64": c_double, "Int8": ctypes.c_int8, "UInt8": ctypes.c_uint8,
            "Int16": ctypes.c_int16, "UInt16": ctypes.c_uint16, "Int32": ctypes.c_int32, "UInt32": ctypes.c_uint32,
            "Int64": ctypes.c_int64, "UInt64": ctypes.c_uint64, "Boolean": c_bool, "String": c_char_p}
# FMI 2 variable types as their FMI 2 function suffix; Enumeration is set as Integer
F2_SUFFIX = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}
F3_SUFFIX = {**{k: k for k in F3_TYPES}, "Enumeration": "Int64"}


@dataclass
class EventInfo:
    """The answer of newDiscreteStates (FMI 2) / updateDiscreteStates (FMI 3)."""

    again: bool
    terminate: bool
    values_changed: bool
    next_time: float | None


class _Instance:
    """The common part: the library, the prototypes, the one status check, the messages, and
    the calls that differ between the versions only by name (NAMES: role -> FMI function)."""

    PROTOS: dict = {}
    NAMES: dict = {}
    major = 0

    def __init__(self, library: str, who: str):
        try:
            self.lib = ctypes.CDLL(library)
        except OSError as exc:
            raise FMUError(f"{who}: cannot load the FMU's binary: {exc}") from None
        self.who, self.c = who, None
        self.messages: deque[str] = deque(maxlen=20)
        self._f = {}
        for name, (res, args) in self.PROTOS.items():
            f = getattr(self.lib, name, None)
            if f is not None:
                f.restype, f.argtypes = res, args
                self._f[name] = f

    def _call(self, name: str, *args) -> int:
        """Call FMI function `name` on this instance; raise when its status is above Warning."""
        f = self._f.get(name)
        if f is None:
            raise FMUError(f"{self.who}: the FMU's binary does not export {name}")
        return self.check(name, f(self.c, *args))

    def check(self, name: str, status: int) -> int:
        if status > 1:
            raise FMICallError(name, status, self.last_messages())
        return status

    def address(self, name: str) -> int | None:
        f = self._f.get(name)
        return None if f is None else ctypes.cast(f, c_void_p).value

    def has(self, name: str) -> bool:
        return name in self._f

    def _log(self, status: int, category, message) -> None:
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        self.messages.append(text)
        if status == 1:  # fmiWarning: the run goes on, the user is told (once per message)
            import warnings

            warnings.warn(f"{self.who}: the FMU warns: {text}", FMUWarning, stacklevel=2)

    def last_messages(self) -> str:
        return (" (the FMU says: " + " | ".join(list(self.messages)[-3:]) + ")") if self.messages else ""

    def array(self, kind: str, n: int, values=()):
        """A ctypes array for n values of FMI variable type `kind`."""
        return (self.TYPES[self.SUFFIX[kind]] * max(n, 1))(*values)

    # the calls whose only difference between the versions is the function's name (NAMES)
    def exit_initialization_mode(self) -> None:
        self._call(self.NAMES["exit_initialization_mode"])

    def terminate(self) -> None:
        self._call(self.NAMES["terminate"])

    def reset(self) -> None:
        self._call(self.NAMES["reset"])

    def free_instance(self) -> None:
        if self.c:
            self._f[self.NAMES["free_instance"]](self.c)
            self.c = None

    def enter_event_mode(self) -> None:
        self._call(self.NAMES["enter_event_mode"])

    def enter_continuous_time_mode(self) -> None:
        self._call(self.NAMES["enter_continuous_time_mode"])

    def set_time(self, t: float) -> None:
        self._call(self.NAMES["set_time"], t)

    def set_continuous_states(self, x, n: int) -> None:
        self._call(self.NAMES["set_continuous_states"], x, n)

    def get_derivatives(self, dx, n: int) -> None:
        self._call(self.NAMES["get_derivatives"], dx, n)

    def get_event_indicators(self, z, n: int) -> None:
        self._call(self.NAMES["get_event_indicators"], z, n)

    def get_continuous_states(self, x, n: int) -> None:
        self._call(self.NAMES["get_continuous_states"], x, n)

    def get_nominals(self, x, n: int) -> None:
        self._call(self.NAMES["get_nominals"], x, n)

    def get_state(self) -> int:
        s = c_void_p()
        self._call(self.NAMES["get_state"], byref(s))
        return s.value

    def set_state(self, s: int) -> None:
        self._call(self.NAMES["set_state"], s)

    def free_state(self, s: int) -> None:
        if self.c:
            self._f[self.NAMES["free_state"]](self.c, byref(c_void_p(s)))


_ROLES = {"exit_initialization_mode": "ExitInitializationMode", "terminate": "Terminate", "reset": "Reset",
          "free_instance": "FreeInstance", "enter_event_mode": "EnterEventMode",
          "enter_continuous_time_mode": "EnterContinuousTimeMode", "set_time": "SetTime",
          "set_continuous_states": "SetContinuousStates", "get_event_indicators": "GetEventIndicators",
          "get_continuous_states": "GetContinuousStates", "get_nominals": "GetNominalsOfContinuousStates"}


def _names(major: int, derivatives: str, state: str) -> dict[str, str]:
    """role -> FMI function name of one version (_Instance.NAMES)."""
    names = {role: f"fmi{major}{f}" for role, f in _ROLES.items()}
    names["get_derivatives"] = f"fmi{major}{derivatives}"
    names.update({f"{op.lower()}_state": f"fmi{major}{op}{state}" for op in ("Get", "Set", "Free")})
    return names


def _logger(inst: _Instance):
    import weakref

    ref = weakref.ref(inst)

    def log(status, category, message):
        me = ref()
        if me is not None:
            me._log(status, category, message)

    return log


class _Fmi2Callbacks(ctypes.Structure):
    _fields_ = [("logger", c_void_p), ("allocateMemory", c_void_p), ("freeMemory", c_void_p),
                ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]


@functools.lru_cache(maxsize=1)
def _libc():
    """The C library (its calloc and free are the FMU's memory callbacks), found once:
    find_library runs ldconfig in a process each time (121 times in a run of the tests)."""
    import ctypes.util

    name = ctypes.util.find_library("c") or ctypes.util.find_library("msvcrt")
    return ctypes.CDLL(name)


class _Fmi2EventInfo(ctypes.Structure):
    _fields_ = [("newDiscreteStatesNeeded", c_int), ("terminateSimulation", c_int),
                ("nominalsOfContinuousStatesChanged", c_int), ("valuesOfContinuousStatesChanged", c_int),
                ("nextEventTimeDefined", c_int), ("nextEventTime", c_double)]


_F2_PLAIN_LOGGER = ctypes.CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
_F2 = {
    "fmi2Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, POINTER(_Fmi2Callbacks), c_int, c_int]),
    "fmi2FreeInstance": (None, [VP]),
    "fmi2SetupExperiment": (c_int, [VP, c_int, c_double, c_double, c_int, c_double]),
    "fmi2GetBooleanStatus": (c_int, [VP, c_int, POINTER(c_int)]),
    "fmi2GetRealStatus": (c_int, [VP, c_int, POINTER(c_double)]),
    "fmi2NewDiscreteStates": (c_int, [VP, POINTER(_Fmi2EventInfo)]),
    "fmi2CompletedIntegratorStep": (c_int, [VP, c_int, POINTER(c_int), POINTER(c_int)]),
    "fmi2SetTime": (c_int, [VP, c_double]),
    "fmi2DoStep": (c_int, [VP, c_double, c_double, c_int]),
    "fmi2GetFMUstate": (c_int, [VP, POINTER(c_void_p)]),
    "fmi2SetFMUstate": (c_int, [VP, c_void_p]),
    "fmi2FreeFMUstate": (c_int, [VP, POINTER(c_void_p)]),
    **{f"fmi2{n}": (c_int, [VP]) for n in ("EnterInitializationMode", "ExitInitializationMode", "Terminate",
                                            "Reset", "EnterEventMode", "EnterContinuousTimeMode")},
    **{f"fmi2{n}": (c_int, [VP, POINTER(c_double), SZ]) for n in (
        "SetContinuousStates", "GetDerivatives", "GetEventIndicators", "GetContinuousStates",
        "GetNominalsOfContinuousStates")},
    **{f"fmi2{op}{k}": (c_int, [VP, U32P, SZ, POINTER(t)]) for k, t in F2_TYPES.items() for op in ("Get", "Set")},
}


class Fmi2(_Instance):
    """FMI 2.0 (fmi2Component), co-simulation or model exchange."""

    PROTOS, TYPES, SUFFIX, major = _F2, F2_TYPES, F2_SUFFIX, 2
    NAMES = _names(2, "GetDerivatives", "FMUstate")

    def instantiate(self, name: str, cs: bool, guid: str, resources: Path, logging: bool) -> None:
        log = _logger(self)
        proxy = fmi2_logger_proxy()
        if proxy is not None:  # formats the variadic message, forwards to this instance only
            self._forward = FORWARD(lambda user, inst, status, cat, msg: log(status, cat, msg))
            self._env = LogEnv(ctypes.cast(self._forward, c_void_p).value, None)
            logger, env = proxy, ctypes.addressof(self._env)
        else:  # unformatted (printf arguments lost), still per instance
            self._plain = _F2_PLAIN_LOGGER(lambda e, inst, status, cat, msg: log(status, cat, msg))
            logger, env = ctypes.cast(self._plain, c_void_p).value, None
        libc = _libc()
        self._cb = _Fmi2Callbacks(logger, ctypes.cast(libc.calloc, c_void_p).value,
                                  ctypes.cast(libc.free, c_void_p).value, None, env)
        uri = resources.resolve().as_uri()
        f = self._f["fmi2Instantiate"]
        self.c = f(name.encode(), 1 if cs else 0, guid.encode(), uri.encode(), byref(self._cb), 0, int(logging))
        if not self.c:
            raise FMICallError("fmi2Instantiate", 3, self.last_messages())

    def enter_initialization_mode(self, t0: float, tolerance: float | None = None) -> None:
        self._call("fmi2SetupExperiment", tolerance is not None, tolerance or 0.0, t0, 0, 0.0)
        self._call("fmi2EnterInitializationMode")

    def do_step(self, t: float, h: float, noset: bool) -> tuple[bool, float]:
        """(terminate requested, last successful time); a discarded step that is no stop
        request raises."""
        try:
            self._call("fmi2DoStep", t, h, 1)
        except FMICallError as exc:
            if exc.status != 2:
                raise
            return self.discarded(t, h, exc)
        return False, t + h

    def discarded(self, t: float, h: float, exc: FMICallError) -> tuple[bool, float]:
        """After fmi2Discard: a stop request (fmi2Terminated) with its time, or the error."""
        term, last = c_int(0), c_double(t)
        if self._f["fmi2GetBooleanStatus"](self.c, 3, byref(term)) > 1 or not term.value:
            raise exc
        self._f["fmi2GetRealStatus"](self.c, 2, byref(last))
        return True, last.value

    def get(self, kind: str, vrs, n: int, values, nvalues: int | None = None) -> None:
        self._call("fmi2Get" + self.SUFFIX[kind], vrs, n, values)

    def set(self, kind: str, vrs, n: int, values, nvalues: int | None = None) -> None:
        self._call("fmi2Set" + self.SUFFIX[kind], vrs, n, values)

    def update_discrete_states(self) -> EventInfo:
        e = _Fmi2EventInfo()
        self._call("fmi2NewDiscreteStates", byref(e))
        return EventInfo(bool(e.newDiscreteStatesNeeded), bool(e.terminateSimulation),
                         bool(e.valuesOfContinuousStatesChanged), e.nextEventTime if e.nextEventTimeDefined else None)

    def completed_integrator_step(self, noset: bool = True) -> tuple[bool, bool]:
        enter, term = c_int(0), c_int(0)
        self._call("fmi2CompletedIntegratorStep", int(noset), byref(enter), byref(term))
        return bool(enter.value), bool(term.value)


_F3_LOGGER = ctypes.CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)
_F3_CLOCK_UPDATE = ctypes.CFUNCTYPE(None, c_void_p)
BP, DP = POINTER(c_bool), POINTER(c_double)
_F3 = {
    "fmi3InstantiateCoSimulation": (c_void_p, [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool,
                                               U32P, SZ, c_void_p, _F3_LOGGER, c_void_p]),
    "fmi3InstantiateModelExchange": (c_void_p, [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_void_p, _F3_LOGGER]),
    "fmi3InstantiateScheduledExecution": (c_void_p, [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_void_p,
                                                     _F3_LOGGER, _F3_CLOCK_UPDATE, c_void_p, c_void_p]),
    "fmi3ActivateModelPartition": (c_int, [VP, ctypes.c_uint32, c_double]),
    "fmi3GetClock": (c_int, [VP, U32P, SZ, BP]),
    "fmi3GetIntervalDecimal": (c_int, [VP, U32P, SZ, DP, POINTER(c_int)]),
    "fmi3FreeInstance": (None, [VP]),
    "fmi3EnterInitializationMode": (c_int, [VP, c_bool, c_double, c_double, c_bool, c_double]),
    "fmi3DoStep": (c_int, [VP, c_double, c_double, c_bool, BP, BP, BP, DP]),
    "fmi3UpdateDiscreteStates": (c_int, [VP, BP, BP, BP, BP, BP, DP]),
    "fmi3CompletedIntegratorStep": (c_int, [VP, c_bool, BP, BP]),
    "fmi3SetTime": (c_int, [VP, c_double]),
    "fmi3GetNumberOfContinuousStates": (c_int, [VP, POINTER(SZ)]),
    "fmi3GetNumberOfEventIndicators": (c_int, [VP, POINTER(SZ)]),
    "fmi3GetFMUState": (c_int, [VP, POINTER(c_void_p)]),
    "fmi3SetFMUState": (c_int, [VP, c_void_p]),
    "fmi3FreeFMUState": (c_int, [VP, POINTER(c_void_p)]),
    **{f"fmi3{n}": (c_int, [VP]) for n in ("ExitInitializationMode", "EnterEventMode", "Terminate", "Reset",
                                            "EnterContinuousTimeMode", "EnterStepMode")},
    **{f"fmi3{n}": (c_int, [VP, POINTER(c_double), SZ]) for n in (
        "SetContinuousStates", "GetContinuousStateDerivatives", "GetEventIndicators", "GetContinuousStates",
        "GetNominalsOfContinuousStates")},
    **{f"fmi3{op}{k}": (c_int, [VP, U32P, SZ, POINTER(t), SZ]) for k, t in F3_TYPES.items() for op in ("Get", "Set")},
}


class Fmi3(_Instance):
    """FMI 3.0 (fmi3Instance), co-simulation without event mode, or model exchange."""

    PROTOS, TYPES, SUFFIX, major = _F3, F3_TYPES, F3_SUFFIX, 3
    NAMES = _names(3, "GetContinuousStateDerivatives", "FMUState")

    def instantiate(self, name: str, cs: bool, token: str, resources: Path, logging: bool,
                    scheduled: bool = False) -> None:
        log = _logger(self)
        self._logcb = _F3_LOGGER(lambda env, status, cat, msg: log(status, cat, msg))
        res = (str(resources.resolve()) + "/").encode()
        if scheduled:  # no preemption: partitions run one after the other, in this thread
            self.clock_updated = False
            self._clockcb = _F3_CLOCK_UPDATE(lambda env: setattr(self, "clock_updated", True))
            f = self._f.get("fmi3InstantiateScheduledExecution")
            if f is None:
                raise FMUError(f"{self.who}: the binary has no fmi3InstantiateScheduledExecution although the model "
                               "description offers scheduled execution")
            self.c = f(name.encode(), token.encode(), res, False, bool(logging), None, self._logcb, self._clockcb,
                       None, None)
            if not self.c:
                raise FMICallError("fmi3InstantiateScheduledExecution", 3, self.last_messages())
            return
        if cs:  # eventModeUsed = earlyReturnAllowed = false: step mode right after initialisation
            f = self._f["fmi3InstantiateCoSimulation"]
            self.c = f(name.encode(), token.encode(), res, False, bool(logging), False, False, None, 0, None,
                       self._logcb, None)
        else:
            f = self._f["fmi3InstantiateModelExchange"]
            self.c = f(name.encode(), token.encode(), res, False, bool(logging), None, self._logcb)
        if not self.c:
            raise FMICallError("fmi3Instantiate" + ("CoSimulation" if cs else "ModelExchange"), 3,
                               self.last_messages())

    def enter_initialization_mode(self, t0: float, tolerance: float | None = None) -> None:
        self._call("fmi3EnterInitializationMode", tolerance is not None, tolerance or 0.0, t0, False, 0.0)

    def do_step(self, t: float, h: float, noset: bool) -> tuple[bool, float]:
        ev, term, early, last = c_bool(), c_bool(), c_bool(), c_double(t + h)
        try:
            self._call("fmi3DoStep", t, h, noset, byref(ev), byref(term), byref(early), byref(last))
        except FMICallError as exc:
            if exc.status != 2 or not term.value:
                raise
        return bool(term.value), last.value

    def get(self, kind: str, vrs, n: int, values, nvalues: int | None = None) -> None:
        self._call("fmi3Get" + self.SUFFIX[kind], vrs, n, values, n if nvalues is None else nvalues)

    def set(self, kind: str, vrs, n: int, values, nvalues: int | None = None) -> None:
        self._call("fmi3Set" + self.SUFFIX[kind], vrs, n, values, n if nvalues is None else nvalues)

    def counts(self) -> tuple[int, int]:
        """(continuous states, event indicators) of the instance."""
        nx, nz = c_size_t(0), c_size_t(0)
        self._call("fmi3GetNumberOfContinuousStates", byref(nx))
        self._call("fmi3GetNumberOfEventIndicators", byref(nz))
        return nx.value, nz.value

    def update_discrete_states(self) -> EventInfo:
        again, term, nom, changed, defined, nxt = c_bool(), c_bool(), c_bool(), c_bool(), c_bool(), c_double()
        self._call("fmi3UpdateDiscreteStates", byref(again), byref(term), byref(nom), byref(changed),
                   byref(defined), byref(nxt))
        return EventInfo(again.value, term.value, changed.value, nxt.value if defined.value else None)

    def completed_integrator_step(self, noset: bool = True) -> tuple[bool, bool]:
        enter, term = c_bool(), c_bool()
        self._call("fmi3CompletedIntegratorStep", noset, byref(enter), byref(term))
        return enter.value, term.value

    # scheduled execution
    def activate_model_partition(self, clock_vr: int, t: float) -> None:
        self._call("fmi3ActivateModelPartition", clock_vr, t)

    def get_clocks(self, vrs: list[int]) -> list[bool]:
        n = len(vrs)
        vals = (c_bool * max(n, 1))()
        self._call("fmi3GetClock", (c_uint32 * max(n, 1))(*vrs), n, vals)
        return list(vals[:n])

    def get_intervals(self, vrs: list[int]) -> list[tuple[float, int]]:
        """(interval, qualifier) per clock: qualifier 0 not yet known, 1 unchanged, 2 changed."""
        n = len(vrs)
        iv, q = (c_double * max(n, 1))(), (c_int * max(n, 1))()
        self._call("fmi3GetIntervalDecimal", (c_uint32 * max(n, 1))(*vrs), n, iv, q)
        return list(zip(iv[:n], q[:n]))
