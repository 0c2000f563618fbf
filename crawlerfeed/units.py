"""Units at the edges: parse quantities such as "1.2 mm/s" into SI with pint.

Inside the engine every number is SI. A declared unit is a pint string ("m/s", "N*m",
"1" for dimensionless); None means the unit follows the signal and is not checked.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import pint

_REGISTRY = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


class UnitProblem(ValueError):
    """A value or unit that cannot be read or does not fit the expected unit."""


@lru_cache(maxsize=None)
def _unit(text: str):
    try:
        return _REGISTRY.parse_units(text)
    except Exception as exc:  # pint raises several types
        raise UnitProblem(f"unknown unit {text!r}") from exc


@lru_cache(maxsize=None)
def si_factor(unit: str) -> float:
    """Factor that converts a value in `unit` to SI base units (offset-free units only)."""
    return float(_REGISTRY.Quantity(1.0, _unit(unit)).to_base_units().magnitude)


@lru_cache(maxsize=None)
def dimensionality(unit: str | None) -> str | None:
    if unit is None:
        return None
    return str(_REGISTRY.Quantity(1.0, _unit(unit)).dimensionality)


def compatible(a: str | None, b: str | None) -> bool:
    """True when two declared units measure the same dimension (or either is generic)."""
    if a is None or b is None:
        return True
    return dimensionality(a) == dimensionality(b)


def to_si(value: Any, unit: str | None) -> float:
    """A number or a quantity string into SI for a variable declared in `unit`.

    Plain numbers are taken as already in the declared unit. Strings like "1.2 mm/s" are
    converted; a dimension that does not match the declared unit is an error.
    """
    if isinstance(value, bool):
        raise UnitProblem(f"expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value) * (si_factor(unit) if unit else 1.0)
    if not isinstance(value, str):
        raise UnitProblem(f"expected a number or a quantity such as '1.2 mm/s', got {value!r}")
    text = value.strip()
    try:
        q = _REGISTRY.Quantity(text)
    except Exception as exc:
        raise UnitProblem(f"cannot read {value!r} as a quantity (e.g. '1.2 mm/s')") from exc
    if not isinstance(q, _REGISTRY.Quantity):  # a bare number in a string
        return float(q) * (si_factor(unit) if unit else 1.0)
    if unit is None:
        return float(q.to_base_units().magnitude)
    target = _unit(unit)
    try:
        return float(q.to(target).magnitude) * si_factor(unit)
    except pint.DimensionalityError as exc:
        raise UnitProblem(
            f"{value!r} has dimension {q.dimensionality}, expected {unit!r} "
            f"({_REGISTRY.Quantity(1.0, target).dimensionality})"
        ) from exc


def from_si(value: float, unit: str) -> float:
    """An SI value expressed in `unit` (for display: mm/s, ms)."""
    return value / si_factor(unit)
