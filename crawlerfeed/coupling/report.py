"""The stability check as text and JSON for the CLI (check --stability, info, run)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import UserError

if TYPE_CHECKING:
    from .stability import Analysis

# .stability (scipy.linalg: 0.25-0.7 s) is imported where a prediction is computed, so that a
# run whose verdict is remembered (remembered_verdict) does not pay for it


# The check before a run builds the one-step map only up to this size (its cost grows with the
# square of it: a 3000-node chain took minutes); `check --stability` builds it at any size.
PRE_RUN_DIMENSION = 400


def analyse(diagram, coupling, master: str, h: float, at: float | None = None, full: bool = True,
            analysis: Analysis | None = None) -> dict:
    """Prediction at the step `h` (and, with `full`, the largest stable step and the limiting
    connections) as a plain dict; UserError when a node has no linearisation."""
    from .stability import SCAN_UP, Analysis

    a = analysis or Analysis(diagram, coupling, master, at, h)
    p = a.predict(h)
    out = {"master": master, "coupling": coupling.algorithm, "extrapolation": coupling.extrapolation,
           "operating_point_s": a.t_op, "step": h, "spectral_radius": p.rho, "period_steps": p.period,
           "growth_per_step": p.per_step, "growth_rate_per_s": p.rate, "frequency_hz": p.frequency,
           "physical_growth_per_s": p.physical, "stable": p.stable, "iteration_contraction": p.contraction}
    if full:
        ls = out["largest_stable_step"] = a.largest_stable_step(h)
        out["scan_limit"] = ls is not None and ls >= SCAN_UP * h * (1 - 1e-12)
        if out["scan_limit"]:
            return out
        beyond = a.predict(h if ls is None else ls * 1.1, rank=True)   # the mode that goes unstable there
        out["limiting_step"], out["limiting_frequency_hz"] = beyond.h, beyond.frequency
        out["limiting"] = [{"connection": c, "sensitivity": s} for c, s in beyond.limiting[:3] if s > 1e-3]
    return out


def lines(r: dict) -> list[str]:
    verdict = "stable" if r["stable"] else "UNSTABLE"
    text = [f"coupling {r['coupling']} ({r['master']}, extrapolation {r['extrapolation']}) at h = {r['step']:g} s, "
            f"linearised at t = {r['operating_point_s']:g} s: {verdict}",
            f"  spectral radius of the one-step map {r['spectral_radius']:.6g}"
            + (f" over {r['period_steps']} steps" if r["period_steps"] > 1 else "")
            + f"; growth {r['growth_rate_per_s']:+.4g} 1/s (monolithic linearisation {r['physical_growth_per_s']:+.4g} 1/s)"
            + (f", dominant mode at {r['frequency_hz']:.4g} Hz" if r["frequency_hz"] > 0 else "")]
    if r.get("iteration_contraction") is not None:
        text.append(f"  unaccelerated iteration contracts by {r['iteration_contraction']:.3g} per sweep")
    if "largest_stable_step" in r:
        ls = r["largest_stable_step"]
        text.append("  largest stable step: " + (f"{ls:.3g} s" if ls is not None else f"below {r['step'] / 16:.3g} s")
                    + (" or more (the end of the scan)" if r.get("scan_limit") else ""))
    if r.get("limiting"):
        text.append(f"  at h = {r['limiting_step']:.3g} s the mode at {r['limiting_frequency_hz']:.4g} Hz grows; "
                    "it weakens most with a weaker coupling of")
    for item in r.get("limiting", []):
        text.append(f"    {item['connection']} (rho falls {item['sensitivity']:.3g} % per % of its gain)")
    return text


def warn_if_unstable(diagram, coupling, master: str, h: float) -> str | None:
    """A one-line warning when the run's coupling is predicted unstable at its start; None
    when stable or when the diagram cannot be linearised (FMU nodes without a continuous form).
    A map larger than PRE_RUN_DIMENSION is not built before a run: a note says so."""
    from .stability import Analysis

    try:
        a = Analysis(diagram, coupling, master, None, h)
        n = a.dimension(h)
        if n > PRE_RUN_DIMENSION:
            return (f"note: the coupling's stability was not checked before the run ({n} coupled values, "
                    f"more than {PRE_RUN_DIMENSION}); 'crawlerfeed check --stability' checks it")
        r = analyse(diagram, coupling, master, h, full=False, analysis=a)
    except (UserError, ValueError, ArithmeticError):
        return None
    if r["stable"]:
        return None
    return (f"warning: the coupling is predicted unstable at h = {h:g} s (growth {r['growth_per_step']:.6g} per step "
            f"at {r['frequency_hz']:.4g} Hz; see 'crawlerfeed check --stability')")


_VERDICTS = None


def remembered_verdict(diagram, coupling, master: str, h: float, compute):
    """warn_if_unstable's answer for this diagram's content (block types, parameters, inputs,
    wiring, the experiment's start, coupling, master, step) and the installed sources, from an
    earlier run (crawlerfeed/memo.py), else compute(): the prediction costs 0.3-1 s of a run
    of 1-2 s. The stop, output interval and engine are no part of the key: the map is that of
    the start, so `run --stop 10` finds the verdict `run --stop 2` left. Diagrams with FMU
    nodes or blocks from outside this package are not keyed (computed)."""
    global _VERDICTS
    import dataclasses

    from .. import memo

    nodes = diagram.nodes.values()
    if any(n.fmu is not None or not type(n.block).__module__.startswith("crawlerfeed.") for n in nodes):
        return compute()
    try:
        key = memo.digest([[(n.name, n.type, n.constant_inputs, n.params) for n in nodes], diagram.connections,
                           diagram.order, dataclasses.replace(diagram.experiment, stop=diagram.experiment.start,
                                                              output_interval=None, engine=None),
                           coupling, master, h])
    except TypeError:  # a parameter value with no content key
        return compute()
    if _VERDICTS is None:
        _VERDICTS = memo.Store("stability", lambda: memo.installed_sources("crawlerfeed", "crawlerfeed.blocks",
                                                                          "crawlerfeed.fmus"))
    return _VERDICTS.remembered(key, compute)
