"""Identify the unknowns of docs/identification.md on R1 and R2, or measure their sensitivity
(the FIRST identification, kept as the alternative set identified-1: it runs on
scenarios/*_id1.yaml; the current one is `crawlerfeed identify`, docs/plans/).

Run:  python benchmarks/calibrate_friction.py [--jobs 2] [--f-v 1.25] [--sensitivity]

The plan (docs/identification.md, with its amendment): the velocity-loop crossover f_v of both
motors (K_vp = 2π f_v J_tot/K_t, T_i = 0.2/f_v) is fixed at the stiffest loop that lets the
single drive creep at 2.5 mm/s (--f-v); then

1. the table–rail Stribeck velocity vs_A is bisected (on log vs) for "the single drive creeps at
   2.5 mm/s" (R1): creeping at 2.5 is false for a small vs and true above the fit;
2. the rail support's static friction Fs_B is bisected for "the dual drive creeps at 1.2 mm/s"
   (R2), with vs_A fixed;

each candidate judged by the envelope criterion of crawlerfeed.paper.creep (runs extended until
decided), vd of each contact following its vs and Fs by the dissipativity rule (D1). At the end
a critical-speed bisection checks each result and the YAML lines are printed.
--sensitivity instead moves f_v, vs_A and Fs_B − Fc_B of the file's values by ±10 % one at a time
and prints V_cr of the drive each one acts on.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from crawlerfeed.diagram import load_diagram
from crawlerfeed.paper.critical_speed import critical_speed, run_constant_feed

ROOT = Path(__file__).resolve().parent.parent
SINGLE, DUAL = ROOT / "scenarios" / "single_drive_id1.yaml", ROOT / "scenarios" / "dual_drive_id1.yaml"
J_TOT, K_T = 4.94e-4, 0.636  # kg m^2, N m/A (docs/MODEL.md section 4)


def log(msg: str) -> None:
    print(msg, flush=True)


def vd_rule(s1: float, s2: float, Fc: float, Fs: float, vs: float) -> float:
    """The largest vd with max_v s1 exp(-(v/vd)^2) |v g'(v)|/g(v) <= s2 (D1) [m/s]."""
    v = np.linspace(1e-4 * vs, 10 * vs, 20001)
    e = np.exp(-(v / vs) ** 2)
    k = (Fs - Fc) * 2 * (v / vs) ** 2 * e / (Fc + (Fs - Fc) * e)
    return brentq(lambda vd: float(np.max(s1 * np.exp(-(v / vd) ** 2) * k) - s2), 1e-3 * vs, 10 * vs, xtol=1e-12)


def contact(path: Path, node: str, **changes) -> dict:
    """Overrides of one LuGre contact (vs and/or Fs changed), with vd re-derived."""
    p = dict(load_diagram(path).nodes[node].block.p, **changes)
    vd = vd_rule(float(p["sigma1"]), float(p["sigma2"]), float(p["Fc"]), float(p["Fs"]), float(p["vs"]))
    return {**{f"{node}.{k}": float(v) for k, v in changes.items()}, f"{node}.vd": vd}


def loop(f_v: float, motors) -> dict:
    kvp = 2 * math.pi * f_v * J_TOT / K_T
    return {k: v for m in motors for k, v in ((f"{m}.K_vp", kvp), (f"{m}.T_i", 0.2 / f_v))}


def creeps(pool, path, speed, candidates) -> list[bool]:
    futs = [pool.submit(run_constant_feed, str(path), over, "command.speed", speed) for _, over in candidates]
    out = [f.result() for f in futs]
    for (v, _), r in zip(candidates, out):
        log(f"    {v:.6g}: {r['reason']} ({r['stop']:g} s) at {speed * 1e3:g} mm/s -> "
            f"{'creeps' if r['creeping'] else 'smooth'}")
    return [bool(r["creeping"]) for r in out]


def fit(pool, jobs, path, speed, lo, hi, make, geometric, rel_tol=0.01):
    """Bisection of a parameter between lo (smooth at `speed`) and hi (creeps)."""
    c_lo, c_hi = creeps(pool, path, speed, [(lo, make(lo)), (hi, make(hi))])
    if c_lo or not c_hi:
        raise SystemExit(f"[{lo:.4g}, {hi:.4g}] does not straddle the target (creeps: {c_lo}, {c_hi})")
    while hi / lo - 1 > rel_tol:
        pts = ([lo * (hi / lo) ** (i / (jobs + 1)) for i in range(1, jobs + 1)] if geometric
               else [lo + (hi - lo) * i / (jobs + 1) for i in range(1, jobs + 1)])
        grid = [(lo, False)] + list(zip(pts, creeps(pool, path, speed, [(p, make(p)) for p in pts]))) + [(hi, True)]
        i = min(j for j, (_, c) in enumerate(grid) if c)
        lo, hi = grid[i - 1][0], grid[i][0]
        log(f"  -> [{lo:.6g}, {hi:.6g}]")
    return math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)


def check(pool, jobs, path, over, lo, hi) -> float:
    res = critical_speed(str(path), lo, hi, 0.05e-3, over, jobs=jobs, executor=pool,
                         search="full")   # identification 1's calibration, as it ran
    a, b = res.bracket
    log(f"  V_cr {res.critical_speed * 1e3:.3f} mm/s (bracket {a * 1e3:.3f}-{b * 1e3:.3f})")
    return res.critical_speed


def identify(pool, jobs, f_v) -> int:
    gs, gd = loop(f_v, ["motorA"]), loop(f_v, ["motorA", "motorB"])
    log(f"[1] table-rail vs for creeping at 2.5 mm/s (single, f_v = {f_v:g} Hz)")
    vs = fit(pool, jobs, SINGLE, 2.5e-3, 0.8e-3, 2.6e-3, lambda v: {**gs, **contact(SINGLE, "friction", vs=v)}, True)
    over_a = contact(SINGLE, "friction", vs=vs)
    v1 = check(pool, jobs, SINGLE, {**gs, **over_a}, 1.5e-3, 4e-3)
    log("[2] rail-support Fs for creeping at 1.2 mm/s (dual)")
    Fs = fit(pool, jobs, DUAL, 1.2e-3, 15.0, 35.0,
             lambda F: {**gd, **over_a, **contact(DUAL, "crawler", Fs=F)}, False, rel_tol=0.02)
    v2 = check(pool, jobs, DUAL, {**gd, **over_a, **contact(DUAL, "crawler", Fs=Fs)}, 0.6e-3, 2.5e-3)
    log(f"\nidentified: f_v {f_v:g} Hz (K_vp {loop(f_v, ['m'])['m.K_vp']:.5g} A*s/rad, T_i {0.2 / f_v:g} s), "
        f"vs_A {vs * 1e3:.4g} mm/s (vd {over_a['friction.vd'] * 1e3:.4g} mm/s), Fs_B {Fs:.4g} N; "
        f"V_cr single {v1 * 1e3:.3f}, dual {v2 * 1e3:.3f} mm/s")
    return 0 if abs(v1 - 2.5e-3) <= 0.1e-3 and abs(v2 - 1.2e-3) <= 0.1e-3 else 1


def sensitivity(pool, jobs) -> int:
    p = load_diagram(SINGLE).nodes["motorA"].block.p
    f_v = float(p["K_vp"]) * K_T / (2 * math.pi * J_TOT)
    vs = float(load_diagram(SINGLE).nodes["friction"].block.p["vs"])
    sup = load_diagram(DUAL).nodes["crawler"].block.p
    for k in (0.9, 1.1):
        for what, path, over, lo in (
                (f"f_v x{k}", SINGLE, loop(f_v * k, ["motorA"]), 1.5e-3),
                (f"f_v x{k}", DUAL, loop(f_v * k, ["motorA", "motorB"]), 0.6e-3),
                (f"vs_A x{k}", SINGLE, contact(SINGLE, "friction", vs=vs * k), 1.5e-3),
                (f"(Fs_B - Fc_B) x{k}", DUAL,
                 contact(DUAL, "crawler", Fs=float(sup["Fc"]) + (float(sup["Fs"]) - float(sup["Fc"])) * k), 0.6e-3)):
            log(f"{path.stem}: {what}")
            check(pool, jobs, path, over, lo, 4e-3 if path == SINGLE else 2.5e-3)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--f-v", type=float, default=1.25, help="velocity-loop crossover [Hz] (default 1.25)")
    ap.add_argument("--sensitivity", action="store_true", help="V_cr with each unknown moved by ±10 %%")
    args = ap.parse_args(argv)
    wall0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rc = sensitivity(pool, args.jobs) if args.sensitivity else identify(pool, args.jobs, args.f_v)
    log(f"done in {time.perf_counter() - wall0:.0f} s wall")
    return rc


if __name__ == "__main__":
    sys.exit(main())
