"""Loop frequency responses and stability margins.

The loop transfer function L(s) of a loop broken at an input port is minus the response from
that port back to the signal that fed it (negative feedback convention: the loop is closed by
1 + L). Gain crossover: |L(j w_c)| = 1, phase margin PM = 180 deg + arg L(j w_c) (wrapped into
(-180, 180]); phase crossover: L(j w_180) real and negative, gain margin GM = 1/|L(j w_180)|
(also in dB). Crossings are found on a logarithmic grid of frequencies and refined to 1e-10
relative by Brent's method. As python-control's stability_margins, the margins reported are
those nearest instability: the phase margin smallest in magnitude, the gain margin nearest
1 (0 dB); every crossing is listed with its own margin.
"""

from __future__ import annotations

import math

import numpy as np

UNSTABLE = 1e-6  # 1/s: a pole with a larger real part is unstable


def frequency_grid(A: np.ndarray, n: int = 600, lo: float | None = None, hi: float | None = None) -> np.ndarray:
    """Angular frequencies [rad/s], log-spaced over the decades of A's eigenvalues (two below
    the slowest nonzero, one above the fastest), unless lo/hi are given."""
    mags = np.abs(np.linalg.eigvals(A)) if A.size else np.zeros(0)
    mags = mags[mags > 1e-9]
    lo = lo if lo is not None else (mags.min() / 100 if mags.size else 1e-2)
    hi = hi if hi is not None else (mags.max() * 10 if mags.size else 1e4)
    return np.logspace(math.log10(lo), math.log10(max(hi, 10 * lo)), n)


def _scalar(model):
    def L(w):
        return -complex(model.frequency_response([w])[0, 0, 0])
    return L


def margins(model, omega=None) -> dict:
    """Margins of the SISO loop model (inputs: the break point, outputs: the signal fed back).

    Returns gain_margin (ratio, inf when the phase never crosses), gain_margin_db,
    phase_crossover_hz, phase_margin_deg (inf when |L| never crosses 1), gain_crossover_hz,
    and every crossing found (gain_crossovers_hz, phase_crossovers_hz)."""
    from scipy.optimize import brentq   # here: importing scipy.optimize is 0.45 s of every linearisation's start

    L = _scalar(model)
    w = frequency_grid(model.A) if omega is None else np.asarray(omega, float)
    vals = -model.frequency_response(w)[:, 0, 0]
    mag = np.abs(vals)
    gains, phases = [], []
    for k in range(w.size - 1):
        a, b = w[k], w[k + 1]
        if (mag[k] - 1.0) * (mag[k + 1] - 1.0) < 0:
            wc = brentq(lambda x: abs(L(x)) - 1.0, a, b, xtol=1e-12, rtol=1e-10)
            pm = math.degrees(np.angle(L(wc))) + 180.0
            pm = pm - 360.0 if pm > 180.0 else pm
            gains.append((wc, pm))
        im0, im1 = vals[k].imag, vals[k + 1].imag
        if im0 * im1 < 0 and (vals[k].real < 0 or vals[k + 1].real < 0):
            wp = brentq(lambda x: L(x).imag, a, b, xtol=1e-12, rtol=1e-10)
            lp = L(wp)
            if lp.real < 0:
                phases.append((wp, 1.0 / abs(lp)))
    out = {"gain_margin": math.inf, "gain_margin_db": math.inf, "phase_crossover_hz": None,
           "phase_margin_deg": math.inf, "gain_crossover_hz": None,
           "gain_crossovers": [{"hz": wc / (2 * math.pi), "phase_margin_deg": pm} for wc, pm in gains],
           "phase_crossovers": [{"hz": wp / (2 * math.pi), "gain_margin_db": 20 * math.log10(gm)}
                                for wp, gm in phases]}
    if phases:
        wp, gm = min(phases, key=lambda p: abs(math.log(p[1])))
        out.update(gain_margin=gm, gain_margin_db=20 * math.log10(gm), phase_crossover_hz=wp / (2 * math.pi))
    if gains:
        wc, pm = min(gains, key=lambda g: abs(g[1]))
        out.update(phase_margin_deg=pm, gain_crossover_hz=wc / (2 * math.pi))
    return out
