"""The prediction runs R3–R6 of docs/plans/identification-2.md §5 (kept by identification-3.md and -4.md),
judged once by its rules on the scenario defaults (the identified set), runs in parallel on crawlerfeed.executors.

Runs from rest, 12 s, recorded every 1e-3 s; the transient (t < 3 s) reported apart from the
fluctuation after the start-up (t ≥ 3 s). ``FIF(V) = rms(v − v0)/V`` over t ≥ 3 s, v0 the same
run with the Stribeck term removed (Fs = Fc in both contacts); ``G(V) = rms(v_single −
v_dual)/V`` over t ≥ 3 s. Sine feeds: period 4 s, metrics after the first period
(crawlerfeed.paper.creep.sine_feed_arrays).

    crawlerfeed predict [--jobs N] [--scheduler ADDR] [--out JSON]
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .identify import DUAL, SINGLE, plan_file

STOP, DT, AFTER, PERIOD = 12.0, 1e-3, 3.0, 4.0
OVERSHOOT = 0.05
R4_SMOOTH = {"single": (3.8, 5.0, 6.0, 8.0, 10.0), "dual": (1.8, 2.5, 3.8, 5.0)}
R4_ONSET = {"single": (2.6,), "dual": (1.3, 1.4)}
FIF_AT = (2.5, 3.8)
GAP_AT = (3.8, 6.0, 10.0)
SINE_AT = (2.5, 3.8)
PATH = {"single": SINGLE, "dual": DUAL}


def run(drive: str, kind: str, speed_mm_s: float, stribeck: bool = True) -> dict:
    """One run (top-level: a worker task): time, table speed and command as arrays."""
    from ..compiled import default_engine, simulate
    from ..diagram import load_diagram

    path = PATH[drive]
    over = {"command.shape": kind, "command.speed": speed_mm_s * 1e-3}
    if kind == "sine":
        over["command.period"] = PERIOD
    if not stribeck:
        d0 = load_diagram(path)
        over["friction.Fs"] = float(d0.nodes["friction"].block.p["Fc"])
        if "crawler" in d0.nodes:
            over["crawler.Fs"] = float(d0.nodes["crawler"].block.p["Fc"])
    d = load_diagram(path, over)
    res = simulate(d, stop=STOP, output_interval=DT, record=["screw.v_table", "command.v_ref"], engine=default_engine())
    return {"t": np.asarray(res.time), "v": np.asarray(res["screw.v_table"]), "ref": np.asarray(res["command.v_ref"])}


def _rms_after(t, x, V):
    m = t >= AFTER
    return float(np.sqrt(np.mean(x[m] ** 2)) / V)


def predict(jobs=None, scheduler=None, out=plan_file("predictions.json"), log=print) -> dict:
    from ..executors import make_executor
    from .creep import constant_feed_arrays, sine_feed_arrays

    tasks = {}
    for drive in ("single", "dual"):
        for V in sorted(set(R4_SMOOTH[drive] + R4_ONSET[drive] + FIF_AT + GAP_AT + (2.5,))):
            tasks[(drive, "constant", V, True)] = None
        for V in FIF_AT:
            tasks[(drive, "constant", V, False)] = None
        for A in SINE_AT:
            tasks[(drive, "sine", A, True)] = None
    with make_executor(jobs, scheduler) as ex:
        futs = {k: ex.submit(run, *k) for k in tasks}
        runs = {k: f.result() for k, f in futs.items()}
    const, fif, sine, gap = {}, {}, {}, {}
    for (drive, kind, V, st), r in runs.items():
        if kind == "constant" and st:
            m = constant_feed_arrays(r["t"], r["v"], V * 1e-3)
            early = r["t"] < AFTER
            const[f"{drive} {V:g}"] = {"creeping": m.creeping, "reason": m.reason, "settling_s": m.settling_time,
                                       "overshoot": m.overshoot, "f_dominant": m.f_dominant,
                                       "rms_after": _rms_after(r["t"], r["v"] - V * 1e-3, V * 1e-3),
                                       "transient_peak": float(np.max(np.abs(r["v"][early] - V * 1e-3)) / (V * 1e-3))}
        elif kind == "sine":
            sine[f"{drive} {V:g}"] = sine_feed_arrays(r["t"], r["v"], r["ref"], V * 1e-3, PERIOD).as_dict()
    for drive in ("single", "dual"):
        for V in FIF_AT:
            a, b = runs[(drive, "constant", V, True)], runs[(drive, "constant", V, False)]
            fif[f"{drive} {V:g}"] = _rms_after(a["t"], a["v"] - b["v"], V * 1e-3)
    for V in GAP_AT:
        a, b = runs[("single", "constant", V, True)], runs[("dual", "constant", V, True)]
        gap[f"{V:g}"] = _rms_after(a["t"], a["v"] - b["v"], V * 1e-3)
    verdict = {}
    d25 = const["dual 2.5"]
    verdict["R3"] = {"holds": (not d25["creeping"]) and d25["settling_s"] is not None and fif["dual 2.5"] < fif["single 2.5"],
                     "dual_2.5": d25, "fif_dual_2.5": fif["dual 2.5"], "fif_single_2.5": fif["single 2.5"]}
    smooth = {f"{d} {V:g}": const[f"{d} {V:g}"]["overshoot"] for d in R4_SMOOTH for V in R4_SMOOTH[d]}
    onset = {f"{d} {V:g}": const[f"{d} {V:g}"]["overshoot"] for d in R4_ONSET for V in R4_ONSET[d]}
    verdict["R4"] = {"holds": all(o <= OVERSHOOT for o in smooth.values()) and all(o > OVERSHOOT for o in onset.values()),
                     "overshoot_at_and_above_limit": smooth, "overshoot_below_limit": onset}
    verdict["R5"] = {"holds": fif["dual 3.8"] < fif["single 3.8"] and gap["3.8"] > gap["6"] > gap["10"],
                     "fif_dual_3.8": fif["dual 3.8"], "fif_single_3.8": fif["single 3.8"], "gap": gap}
    pts = {}
    for A in SINE_AT:
        s, d = sine[f"single {A:g}"], sine[f"dual {A:g}"]
        pts[f"{A:g}"] = {"rms_dual_less": d["fluct_rms"] < s["fluct_rms"],
                         "peak_zero_dual_less": d["fluct_peak_zero"] < s["fluct_peak_zero"],
                         "single_at_zero": s["fluctuates_at_zero"], "dual_at_zero": d["fluctuates_at_zero"],
                         "single": {k: s[k] for k in ("fluct_rms", "fluct_peak_zero", "fluct_peak_away")},
                         "dual": {k: d[k] for k in ("fluct_rms", "fluct_peak_zero", "fluct_peak_away")}}
    verdict["R6"] = {"holds": all(all(v for k, v in p.items() if isinstance(v, bool)) for p in pts.values()), **pts}
    res = {"verdicts": verdict, "constant": const, "fif": fif, "gap": gap}
    Path(out).write_text(json.dumps(res, indent=1, default=float))
    for k, v in verdict.items():
        log(f"{k}: {'holds' if v['holds'] else 'does not hold'}")
    return res


def register(sub) -> None:
    p = sub.add_parser("predict", help="the prediction runs R3-R6 of docs/plans/identification-2.md",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--jobs", type=int, default=None)
    p.add_argument("--scheduler", default=None, help="Dask scheduler address")
    p.add_argument("--out", default=plan_file("predictions.json"))
    p.set_defaults(func=lambda a: predict(a.jobs, a.scheduler, a.out) and 0)
