"""Bracketing a boundary on the feed speed with probe points that do not depend on the machine.

A boundary lies between the largest speed with a property (creeping, say) and the smallest
evaluated speed above it without. Start from [lo, hi] with hi without the property (when lo
lacks it too, a geometric grid of SCAN speeds in between is scanned first for the largest speed
with it, since creep may occupy a band of speeds only). Each round evaluates PROBES equally
spaced interior speeds (quadrisection) and keeps the sub-interval between the largest speed
with the property and the next evaluated speed above it, until hi − lo ≤ tol.

The probe points are a function of (lo, hi, tol, probes) alone: how many workers run them
changes the wall time, never the speeds, so the bracket is the same on 1, 2 or 3 cores.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

from .. import reprs
from ..errors import UserError

PROBES = 3  # interior speeds per round: the bracket shrinks 4-fold a round
SCAN = 8  # geometric grid tried when lo lacks the property


def creeping(run: dict) -> bool:
    return bool(run["creeping"])


@dataclass
class CriticalSpeed:
    REPR_UNITS = {"critical_speed": "m/s", "wall_s": "s"}  # for the reprs (crawlerfeed.reprs)
    __repr__ = reprs.dataclass_repr
    _repr_html_ = reprs.dataclass_html

    critical_speed: float  # middle of the final bracket [m/s]
    bracket: tuple[float, float]  # (largest with the property, smallest without above it) [m/s]
    runs: list[dict] = field(default_factory=list)  # in evaluation order
    rounds: int = 0
    monotone: bool = True  # False when a speed without the property lies below one with it
    wall_s: float = 0.0
    hopf: dict | None = None  # the linear cross-check, when computed
    extra: dict = field(default_factory=dict)  # mechanism, flutter band, subcritical, length, engine

    def as_json(self) -> dict:
        mm = 1e3
        return {
            "critical_speed_mm_s": self.critical_speed * mm,
            "bracket_mm_s": [self.bracket[0] * mm, self.bracket[1] * mm],
            "rounds": self.rounds, "monotone": self.monotone, "wall_s": round(self.wall_s, 3),
            **self.extra,
            "runs": [run_json(r) for r in self.runs],
            **({"hopf": self.hopf} if self.hopf is not None else {}),
        }


RUN_FIELDS = ("reason", "stop", "f_dominant", "mechanism", "stops", "v_min", "overshoot", "settling_time",
              "start", "status", "engine", "wall_s")


def run_json(r: dict) -> dict:
    return {"speed_mm_s": r["speed"] * 1e3, "ripple": r["ripple"], "creeping": r["creeping"],
            **{k: r[k] for k in RUN_FIELDS if k in r}}


def planned_runs(lo: float, hi: float, tol: float, per_round: int = PROBES) -> int:
    """Number of evaluations a bisection makes (2 for the ends, then per_round a round)."""
    if hi - lo <= tol:
        return 2
    rounds = math.ceil(math.log((hi - lo) / tol) / math.log(per_round + 1) - 1e-9)
    return 2 + per_round * rounds  # (without a scan: lo has the property)


def bisect(evaluate: Callable[[Sequence[float]], list[dict]], lo: float, hi: float, tol: float,
           per_round: int = PROBES, on_run: Callable[[dict], None] | None = None, scan: int = SCAN,
           on_plan: Callable[[int], None] | None = None, key: Callable[[dict], bool] = creeping,
           what: str = "creeping", seed: float | None = None) -> CriticalSpeed:
    """Bracket the boundary of `key` (module docstring). `evaluate(speeds)` returns one dict per
    speed with at least 'speed' (it may run them in parallel); `key(run)` says whether the run
    has the property (default: creeping); `seed` [m/s]: start next to it (module docstring)."""
    if not (lo > 0 and hi > lo):
        raise UserError(f"need 0 < lo < hi, got lo = {lo * 1e3:g} mm/s, hi = {hi * 1e3:g} mm/s")
    if tol <= 0:
        raise UserError(f"tolerance must be positive, got {tol * 1e3:g} mm/s")
    per_round = max(1, int(per_round))
    wall0 = time.perf_counter()
    runs: list[dict] = []
    known: dict[float, bool] = {}

    def run(speeds):
        todo = [v for v in dict.fromkeys(speeds) if v not in known]
        out = evaluate(todo) if todo else []
        for r in out:
            runs.append(r)
            known[r["speed"]] = bool(key(r))
            if on_run is not None:
                on_run(r)
        return out

    if seed is not None and lo < seed < hi:
        walked = _walk(run, known, seed, lo, hi, tol)
        if walked is not None:
            lo, hi = walked
            if on_plan is not None:
                on_plan(len(runs) + planned_runs(lo, hi, tol, per_round) - 2)
    if not (known.get(lo) is True and known.get(hi) is False):
        lo, hi = _ends(run, known, runs, lo, hi, tol, per_round, scan, on_plan, what)
    rounds = 0
    while hi - lo > tol * (1 + 1e-9):
        pts = [lo + (hi - lo) * i / (per_round + 1) for i in range(1, per_round + 1)]
        run(pts)
        rounds += 1
        grid = sorted([(lo, True)] + [(p, known[p]) for p in pts] + [(hi, False)])
        i = max(j for j, (_, c) in enumerate(grid) if c)
        lo, hi = grid[i][0], grid[i + 1][0]
    speeds = sorted(known)
    monotone = all(not (known[a] is False and known[b] is True) for a, b in zip(speeds, speeds[1:]))
    return CriticalSpeed(0.5 * (lo + hi), (lo, hi), runs, rounds, monotone, time.perf_counter() - wall0)


def _walk(run, known, seed, lo, hi, tol) -> tuple[float, float] | None:
    """(a creeping speed, the non-creeping one next above it) found from seed ± tol/2 by steps
    away from the seed that double; None when the walk reaches lo or hi without one."""
    a, b = max(lo, seed - tol / 2), min(hi, seed + tol / 2)
    run([a, b])
    step = tol
    while known[b]:            # the boundary lies above: walk up
        if b >= hi:
            return None
        a, b = b, min(hi, b + step)
        step *= 2
        run([b])
    while not known[a]:        # the boundary lies below: walk down
        if a <= lo:
            return None
        a, b = max(lo, a - step), a
        step *= 2
        run([a])
    return a, b


def _ends(run, known, runs, lo, hi, tol, per_round, scan, on_plan, what) -> tuple[float, float]:
    """(lo, hi) with lo having the property and hi not: the given ends, or after the scan."""
    run([lo, hi])
    if known[hi]:
        r_hi = next(r for r in runs if r["speed"] == hi)
        raise UserError(f"the upper end {hi * 1e3:g} mm/s is {what} (envelope {r_hi.get('ripple', math.nan):.3g}); "
                        "choose a higher --hi")
    if not known[lo]:
        # The property may hold in a band of speeds only (a Gaussian Stribeck curve is flat at
        # v -> 0, so very slow feeds can slide smoothly): scan a geometric grid for the
        # largest speed with it and bracket above it.
        grid = [lo * (hi / lo) ** (i / (scan + 1)) for i in range(1, scan + 1)]
        run(grid)
        hits = [v for v in grid if known[v]]
        if not hits:
            raise UserError(f"no {what} speed between {lo * 1e3:g} and {hi * 1e3:g} mm/s "
                            f"({scan + 2} speeds tried); choose another --lo")
        lo = max(hits)
        hi = min(v for v in grid + [hi] if v > lo)
        if on_plan is not None:  # the number of runs still to come changed
            on_plan(len(runs) + planned_runs(lo, hi, tol, per_round) - 2)
    return lo, hi
