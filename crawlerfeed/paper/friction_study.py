"""The model-form comparison: the critical creeping speed of both drives with each friction model.

For every model (lugre, dahl, elastoplastic, gms, stribeck) and drive (single, dual) the
critical-speed bisection (crawlerfeed.paper.critical_speed, the compiled engine when it can
run) on the scenario scenarios/friction/<drive>_drive_<model>.yaml (LuGre: the paper's
scenarios/<drive>_drive.yaml), then one run at V_cr + 0.1 mm/s for its settling time. The
mechanism is read from the dominant frequency of the creeping run just below V_cr:
below 50 Hz stick-slip, else flutter (the chain mode). One table, model x drive:
V_cr [mm/s], bracket, mechanism, f_dominant [Hz], settling time at V_cr + 0.1 mm/s [s].
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from ..errors import UserError
from .critical_speed import DEFAULT_HI, DEFAULT_LO, DEFAULT_PARAM, DEFAULT_SIGNAL, critical_speed, run_constant_feed

MODELS = ("lugre", "dahl", "elastoplastic", "gms", "stribeck")
DRIVES = ("single", "dual")
STICK_SLIP_BELOW_HZ = 50.0
SETTLE_ABOVE = 0.1e-3   # m/s
COLUMNS = ("model", "drive", "v_cr_mm_s", "bracket_lo_mm_s", "bracket_hi_mm_s", "mechanism", "f_dominant_hz",
           "settling_s", "runs", "note")


def scenario(model: str, drive: str) -> Path:
    """The diagram of `drive` with `model` on its contacts."""
    import crawlerfeed.scenarios as sc

    SCENARIOS = Path(sc.__file__).parent
    if model == "lugre":
        return SCENARIOS / f"{drive}_drive.yaml"
    return SCENARIOS / "friction" / f"{drive}_drive_{model}.yaml"


def mechanism(f_dominant: float | None) -> str:
    if f_dominant is None:
        return ""
    return "stick-slip" if f_dominant < STICK_SLIP_BELOW_HZ else "flutter"


def study_one(model: str, drive: str, lo: float, hi: float, tol: float, jobs: int | None) -> dict:
    """One row of the table (see the module text)."""
    path = str(scenario(model, drive))
    row = dict(model=model, drive=drive, v_cr_mm_s=None, bracket_lo_mm_s=None, bracket_hi_mm_s=None,
               mechanism="", f_dominant_hz=None, settling_s=None, runs=0, note="")
    try:
        res = critical_speed(path, lo, hi, tol, jobs=jobs, desc=f"{model} {drive}",
                             search="full")   # docs/friction.md's table: models that flutter need the full scan
    except UserError as exc:          # e.g. no creeping speed in [lo, hi]
        row["note"] = str(exc)
        return row
    below = [r for r in res.runs if r["creeping"] and r["speed"] <= res.bracket[0] * (1 + 1e-12)]
    f_dom = max(below, key=lambda r: r["speed"]).get("f_dominant") if below else None
    settle = run_constant_feed(path, {}, DEFAULT_PARAM, res.critical_speed + SETTLE_ABOVE, DEFAULT_SIGNAL)
    row.update(v_cr_mm_s=res.critical_speed * 1e3, bracket_lo_mm_s=res.bracket[0] * 1e3,
               bracket_hi_mm_s=res.bracket[1] * 1e3, mechanism=mechanism(f_dom), f_dominant_hz=f_dom,
               settling_s=settle.get("settling_time"), runs=len(res.runs) + 1,
               note="" if res.monotone else "not monotone")
    if settle.get("creeping"):
        row["note"] = (row["note"] + "; " if row["note"] else "") + "creeps at V_cr + 0.1 mm/s"
    return row


def _fmt(x, spec):
    return "-" if x is None else format(x, spec)


def markdown(rows: list[dict]) -> str:
    L = ["| model | drive | V_cr [mm/s] | bracket [mm/s] | mechanism | f_dom [Hz] | settling at V_cr+0.1 [s] | note |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        br = "-" if r["bracket_lo_mm_s"] is None else f"{r['bracket_lo_mm_s']:.3f}-{r['bracket_hi_mm_s']:.3f}"
        L.append(f"| {r['model']} | {r['drive']} | {_fmt(r['v_cr_mm_s'], '.3f')} | {br} | {r['mechanism'] or '-'} | "
                 f"{_fmt(r['f_dominant_hz'], '.1f')} | {_fmt(r['settling_s'], '.2f')} | {r['note']} |")
    return "\n".join(L) + "\n"


def friction_study(models=MODELS, drives=DRIVES, lo=DEFAULT_LO, hi=DEFAULT_HI, tol=0.1e-3, jobs=None,
                   out: str | None = None) -> list[dict]:
    """The table for `models` x `drives`; written to `out` (.csv, .json or .md) when given."""
    for m in models:
        if m not in MODELS:
            raise UserError(f"unknown friction model {m!r}; expected one of {', '.join(MODELS)}")
    for d in drives:
        if d not in DRIVES:
            raise UserError(f"unknown drive {d!r}; expected one of {', '.join(DRIVES)}")
    rows = []
    for m in models:
        for d in drives:
            rows.append(study_one(m, d, lo, hi, tol, jobs))
            print(f"{m:14s} {d:6s} V_cr {_fmt(rows[-1]['v_cr_mm_s'], '.3f')} mm/s {rows[-1]['mechanism']} "
                  f"{rows[-1]['note']}", file=sys.stderr, flush=True)
    if out:
        p = Path(out)
        if p.suffix == ".csv":
            with open(p, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=COLUMNS)
                w.writeheader()
                w.writerows(rows)
        elif p.suffix == ".json":
            p.write_text(json.dumps(rows, indent=1))
        else:
            p.write_text(markdown(rows))
    return rows


def register(sub):
    p = sub.add_parser("friction-study", help="critical speed of both drives with each friction model",
                       description="Bisect the critical creeping speed of the single and the dual drive with "
                                   "each friction model (scenarios/friction) and write one table.")
    p.add_argument("--models", default=",".join(MODELS), help="comma-separated models (default: all)")
    p.add_argument("--drives", default=",".join(DRIVES), help="single,dual (default: both)")
    p.add_argument("--lo", type=float, default=DEFAULT_LO * 1e3, help="bracket low end [mm/s]")
    p.add_argument("--hi", type=float, default=DEFAULT_HI * 1e3, help="bracket high end [mm/s]")
    p.add_argument("--tol", type=float, default=0.1, help="bracket width [mm/s] (default 0.1)")
    p.add_argument("--jobs", type=int, default=None, help="parallel runs (default: cores)")
    p.add_argument("-o", "--out", default=None, help="table file: .csv, .json or .md")
    p.set_defaults(func=cmd_friction_study)


def cmd_friction_study(args) -> int:
    if args.out and Path(args.out).suffix not in (".csv", ".json", ".md"):
        raise UserError(f"-o {args.out}: the table is written as .csv, .json or .md")
    if not (0 < args.lo < args.hi) or args.tol <= 0:
        raise UserError(f"need 0 < --lo < --hi and --tol > 0, got {args.lo:g}, {args.hi:g}, {args.tol:g} mm/s")
    rows = friction_study([m.strip() for m in args.models.split(",") if m.strip()],
                          [d.strip() for d in args.drives.split(",") if d.strip()],
                          args.lo * 1e-3, args.hi * 1e-3, args.tol * 1e-3, args.jobs, args.out)
    sys.stdout.write(markdown(rows))
    return 0
