"""Linear stability of steady sliding: eigenvalues of the closed loop linearised at a constant
feed, and the Hopf speeds where a pair crosses the imaginary axis (docs/MODEL.md §5).

At a constant feed V every velocity of the chain is V (or V/r on the motor side) and each
LuGre bristle sits at its steady deflection for the speed it sees: the engine's
linearisation (crawlerfeed.linear) builds that state from the blocks' own ``steady_state``
hooks and evaluates the diagram's Jacobian there. The loop is unstable at V when an eigenvalue
has a positive real part; a Hopf speed is where the largest real part of the eigenvalues in a
band changes sign between two speeds of the grid (refined by bisection on the sign).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from crawlerfeed.errors import UserError
from crawlerfeed.linear.linearize import linearize
from crawlerfeed.linear.vary import ZERO, band_growth, crossings  # noqa: F401 - ZERO: this module's name for it

from .signals import FEED_SPEED

BANDS = {"stick-slip": (0.0, 50.0), "chain": (50.0, math.inf)}  # Hz


def eigenvalues(path, speed: float, overrides: Mapping[str, Any] | None = None,
                param: str = FEED_SPEED) -> np.ndarray:
    """Eigenvalues [1/s] of the closed loop of diagram `path` (a file, or a Spec loaded once by
    `loaded` for many speeds) linearised at steady sliding."""
    from crawlerfeed.api import with_parameters
    from crawlerfeed.blas import one_thread

    extra = {} if isinstance(path, (str, Path)) else {"with_parameters": with_parameters}
    with one_thread():   # ~100 states: see crawlerfeed.linear.linearize
        lin = linearize(path, parameters=dict(overrides or {}, **{param: float(speed)}), steady=float(speed), **extra)
        return lin.eigenvalues


def loaded(path: str, overrides: Mapping[str, Any] | None = None):
    """The Spec of diagram `path` with `overrides`, read once for the many linearisations of a
    scan (the YAML was half of each: 11.6 -> 5.5 ms on the dual drive, the same eigenvalues)."""
    from crawlerfeed.diagram import load_spec

    return load_spec(path, dict(overrides or {}) or None)


def growth(path: str, speed: float, overrides=None, param: str = FEED_SPEED) -> dict:
    """Per band of BANDS: (largest real part [1/s], its frequency [Hz]) of the eigenvalues in
    that band, real ones (0 Hz: a divergent, not oscillating, departure from sliding) in the
    stick-slip band; (-inf, 0) when the band has none. Eigenvalues below ZERO in modulus are
    structural zeros (the dual drive's stuck table-rail contact has one) and are left out."""
    return band_growth(eigenvalues(path, speed, overrides, param), BANDS)


def hopf_speeds(path: str, lo: float, hi: float, n: int = 16, overrides=None,
                param: str = FEED_SPEED, tol: float = 1e-5) -> dict:
    """Hopf speeds in [lo, hi] [m/s] per band, from a geometric grid of n speeds, each crossing
    refined by bisection to tol.

    Returns {'grid': [{'speed', band: [growth, f]}], 'hopf': [{'band', 'speed', 'frequency_hz',
    'kind'}]}; kind 'loss' (unstable below, stable above: the upper edge of an unstable band) or
    'onset' (stable below, unstable above)."""
    if not 0 < lo < hi:
        raise UserError(f"need 0 < lo < hi for the Hopf scan, got {lo:g}, {hi:g} m/s")
    grid = [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)]
    spec = loaded(path, overrides)
    found, rows = crossings(lambda V: growth(spec, V, None, param), grid, BANDS, tol)
    hopf = [{"band": c["band"], "speed": c["value"], "frequency_hz": _crossing_frequency(spec, c, None, param),
             "kind": c["kind"]} for c in found]
    return {"grid": [{"speed": V, **{k: list(v) for k, v in r.items()}} for V, r in zip(grid, rows)],
            "hopf": hopf}


def _crossing_frequency(path, crossing, overrides, param) -> float:
    """Frequency [Hz] of the oscillatory eigenvalue of the band nearest the imaginary axis."""
    ev = eigenvalues(path, crossing["value"], overrides, param)
    f0, f1 = BANDS[crossing["band"]]
    osc = [e for e in ev if e.imag > 1e-6 and f0 <= e.imag / (2 * math.pi) < f1]
    return float(max(osc, key=lambda e: e.real).imag / (2 * math.pi)) if osc else 0.0
