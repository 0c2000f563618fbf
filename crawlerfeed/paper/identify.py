"""The identifications of docs/plans/identification-2.md and -3.md: a constrained optimisation over
simulations (scipy.optimize.differential_evolution), candidates in parallel on the sweep
executors (crawlerfeed.executors: process pool or Dask).

Stage 1 fits the velocity-loop crossover f_v and the table–rail Fs_A, vs_A on the single drive
(T1: stick–slip at 2.4 mm/s, smooth at 2.6; T3: settling at 2.6 in 2 ± 0.75 s); stage 2 the rail
support's Fs_B, vs_B on the dual drive (T2: stick–slip at 1.1, smooth at 1.3; T4: settling at
1.3 in 2.5 ± 1 s), stage 1's values fixed. Constraints: C1 no unstable chain mode (> 50 Hz) at
16 feeds 0.1–10 mm/s; C2 Fs_B − Fc_B ≤ Fs_A − Fc_A. Objective, residuals and penalties: the plan
§2–3. Each evaluation is one row of the objective trace (CSV). Plan 3 adds the position-loop
gain K_pp to stage 1 with C3 ``K_pp ≤ 2π f_v/3``, a wider search, and 24 s confirmation runs;
plan 4 polishes plan 3's stage-1 optimum by a bounded Nelder–Mead and re-runs stage 2.

    crawlerfeed identify [--plan 2|3|4] [--stage 1|2|both] [--jobs N] [--scheduler ADDR]
"""

from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path
from typing import Mapping

import numpy as np

from .signals import FEED_SPEED

ROOT = Path(__file__).resolve().parent.parent.parent
SCENARIOS = ROOT / "scenarios" if (ROOT / "scenarios").is_dir() else Path(__file__).resolve().parent.parent / "scenarios"
SINGLE, DUAL = str(SCENARIOS / "single_drive.yaml"), str(SCENARIOS / "dual_drive.yaml")
MECHANISM_HZ, THRESHOLD = 50.0, 0.05
# plan §0: fixed before the fit (log-middle of the sourced ranges, docs/identification-damping.md)
FIXED = {"sigma0_A": 3.16e6, "sigma0_B": 3.16e6, "zeta": 0.022}
_STAGE2 = {"path": DUAL, "unknowns": {"Fs_B": (8.0, 100.0), "vs_B": (0.2e-3, 3e-3)},
           "creep": 1.1e-3, "smooth": 1.3e-3, "settle": (2.5, 1.0), "popsize": 6, "maxiter": 8, "patience": 3}
PLANS = {
    2: {1: {"path": SINGLE, "unknowns": {"f_v": (1.0, 10.0), "Fs_A": (20.0, 100.0), "vs_A": (0.3e-3, 5e-3)},
            "creep": 2.4e-3, "smooth": 2.6e-3, "settle": (2.0, 0.75), "popsize": 5, "maxiter": 8, "patience": 3},
        2: _STAGE2, "confirm_stop": None},
    3: {1: {"path": SINGLE, "unknowns": {"f_v": (1.0, 10.0), "Fs_A": (20.0, 100.0), "vs_A": (0.3e-3, 5e-3),
                                         "K_pp": (1.0, 10.0)},
            "creep": 2.4e-3, "smooth": 2.6e-3, "settle": (2.0, 0.75), "popsize": 8, "maxiter": 12, "patience": 4,
            "cascade": True},
        2: _STAGE2, "confirm_stop": 24.0},
}
PLANS[4] = {1: dict(PLANS[3][1], polish={"start_from": 3, "maxfev": 40, "step": 0.05, "xatol": 1e-3, "fatol": 1e-3}),
            2: _STAGE2, "confirm_stop": 24.0}
PLAN = 4  # the current declaration
STAGES = {s: PLANS[PLAN][s] for s in (1, 2)}
IMPROVE, SEED = 1e-3, 17


def plan_file(kind: str, plan: int = PLAN) -> str:
    """A plan's file beside its declaration: docs/plans/identification-PLAN-KIND (KIND e.g.
    result.json, trace.csv, mc.csv), relative to the checkout."""
    return f"docs/plans/identification-{plan}-{kind}"


def paths(plan: int) -> tuple[str, str]:
    """(objective trace CSV, result JSON) of a plan."""
    return plan_file("trace.csv", plan), plan_file("result.json", plan)


def creep_residual(run: Mapping) -> float:
    """A run that must creep by stick–slip: 0; flutter: 1; smooth: 1 + log10(0.05/A)."""
    if run["creeping"]:
        return 0.0 if run["f_dominant"] < MECHANISM_HZ else 1.0
    return 1.0 + math.log10(THRESHOLD / max(float(run["ripple"]), 1e-6))


def smooth_residual(run: Mapping) -> float:
    """A run that must be smooth: 0; creeping: 1 + log10(max(A, 0.05)/0.05)."""
    if not run["creeping"]:
        return 0.0
    return 1.0 + math.log10(max(float(run["ripple"]), THRESHOLD) / THRESHOLD)


def settle_residual(ts: float | None, t0: float, tol: float) -> tuple[float, float]:
    """(residual, centring term) of a settling time against t0 ± tol."""
    if ts is None:
        return 2.0, 0.0
    return max(0.0, abs(ts - t0) - tol) / tol, 0.1 * ((ts - t0) / tol) ** 2


def prior(theta: Mapping[str, float], bounds: Mapping[str, tuple]) -> float:
    """The declared tie-break: 0.01 Σ ((ln θ − ln m)/ln(ub/lb))², m the log-middle."""
    return 0.01 * sum(((math.log(theta[k]) - 0.5 * math.log(lo * hi)) / math.log(hi / lo)) ** 2
                      for k, (lo, hi) in bounds.items())


def evaluate(stage: int, theta: Mapping[str, float], fixed: Mapping[str, float], plan: int = PLAN) -> dict:
    """One candidate: its two runs, residuals, constraints and J (top-level: runs in a worker)."""
    from .axis_params import base, margin, overrides
    from .critical_speed import run_constant_feed

    st = PLANS[plan][stage]
    wall0 = time.perf_counter()
    changes = {**fixed, **theta}
    over = overrides(st["path"], changes)
    rc = run_constant_feed(st["path"], over, FEED_SPEED, st["creep"])
    rs = run_constant_feed(st["path"], over, FEED_SPEED, st["smooth"])
    r_creep, r_smooth = creep_residual(rc), smooth_residual(rs)
    r_settle, centre = settle_residual(rs.get("settling_time"), *st["settle"])
    J = r_creep ** 2 + r_smooth ** 2 + r_settle ** 2 + centre + prior(theta, st["unknowns"])
    c2 = None
    if stage == 2:
        p = dict(base(st["path"]), **changes)
        c2 = (p["Fs_B"] - p["Fc_B"]) - (p["Fs_A"] - p["Fc_A"])
        if c2 > 0:
            J += 10.0 + c2
    c3 = None
    if st.get("cascade"):
        c3 = theta["K_pp"] - 2 * math.pi * theta["f_v"] / 3
        if c3 > 0:
            J += 10.0 + c3
    c1 = None
    if r_creep == r_smooth == r_settle == 0.0:
        m = margin(st["path"], over)
        c1 = m["growth"]
        if c1 > 0:
            J += 10.0 + c1
    return {"stage": stage, **{k: float(v) for k, v in theta.items()},
            "creep_reason": rc["reason"], "creep_ripple": rc["ripple"], "creep_f_hz": rc.get("f_dominant", 0.0),
            "creep_stop": rc.get("stop", 0.0), "smooth_reason": rs["reason"], "smooth_ripple": rs["ripple"],
            "smooth_stop": rs.get("stop", 0.0), "settling_s": rs.get("settling_time"),
            "overshoot": rs.get("overshoot"), "r_creep": r_creep, "r_smooth": r_smooth, "r_settle": r_settle,
            "c1_growth": c1, "c2_excess_N": c2, "c3_excess": c3, "J": J, "wall_s": time.perf_counter() - wall0}


TRACE_FIELDS = ("stage", "generation", "f_v", "Fs_A", "vs_A", "K_pp", "Fs_B", "vs_B", "creep_reason", "creep_ripple",
                "creep_f_hz", "creep_stop", "smooth_reason", "smooth_ripple", "smooth_stop", "settling_s",
                "overshoot", "r_creep", "r_smooth", "r_settle", "c1_growth", "c2_excess_N", "c3_excess", "J", "wall_s")


class Trace:
    """The objective trace: one CSV row per evaluation, flushed as it comes."""

    def __init__(self, path: str | Path, append: bool = False):
        new = not append or not Path(path).exists()
        self.f = open(path, "a" if append else "w", newline="")
        self.w = csv.DictWriter(self.f, TRACE_FIELDS, extrasaction="ignore")
        if new:
            self.w.writeheader()

    def write(self, row: Mapping) -> None:
        self.w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else ("" if v is None else v))
                         for k, v in row.items()})
        self.f.flush()

    def close(self) -> None:
        self.f.close()


def fit_stage(stage: int, fixed: Mapping[str, float], ex, trace: Trace, log=print, plan: int = PLAN) -> dict:
    """Differential evolution of one stage (plan §3); returns the best row."""
    from scipy.optimize import differential_evolution

    st = PLANS[plan][stage]
    names = list(st["unknowns"])
    bounds = [(math.log(lo), math.log(hi)) for lo, hi in st["unknowns"].values()]
    state = {"gen": 0, "best": None, "hist": []}

    def workers(_func, xs):
        futs = [ex.submit(evaluate, stage, dict(zip(names, map(float, np.exp(x)))), dict(fixed), plan) for x in xs]
        rows = [f.result() for f in futs]
        for r in rows:
            r["generation"] = state["gen"]
            trace.write(r)
            if state["best"] is None or r["J"] < state["best"]["J"]:
                state["best"] = r
        b = state["best"]
        log(f"stage {stage} generation {state['gen']}: {len(rows)} candidates, best J {b['J']:.4g} at "
            + ", ".join(f"{k} {b[k]:.4g}" for k in names))
        state["gen"] += 1
        return [r["J"] for r in rows]

    def stop(intermediate_result=None):
        state["hist"].append(state["best"]["J"])
        h = state["hist"]
        return len(h) > st["patience"] and h[-1 - st["patience"]] - h[-1] < IMPROVE

    differential_evolution(_unused, bounds, strategy="best1bin", maxiter=st["maxiter"], popsize=st["popsize"],
                           tol=0.0, mutation=(0.5, 1.0), recombination=0.7, seed=SEED, callback=stop,
                           polish=False, init="latinhypercube", updating="deferred", workers=workers)
    return state["best"]


def polish_stage(stage: int, fixed: Mapping[str, float], start: Mapping[str, float], trace: Trace, log=print,
                 plan: int = PLAN) -> dict:
    """Plan 4: bounded Nelder–Mead from `start` on the stage objective in ln θ (sequential)."""
    from scipy.optimize import minimize

    st = PLANS[plan][stage]
    opt = st["polish"]
    names = list(st["unknowns"])
    x0 = np.log([start[k] for k in names])
    simplex = np.vstack([x0] + [x0 + np.log(1 + opt["step"]) * np.eye(len(names))[i] for i in range(len(names))])
    state = {"n": 0, "best": None}

    def f(x):
        r = evaluate(stage, dict(zip(names, map(float, np.exp(x)))), dict(fixed), plan)
        r["generation"] = f"nm{state['n']}"
        state["n"] += 1
        trace.write(r)
        if state["best"] is None or r["J"] < state["best"]["J"]:
            state["best"] = r
        log(f"stage {stage} polish {state['n']}: J {r['J']:.4g} at " + ", ".join(f"{k} {r[k]:.4g}" for k in names))
        return r["J"]

    bounds = [(math.log(lo), math.log(hi)) for lo, hi in st["unknowns"].values()]
    minimize(f, x0, method="Nelder-Mead", bounds=bounds,
             options={"maxfev": opt["maxfev"], "xatol": opt["xatol"], "fatol": opt["fatol"], "initial_simplex": simplex})
    return state["best"]


def _unused(x):  # differential_evolution needs a function; the workers map evaluates instead
    raise RuntimeError("evaluated through the workers map")


def confirm(theta: Mapping[str, float], ex, jobs: int, log=print, stop: float | None = None) -> dict:
    """Plan §4 items 2–4: critical speeds, 48 s runs at the bracket ends, C1 on both drives."""
    from .axis_params import margin, overrides
    from .critical_speed import critical_speed, run_constant_feed

    out = {}
    for drive, path, lo, hi in (("single", SINGLE, 1.5e-3, 4e-3), ("dual", DUAL, 0.6e-3, 2.5e-3)):
        over = overrides(path, theta)
        cs = critical_speed(path, lo, hi, 0.02e-3, over, jobs=jobs, executor=ex, stop=stop,
                            search="full")   # the plans' bisection, as declared
        a, b = cs.bracket
        ends = [ex.submit(run_constant_feed, path, over, FEED_SPEED, v, stop=48.0, extensions=0) for v in (a, b)]
        below, above = (f.result() for f in ends)
        m = ex.submit(margin, path, over).result()
        out[drive] = {"v_cr_mm_s": cs.critical_speed * 1e3, "bracket_mm_s": [a * 1e3, b * 1e3],
                      "below_48s": {k: below[k] for k in ("creeping", "reason", "f_dominant", "ripple", "v_min", "stops")},
                      "above_48s": {k: above[k] for k in ("creeping", "reason", "ripple", "settling_time")},
                      "chain_margin": m}
        log(f"{drive}: V_cr {cs.critical_speed * 1e3:.3f} mm/s ({a * 1e3:.3f}-{b * 1e3:.3f}); 48 s below: "
            f"{below['reason']} f {below['f_dominant']:.3g} Hz; above: {above['reason']}; chain growth "
            f"{m['growth']:+.3g} 1/s at {m['speed'] * 1e3:.3g} mm/s")
    return out


def accepted(best: Mapping[int, Mapping], conf: Mapping) -> tuple[bool, list[str]]:
    """The plan's acceptance (§4), with the reasons it fails."""
    why = []
    for s, r in best.items():
        for k in ("r_creep", "r_smooth", "r_settle"):
            if r[k] > 0:
                why.append(f"stage {s}: {k} = {r[k]:.3g}")
        if r.get("c3_excess") is not None and r["c3_excess"] > 0:
            why.append(f"stage 1: C3 exceeded by {r['c3_excess']:.3g} 1/s")
        if r["c1_growth"] is None or r["c1_growth"] > 0:
            why.append(f"stage {s}: C1 growth {r['c1_growth']}")
        if r.get("c2_excess_N") is not None and r["c2_excess_N"] > 0:
            why.append(f"stage 2: C2 exceeded by {r['c2_excess_N']:.3g} N")
    for drive, target in (("single", 2.5), ("dual", 1.2)):
        c = conf.get(drive)
        if c is None:
            continue
        if abs(c["v_cr_mm_s"] - target) > 0.1:
            why.append(f"{drive}: V_cr {c['v_cr_mm_s']:.3f} mm/s, off {target} by {c['v_cr_mm_s'] - target:+.3f}")
        if not (c["below_48s"]["creeping"] and c["below_48s"]["f_dominant"] < MECHANISM_HZ):
            why.append(f"{drive}: 48 s below V_cr not stick–slip ({c['below_48s']})")
        if c["above_48s"]["creeping"]:
            why.append(f"{drive}: 48 s above V_cr creeps ({c['above_48s']})")
        if c["chain_margin"]["growth"] > 0:
            why.append(f"{drive}: chain mode grows at {c['chain_margin']['unstable_mm_s']} mm/s")
    return not why, why


def identify(stages=(1, 2), jobs: int | None = None, scheduler: str | None = None,
             trace_path: str | None = None, out: str | None = None,
             fixed: Mapping[str, float] | None = None, log=print, plan: int = PLAN) -> dict:
    """Run the plan's stages, confirm and judge; the result is also written to `out`."""
    from ..executors import make_executor

    trace_path = trace_path or paths(plan)[0]
    out = out or paths(plan)[1]
    P = PLANS[plan]
    fixed = dict(FIXED if fixed is None else fixed)
    result = json.loads(Path(out).read_text()) if 1 not in stages and Path(out).exists() else {}
    trace = Trace(trace_path, append=1 not in stages)
    wall0 = time.perf_counter()
    try:
        with make_executor(jobs, scheduler) as ex:
            best = {int(k): v for k, v in result.get("best", {}).items()}
            for s in stages:
                if s == 2:
                    fixed.update({k: best[1][k] for k in P[1]["unknowns"]})
                if "polish" in P[s]:
                    start_plan = P[s]["polish"]["start_from"]
                    start = json.loads(Path(paths(start_plan)[1]).read_text())["best"][str(s)]
                    best[s] = polish_stage(s, fixed, start, trace, log, plan)
                else:
                    best[s] = fit_stage(s, fixed, ex, trace, log, plan)
                result.update(plan=plan, best={str(k): v for k, v in best.items()}, fixed=FIXED)
                Path(out).write_text(json.dumps(result, indent=1, default=float))
            theta = {**FIXED, **{k: best[s][k] for s in best for k in P[s]["unknowns"]}}
            conf = confirm(theta, ex, getattr(ex, "slots", 1), log, P["confirm_stop"]) if set(best) == {1, 2} else {}
    finally:
        trace.close()
    ok, why = accepted(best, conf)
    result.update(identified=theta, confirmation=conf, accepted=ok, failures=why,
                  wall_s=result.get("wall_s", 0.0) + time.perf_counter() - wall0)
    Path(out).write_text(json.dumps(result, indent=1, default=float))
    log(("ACCEPTED" if ok else "FAILED: " + "; ".join(why)) + f" (identified: {theta})")
    return result


def register(sub) -> None:
    p = sub.add_parser("identify", help=f"run a declared identification (docs/plans/identification-{PLAN}.md by default)",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--plan", type=int, choices=sorted(PLANS), default=PLAN, help=f"the declaration (default {PLAN})")
    p.add_argument("--stage", choices=("1", "2", "both"), default="both")
    p.add_argument("--jobs", type=int, default=None, help="parallel simulations (default: the cores)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    p.add_argument("--trace", default=None, help="objective trace CSV (default docs/plans/identification-PLAN-trace.csv)")
    p.add_argument("--out", default=None, help="result JSON (default docs/plans/identification-PLAN-result.json)")
    p.set_defaults(func=lambda a: 0 if identify((1, 2) if a.stage == "both" else (int(a.stage),), a.jobs,
                                                 a.scheduler, a.trace, a.out, plan=a.plan)["accepted"] else 1)
