"""Critical creeping speed: the boundary on the commanded feed speed between a sustained
oscillation and smooth sliding, with its mechanism (docs/critical-speed.md, docs/MODEL.md §5).

1. Bracket the boundary of runs from rest (crawlerfeed.paper.bisection: fixed probe points, so
   the answer does not depend on the number of workers) at the diagram's stop time.
2. Run length: the loop linearised at both ends of the bracket (crawlerfeed.paper.run_length)
   says how long its slowest oscillating mode needs to show; while that is longer, bracket
   again at that length. Then bracket once more at twice the length: when the bracket moves,
   keep the longer one and double again (checks up to twice run_length.MAX_STOP), so that the reported
   bracket is one that doubling the length does not move (``length`` in the JSON).
3. Mechanism: the dominant frequency of the sustained oscillation at the bracket's creeping
   end, stick-slip below 50 Hz, flutter above. When runs flutter, the flutter band's lower edge
   is bracketed the same way (largest speed that does not flutter below the smallest that does).
4. Subcritical range: the boundary again with every run started on steady sliding
   (crawlerfeed.paper.constant_runs, from the smooth upper end `hi`); where it lies below the
   boundary from rest, the speeds in between slide when started sliding and creep from rest.
5. ``hopf=True``: the linear cross-check (crawlerfeed.paper.hopf_check) against the Hopf speed
   of the boundary's mechanism; its scan runs in the pool beside the simulations.

``search``: "full" brackets [lo, hi] by quadrisection from its ends (steps 1-4 as above).
"seeded" starts every creeping boundary next to the highest speed at which the linearised loop
loses stability (the Hopf scan first, then crawlerfeed.paper.bisection's seeded walk), and
takes its first length from the linearisation at the seed's bracket: a few runs instead of
fourteen a bracket, each end still a simulation, the doubling check still made. "auto"
(default) is seeded when the scan finds such a speed and no chain-band (> 50 Hz) crossing in
[lo, hi] (a fluttering band needs the full scan of its runs to be seen), else full.
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import Executor
from typing import Any, Mapping

from ..errors import UserError
from .bisection import PROBES, CriticalSpeed, bisect, planned_runs  # noqa: F401  (public here too)
from .constant_runs import (EXTENSIONS, OUTPUT_INTERVAL, REST, SLIDING, DiagramEvaluator,  # noqa: F401
                            can_start_sliding, check_diagram, has_port, run_constant_feed)
from .creep import FLUTTER, STICK_SLIP
from .hopf_check import cross_check, explain, hopf_scan  # noqa: F401
from .run_length import MAX_STOP, required_length
from .signals import FEED_SPEED as DEFAULT_PARAM, TABLE_VELOCITY as DEFAULT_SIGNAL

DEFAULT_LO, DEFAULT_HI, DEFAULT_TOL = 0.5e-3, 5e-3, 0.02e-3  # m/s: critical-speed's and reproduce's


def _mm(b) -> list[float]:
    return [b[0] * 1e3, b[1] * 1e3]


class Search:
    """The bisections of one diagram at a run length and start, sharing the evaluator's runs."""

    def __init__(self, ev: DiagramEvaluator, lo: float, hi: float, tol: float, per_round: int, on_run=None,
                 on_plan=None, seed: float | None = None):
        self.ev, self.lo, self.hi, self.tol, self.per_round = ev, lo, hi, tol, per_round
        self.on_run, self.on_plan, self.seed = on_run, on_plan, seed

    def boundary(self, stop: float, start: str = REST, from_speed: float | None = None, lo=None, hi=None,
                 key=None, what="creeping") -> CriticalSpeed:
        if self.on_plan is not None:
            self.on_plan(planned_runs(lo or self.lo, hi or self.hi, self.tol, self.per_round))
        kw = {"key": key} if key is not None else {"seed": self.seed}   # seeded: creeping boundaries only
        return bisect(self.ev.at(stop, start, from_speed), lo or self.lo, hi or self.hi, self.tol, self.per_round,
                      on_run=self.on_run, what=what, **kw)


def seed_bracket(seed: float, lo: float, hi: float, tol: float) -> list[float]:
    """The speeds [m/s] a seeded search starts with (bisection._walk's first pair)."""
    return [max(lo, seed - tol / 2), min(hi, seed + tol / 2)]


def settle_length(search: Search, base: float, auto: bool = True, cap: float = MAX_STOP,
                  first: tuple[list[float], dict] | None = None) -> tuple[CriticalSpeed, dict]:
    """(bracket at a length that doubling does not move, its length record): steps 1-2 above;
    `first`: (the seed's bracket, required_length there), the first length of a seeded search."""
    ev = search.ev
    L = base
    lin = None
    if auto and first is not None:
        lin = first[1]
        L = max(L, lin["stop_s"])
        if 2 * L <= 2 * cap * (1 + 1e-9):   # the doubling check will ask for the seed's pair at 2 L too
            ev.prefetch(first[0], 2 * L, L)
    res = search.boundary(L)
    history = [{"stop_s": L, "bracket_mm_s": _mm(res.bracket)}]
    if auto:
        for _ in range(8):
            if first is None or list(res.bracket) != first[0]:   # else: asked at these speeds already
                lin = required_length(ev.path, ev.overrides, ev.param, res.bracket, base, cap)
            if lin["stop_s"] <= L:
                break
            L = lin["stop_s"]
            res = search.boundary(L)
            history.append({"stop_s": L, "bracket_mm_s": _mm(res.bracket)})
    check = None
    while auto:
        if 2 * L > 2 * cap * (1 + 1e-9):
            break  # no check beyond twice MAX_STOP: `check` says whether the last one moved
        doubled = search.boundary(2 * L)
        history.append({"stop_s": 2 * L, "bracket_mm_s": _mm(doubled.bracket)})
        check = {"stop_s": 2 * L, "bracket_mm_s": _mm(doubled.bracket), "moved": doubled.bracket != res.bracket}
        if not check["moved"]:
            break
        res, L = doubled, 2 * L  # the longer runs are the better answer: keep them, check again
    length = {"stop_s": L, "linearisation": lin, "history": history}
    if check is not None:
        length["doubled"] = check
    return res, length


def mechanism_at(res: CriticalSpeed) -> tuple[str | None, float | None]:
    """(mechanism, dominant frequency [Hz]) of the run at the bracket's creeping end."""
    run = next((r for r in res.runs if r["speed"] == res.bracket[0]), None)
    if run is None or run.get("status") != "ok":
        return None, None
    return run.get("mechanism"), run.get("f_dominant")


def _flutters(run: dict) -> bool:
    return run.get("mechanism") == FLUTTER


def flutter_band(search: Search, stop: float, res: CriticalSpeed, mechanism: str | None) -> dict | None:
    """The speeds whose runs from rest flutter (> 50 Hz): from the lower edge (bracketed between
    the largest speed that does not flutter and the smallest that does) to V_cr when the
    boundary is flutter, else to the largest fluttering speed's upper edge; None without any."""
    runs = sorted(search.ev.runs(stop), key=lambda r: r["speed"])
    fl = [r["speed"] for r in runs if _flutters(r)]
    if not fl:
        return None
    below = [r for r in runs if r["speed"] < min(fl) and not _flutters(r)]
    band = {"frequency_hz": sorted(r["f_dominant"] for r in runs if _flutters(r))[len(fl) // 2]}
    if below:
        edge = search.boundary(stop, lo=below[-1]["speed"], hi=min(fl), key=lambda r: not _flutters(r),
                               what="non-fluttering")
        under = next(r for r in edge.runs if r["speed"] == edge.bracket[0])
        band.update(from_mm_s=edge.critical_speed * 1e3, from_bracket_mm_s=_mm(edge.bracket),
                    below=under.get("mechanism") or "smooth")
    else:
        band.update(from_mm_s=min(fl) * 1e3, from_bracket_mm_s=None, below="not evaluated")
    if mechanism == FLUTTER:
        band.update(to_mm_s=res.critical_speed * 1e3, to_bracket_mm_s=_mm(res.bracket))
    else:
        above = [r["speed"] for r in runs if r["speed"] > max(fl) and not _flutters(r)]
        top = search.boundary(stop, lo=max(fl), hi=min(above), key=_flutters, what="fluttering")
        band.update(to_mm_s=top.critical_speed * 1e3, to_bracket_mm_s=_mm(top.bracket))
    return band


def subcritical(search: Search, stop: float, res: CriticalSpeed, diagram_ok: bool) -> dict:
    """The boundary from steady sliding beside the one from rest (step 4 above)."""
    if not diagram_ok:
        return {"note": "not computed: the speed parameter's node cannot start from sliding "
                        "(a feed_profile command can)"}
    base = {"from_rest_mm_s": res.critical_speed * 1e3, "from_rest_bracket_mm_s": _mm(res.bracket),
            "start": f"sliding at {search.hi * 1e3:g} mm/s, then down to V (crawlerfeed.paper.constant_runs)"}
    try:
        sl = search.boundary(stop, SLIDING, from_speed=search.hi)
    except UserError:
        runs = search.ev.runs(stop, SLIDING)
        if any(r["creeping"] for r in runs):  # the upper end creeps from sliding
            return dict(base, range_mm_s=None, runs=len(runs),
                        note=f"from sliding the upper end {search.hi * 1e3:g} mm/s creeps: no boundary in the bracket")
        lo = search.lo * 1e3
        return dict(base, from_sliding_mm_s=None, from_sliding_below_mm_s=lo, range_mm_s=[lo, res.critical_speed * 1e3],
                    runs=len(runs), note=f"subcritical: no speed from {lo:g} mm/s up creeps when started sliding, "
                                          f"yet each creeps from rest up to {res.critical_speed * 1e3:.3f} mm/s")
    out = dict(base, from_sliding_mm_s=sl.critical_speed * 1e3, from_sliding_bracket_mm_s=_mm(sl.bracket),
               runs=len(sl.runs))
    if sl.bracket[1] <= res.bracket[0]:
        out["range_mm_s"] = [sl.critical_speed * 1e3, res.critical_speed * 1e3]
        out["note"] = (f"subcritical: between {sl.critical_speed * 1e3:.3f} and {res.critical_speed * 1e3:.3f} mm/s "
                       "the drive creeps from rest and slides when started sliding")
    else:
        out["range_mm_s"] = None
        out["note"] = "from sliding and from rest the boundary is the same (within the brackets)"
    return out


SEARCHES = ("auto", "seeded", "full")


def seeding(path: str, lo: float, hi: float, tol: float, overrides, param: str, search: str, base: float,
            cap: float = MAX_STOP) -> tuple[dict, float | None, str, tuple | None]:
    """(hopf_scan, seed or None, why, (the seed's bracket, required_length there) or None): what a
    seeded search needs before its first run, in one task (the linearisation then warm in the
    process that scanned). Top-level, for the pool."""
    scan = hopf_scan(path, lo, hi, overrides, param)
    seed, why = seed_of(scan, search)
    if seed is None:
        return scan, seed, why, None
    at = seed_bracket(seed, lo, hi, tol)
    return scan, seed, why, (at, required_length(path, overrides, param, at, base, cap))


def seed_of(scan: dict, search: str) -> tuple[float | None, str]:
    """(seed [m/s] or None, why) from a hopf_scan for `search` "auto" or "seeded" (module
    docstring): the highest speed at which a band loses stability going up."""
    if "error" in scan:
        if search == "seeded":
            raise UserError(f"--search seeded needs the linearised loop: {scan['error']}")
        return None, f"full: the loop is not linearised ({scan['error']})"
    loss = [h for h in scan["hopf"] if h["kind"] == "loss"]
    chain = [h for h in scan["hopf"] if h["band"] == "chain"]
    if not loss:
        if search == "seeded":
            raise UserError("--search seeded: the linearised loop loses stability nowhere in [lo, hi]")
        return None, "full: the linearised loop loses stability nowhere in [lo, hi]"
    top = max(loss, key=lambda h: h["speed"])
    if chain and search == "auto":
        return None, ("full: the chain band (> 50 Hz) changes stability at "
                      + ", ".join(f"{h['speed'] * 1e3:.3f}" for h in chain) + " mm/s, a flutter band to scan")
    return top["speed"], f"seeded at the {top['band']} band's Hopf speed {top['speed'] * 1e3:.4f} mm/s"


def critical_speed(path: str, lo: float, hi: float, tol: float, overrides: Mapping[str, Any] | None = None,
                   param: str = DEFAULT_PARAM, signal: str = DEFAULT_SIGNAL, stop: float | None = None,
                   jobs: int | None = None, per_round: int | None = None, progress: bool = False,
                   executor: Executor | None = None, desc: str = "critical speed",
                   hopf: bool = False, auto_length: bool = True, mechanism: bool = True,
                   sliding: bool = True, on_run=None, search: str = "auto") -> CriticalSpeed:
    """The critical speed of a diagram file (module docstring); speeds in m/s, `stop` the first
    run's length [s] (default: the diagram's). `per_round` probes a round (default PROBES, never
    the worker count); `auto_length` steps 2, `mechanism` step 3, `sliding` step 4, `hopf` 5;
    `search` "auto" | "seeded" | "full"; `on_run(run)` after each simulation."""
    from ..compiled import default_engine
    from ..diagram import load_diagram

    wall0 = time.perf_counter()
    if search not in SEARCHES:
        raise UserError(f"--search {search!r}: expected one of {', '.join(SEARCHES)}")
    overrides = dict(overrides or {})
    check_diagram(path, overrides, param, signal)
    diagram = load_diagram(path, overrides)
    base = float(stop) if stop is not None else diagram.experiment.stop
    jobs = jobs or os.cpu_count() or 1
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=0, unit="run", desc=desc, file=sys.stderr, leave=False, dynamic_ncols=True)

    def plan(n):
        bar.total += n
        bar.refresh()

    def tick(r):
        if bar is not None:
            bar.update(1)
        if on_run is not None:
            on_run(r)

    try:
        with DiagramEvaluator(path, overrides, param, signal, jobs=jobs, executor=executor) as ev:
            seed, why, first = None, "full search asked for", None
            if search != "full":   # the seed needs the scan first
                args = (path, lo, hi, tol, overrides, param, search, base)
                job = ev.submit(seeding, *args)
                scan, seed, why, first = job.result() if job is not None else seeding(*args)
            else:                   # the scan (for the cross-check) runs in the pool beside the search
                job = ev.submit(hopf_scan, path, lo, hi, overrides, param) if hopf else None
                scan = None
            finder = Search(ev, lo, hi, tol, per_round or PROBES, tick, plan if bar else None, seed)
            res, length = settle_length(finder, base, auto_length, first=first)
            L = length["stop_s"]
            extra = {"engine": default_engine(), "probes_per_round": per_round or PROBES,
                     "search": {"kind": "seeded" if seed is not None else "full", "asked": search,
                                "seed_mm_s": seed * 1e3 if seed is not None else None, "note": why},
                     "length": length}
            mech, f = mechanism_at(res)
            extra.update(mechanism=mech, frequency_hz=f)
            if mechanism:
                extra["flutter_band"] = flutter_band(finder, L, res, mech)
            if sliding:
                extra["subcritical"] = subcritical(finder, L, res, can_start_sliding(diagram, param))
            engines = sorted({r.get("engine") for r in ev.cache.values() if r.get("engine")})
            if engines:
                extra["engine"] = engines[0] if len(engines) == 1 else engines
            res.runs, res.extra = ev.runs(L), extra
            if hopf:
                if scan is None:
                    scan = job.result() if job is not None else hopf_scan(path, lo, hi, overrides, param)
                res.hopf = cross_check(path, res.critical_speed, lo, hi, overrides, param, mech, res.bracket, scan)
                if seed is not None:
                    res.hopf["note"] += (f"; the search started at {seed * 1e3:.4f} mm/s, the scan's highest loss of "
                                         "stability, so the bracket's ends are the simulations on either side of it")
        res.wall_s = time.perf_counter() - wall0
        return res
    finally:
        if bar is not None:
            bar.close()


__all__ = ["SEARCHES", "seed_of", "CriticalSpeed", "DEFAULT_HI", "DEFAULT_LO", "DEFAULT_TOL", "DEFAULT_PARAM", "DEFAULT_SIGNAL",
           "DiagramEvaluator", "bisect", "check_diagram", "critical_speed", "cross_check", "explain",
           "planned_runs", "run_constant_feed", "STICK_SLIP", "FLUTTER"]
