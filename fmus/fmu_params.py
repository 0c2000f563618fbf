"""What a diagram node says to its FMU: parameter values and the node's options.

Parameter values: a number is taken as given (in the unit the FMU declares); a string with a
unit ("1e7 N/m", "2 mm") is converted to the FMU variable's unit; booleans, whole numbers and
strings go to FMU variables of those types.

Node options (keys of an ``fmu:`` node, passed as ``options``):

- ``interface``: ``co_simulation`` or ``model_exchange`` when the FMU offers both (default:
  co-simulation when offered);
- ``me_method`` (``cvode``, the default | ``rk4`` | ``dopri5``), ``me_substeps`` (rk4 steps
  per communication step, 1…10000, default 10), ``me_tolerance`` (relative tolerance,
  0 < tol < 1: CVode's and dopri5's error control, rk4's warning threshold; default the FMU's
  DefaultExperiment tolerance, at most fmu_me.DEFAULT_TOLERANCE), ``me_max_step`` (CVode's
  longest internal step, a time > 0; default a fiftieth of the run): model exchange only.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from .fmu_errors import FMUParameterError, FMUVersionError
from .fmu_me import DEFAULT_TOLERANCE, METHODS, MEOptions
from .fmu_ports import FLOATS, INT_RANGES, unit_of

OPTION_KEYS = ("interface", "me_method", "me_substeps", "me_tolerance", "me_max_step", "clock_ticks")
INTERFACE_NAMES = ("co_simulation", "model_exchange", "scheduled_execution")


def nearest(word: str, choices) -> str:
    """ "; did you mean 'x'?" for the closest choice, or ""."""
    import difflib

    m = difflib.get_close_matches(word, list(choices), n=1)
    return f"; did you mean {m[0]!r}?" if m else ""


def node_options(options: Mapping[str, Any] | None, desc, who: str) -> tuple[str, MEOptions, dict]:
    """(interface, model-exchange options, clock ticks) from a node's keys; FMUParameterError
    (with .key) naming the key otherwise."""
    options = dict(options or {})
    for k in options:
        if k not in OPTION_KEYS:
            raise FMUParameterError(f"{who}: unknown option {k!r}{nearest(str(k), OPTION_KEYS)}; expected one of "
                                    f"{', '.join(OPTION_KEYS)}", k)
    offered = [i for i in INTERFACE_NAMES if i in desc.interfaces]
    interface = options.get("interface", offered[0])
    if interface not in INTERFACE_NAMES:
        raise FMUParameterError(f"{who}: interface {interface!r}: expected one of {', '.join(INTERFACE_NAMES)}",
                                "interface")
    if interface not in desc.interfaces:
        raise FMUParameterError(f"{who}: interface {interface!r}: the FMU offers only {', '.join(offered)}",
                                "interface")
    me_keys = [k for k in options if k.startswith("me_")]
    if interface != "model_exchange" and me_keys:
        raise FMUParameterError(f"{who}: {me_keys[0]!r} applies to model exchange only "
                                f"(the node uses {interface}; set 'interface: model_exchange')", me_keys[0])
    if interface != "scheduled_execution" and "clock_ticks" in options:
        raise FMUParameterError(f"{who}: 'clock_ticks' applies to scheduled execution only (the node uses "
                                f"{interface})", "clock_ticks")
    ticks = _clock_ticks(options.get("clock_ticks", {}), desc, who)
    return interface, _me_options(options, _default_tolerance(desc), who), ticks


def _clock_ticks(raw, desc, who: str) -> dict[str, list[float]]:
    """clock_ticks: {triggered input clock: [times in s]}."""
    from crawlerfeed.units import UnitProblem, to_si

    if not isinstance(raw, dict):
        raise FMUParameterError(f"{who}: clock_ticks must be a mapping 'clock: [times]'", "clock_ticks")
    clocks = {v.name for v in desc.md.modelVariables if v.type == "Clock" and v.causality == "input"
              and getattr(v, "intervalVariability", None) == "triggered"}
    out = {}
    for name, times in raw.items():
        if name not in clocks:
            raise FMUParameterError(f"{who}: clock_ticks: {name!r} is no triggered input clock of the FMU; its "
                                    f"triggered input clocks are: {', '.join(sorted(clocks)) or 'none'}", "clock_ticks")
        if not isinstance(times, list):
            raise FMUParameterError(f"{who}: clock_ticks: {name!r} needs a list of times", "clock_ticks")
        try:
            out[name] = [to_si(x, "s") for x in times]
        except UnitProblem as exc:
            raise FMUParameterError(f"{who}: clock_ticks: {name!r}: {exc}", "clock_ticks") from None
        if not all(math.isfinite(x) for x in out[name]):
            raise FMUParameterError(f"{who}: clock_ticks: {name!r}: times must be finite", "clock_ticks")
    return out


def _default_tolerance(desc) -> float:
    de = getattr(desc.md, "defaultExperiment", None)
    try:
        tol = float(de.tolerance) if de is not None and de.tolerance else DEFAULT_TOLERANCE
    except (TypeError, ValueError):
        tol = DEFAULT_TOLERANCE
    return min(tol, DEFAULT_TOLERANCE) if 0.0 < tol < 1.0 else DEFAULT_TOLERANCE


def _me_options(options: Mapping[str, Any], default_tol: float, who: str) -> MEOptions:
    method = options.get("me_method", "cvode")
    if method not in METHODS:
        raise FMUParameterError(f"{who}: me_method {method!r}: expected one of {', '.join(METHODS)}", "me_method")
    n = options.get("me_substeps", 10)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10000:
        raise FMUParameterError(f"{who}: me_substeps must be a whole number from 1 to 10000, got {n!r}",
                                "me_substeps")
    tol = options.get("me_tolerance", default_tol)
    if isinstance(tol, str):
        try:
            tol = float(tol)
        except ValueError:
            pass
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0.0 < tol < 1.0:
        raise FMUParameterError(f"{who}: me_tolerance must be a number between 0 and 1, got {tol!r}",
                                "me_tolerance")
    if "me_substeps" in options and method != "rk4":
        raise FMUParameterError(f"{who}: me_substeps applies to me_method rk4 ({method} chooses its steps)",
                                "me_substeps")
    return MEOptions(method, n, float(tol), _max_step(options, method, who))


def _max_step(options: Mapping[str, Any], method: str, who: str) -> float | None:
    """me_max_step in s (a number, or a time with its unit), None for the default bound."""
    if "me_max_step" not in options:
        return None
    from crawlerfeed.units import UnitProblem, to_si

    value = options["me_max_step"]
    if method != "cvode":
        raise FMUParameterError(f"{who}: me_max_step applies to me_method cvode", "me_max_step")
    try:
        seconds = None if isinstance(value, bool) else to_si(value, "s")
    except UnitProblem as exc:
        raise FMUParameterError(f"{who}: me_max_step: {exc}", "me_max_step") from None
    if seconds is None or not (seconds > 0 and math.isfinite(seconds)):
        raise FMUParameterError(f"{who}: me_max_step must be a positive time (e.g. 0.1 s), got {value!r}",
                                "me_max_step")
    return float(seconds)


def parameter_values(params: Mapping[str, Any], desc, who: str) -> dict[str, Any]:
    """The node's parameter values converted for the FMU's variables (by name)."""
    out = {}
    for k, raw in params.items():
        v = desc.parameters.get(k)
        if v is None:
            known = ", ".join(desc.parameters) or "none"
            raise FMUParameterError(f"{who}: no parameter {k!r}{nearest(str(k), desc.parameters)}; "
                                    f"its parameters are: {known}")
        if v.variability == "constant":
            raise FMUParameterError(f"{who}: {k!r} is a constant of the FMU and cannot be set")
        if v.causality == "structuralParameter" and _sizes_arrays(v, desc.md):
            raise FMUParameterError(f"{who}: {k!r} is a structural parameter that sizes the FMU's arrays (and so "
                                    f"its ports, which the diagram checks from the file alone); it keeps its "
                                    f"start value {v.start}")
        out[k] = _array(raw, v, desc.md, who) if v.shape else convert(raw, v, desc.md, who)
        if desc.dae_vr is not None and v.valueReference == desc.dae_vr and out[k]:
            raise FMUVersionError(f"{who}: parameter {k!r} = true switches the FMU to DAE mode (the FMI layered "
                                  "standard fmi-ls-dae), which this importer does not support; leave it false")
    return out


def _sizes_arrays(v, md) -> bool:
    return any(d.variable is v or getattr(d, "valueReference", None) == v.valueReference
               for x in md.modelVariables for d in (x.dimensions or ()))


def _array(raw, v, md, who: str) -> list:
    """An array parameter: a (nested) list of its values in row-major order, shape checked."""
    from .fmu_ports import size

    shape = "x".join(str(d) for d in v.shape)
    flat = _flatten(raw)
    if flat is None or len(flat) != size(v):
        raise FMUParameterError(f"{who}: parameter {v.name!r} is an array of shape {shape}: give a list of "
                                f"{size(v)} values (row by row, nested lists allowed), got {raw!r}")
    return [convert(x, v, md, who) for x in flat]


def _flatten(raw):
    if not isinstance(raw, (list, tuple)):
        return None
    out = []
    for x in raw:
        if isinstance(x, (list, tuple)):
            inner = _flatten(x)
            out += inner
        else:
            out.append(x)
    return out


def convert(raw, v, md, who: str):
    """One YAML value for FMU variable v."""
    t = v.type
    if t in FLOATS:
        return _real(raw, v, md, who)
    if t == "Boolean":
        if not isinstance(raw, bool):
            raise FMUParameterError(f"{who}: parameter {v.name!r} expects true or false, got {raw!r}")
        return raw
    if t == "String":
        return str(raw)
    if t in INT_RANGES or t == "Enumeration":
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or float(raw) != int(raw):
            raise FMUParameterError(f"{who}: parameter {v.name!r} expects a whole number, got {raw!r}")
        return int(raw)
    raise FMUParameterError(f"{who}: parameter {v.name!r} has type {t}, which cannot be set from a diagram")


def _real(raw, v, md, who: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise FMUParameterError(f"{who}: parameter {v.name!r} expects a number, got {raw!r}")
    if not isinstance(raw, str):
        return float(raw)
    try:  # a bare number in a string (YAML reads 2e4 as text): as given, like a number
        return float(raw)
    except ValueError:
        pass
    from crawlerfeed.units import _REGISTRY

    try:
        q = _REGISTRY.Quantity(raw)
    except Exception:  # noqa: BLE001 - pint raises several types
        raise FMUParameterError(f"{who}: parameter {v.name!r}: cannot read {raw!r} as a number or quantity") from None
    unit, scale, note = unit_of(md, v)
    declared = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
    if unit is None:
        if declared is None and q.dimensionless:
            return float(q.to("dimensionless").magnitude)
        if declared is None:
            raise FMUParameterError(f"{who}: parameter {v.name!r} has no unit in the FMU; give a plain number, "
                                    f"not {raw!r}")
        raise FMUParameterError(f"{who}: parameter {v.name!r} is in {declared!r}, a unit that cannot be converted "
                                f"to ({note}); give a plain number in {declared!r}, not {raw!r}")
    try:
        return float(q.to(unit).magnitude) / scale
    except Exception as exc:  # noqa: BLE001 - pint DimensionalityError
        raise FMUParameterError(f"{who}: parameter {v.name!r} is in {declared}: {exc}") from None
