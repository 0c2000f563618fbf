"""Analysis subcommands: critical-speed (bisection on the feed speed) and reproduce (the
paper's figures and the R1–R6 report). Parsing and printing only; the logic lives in
crawlerfeed.critical_speed and crawlerfeed.reproduce."""

from __future__ import annotations

import json
import os

from ..cli_engine import add_diagram_options, value as _value
from ..errors import UserError
from .critical_speed import DEFAULT_HI, DEFAULT_LO, DEFAULT_TOL


def _speed(text: str, what: str) -> float:
    """A speed option in m/s: a quantity such as '2.5 mm/s', or a bare number in SI (m/s), the
    rule of every option and --set."""
    from ..units import UnitProblem, to_si

    try:
        speed = to_si(_value(text), "m/s")
    except UnitProblem as exc:
        raise UserError(f"--{what}: {exc}") from None
    if not (speed > 0 and speed < float("inf")):   # nan, inf, 0 and negative speeds end no bisection
        raise UserError(f"--{what} {text}: expected a positive, finite speed such as '0.5 mm/s'")
    return speed


def _jobs(text) -> int:
    n = int(text)
    if n < 1:
        raise UserError("--jobs must be at least 1")
    return n


def register(sub):
    p = sub.add_parser(
        "critical-speed", help="find the critical creeping speed by bisection",
        description="Bisection on the commanded feed speed, started next to the Hopf speed of the linearised "
        "loop (--search): each speed is simulated from rest and judged "
        "creeping when the oscillation envelope of the table speed (peak-to-peak/V in 1 s windows) stays "
        "above 0.05 without decaying, or the table stalls; a run whose envelope is still decaying or "
        "growing is repeated twice as long (up to 8x) until decided. The run length is the one the loop "
        "linearised near the boundary asks for, checked by bracketing again at twice the length. The "
        "mechanism at the boundary (stick-slip below 50 Hz, flutter above), the flutter band, the boundary "
        "from steady sliding (subcritical range) and the Hopf speeds of the linearised loop are reported "
        "beside V_cr. The probe speeds do not depend on --jobs. Give speeds with their unit ('2.5 mm/s'); "
        "a bare number is SI (m/s), as everywhere. Runs go in parallel on the cores. "
        "See docs/critical-speed.md.")
    add_diagram_options(p)
    p.add_argument("--lo", default=f"{DEFAULT_LO * 1e3:g} mm/s",
                   help=f"a creeping speed, e.g. '0.5 mm/s' (default {DEFAULT_LO * 1e3:g} mm/s)")
    p.add_argument("--hi", default=f"{DEFAULT_HI * 1e3:g} mm/s",
                   help=f"a smooth speed, e.g. '5 mm/s' (default {DEFAULT_HI * 1e3:g} mm/s)")
    p.add_argument("--tol", default=f"{DEFAULT_TOL * 1e3:g} mm/s",
                   help=f"final bracket width (default {DEFAULT_TOL * 1e3:g} mm/s)")
    p.add_argument("--param", default="command.speed", help="the speed parameter (default command.speed)")
    p.add_argument("--signal", default="screw.v_table", help="the judged velocity (default screw.v_table)")
    p.add_argument("--stop", help="length of the first runs; the linearisation and the doubling check lengthen "
                   "them (default: the diagram's stop time)")
    p.add_argument("--fixed-length", action="store_true", help="keep --stop: no length from the linearisation, "
                   "no doubling check (undecided runs are still repeated longer)")
    p.add_argument("--no-hopf", action="store_true", help="skip the linear cross-check (Hopf speeds)")
    p.add_argument("--search", choices=("auto", "seeded", "full"), default="auto",
                   help="seeded: start next to the Hopf speed of the linearised loop (a few runs); full: "
                   "quadrisect [lo, hi] from its ends; auto (default): seeded unless the loop is not linearised, "
                   "loses stability nowhere, or its chain band (> 50 Hz) changes stability in [lo, hi]")
    p.add_argument("--no-mechanism", action="store_true", help="skip bracketing the flutter band's edges")
    p.add_argument("--no-sliding", action="store_true", help="skip the boundary from steady sliding "
                   "(the subcritical range)")
    p.add_argument("--jobs", type=int, default=None, help="parallel simulations (default: the cores)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_critical_speed)

    p = sub.add_parser(
        "reproduce", help="run every figure scenario of the paper and write the figures and the report",
        description="Run the scenarios in scenarios/paper (in parallel), bisect the critical speeds of the "
        "single and dual drive, and write one PNG per figure, report.md and report.json (results R1-R6: "
        "the paper's value, ours, fit or prediction as declared beforehand, agreement), with the time series "
        "of every figure as CSV.")
    p.add_argument("-o", "--out", "--output", dest="out", default="reproduction", help="output directory (default reproduction/)")
    p.add_argument("--jobs", type=int, default=None, help="parallel simulations (default: the cores)")
    p.add_argument("--only", help="comma-separated figure numbers or scenario names to run (e.g. 8,12); "
                   "the report then covers what was run")
    p.add_argument("--no-bisection", action="store_true", help="skip the critical-speed bisection (R1, R2)")
    p.add_argument("--scenarios", help="directory of scenario files (default: the packaged scenarios/paper)")
    p.add_argument("--readme", metavar="PAGE.md", help="replace the generated results table of this page "
                                                   "(the project's: docs/results.md) with this run's")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)


def cmd_critical_speed(args) -> int:
    from .critical_speed import critical_speed
    from ..cli_engine import seconds as _seconds

    lo, hi, tol = _speed(args.lo, "lo"), _speed(args.hi, "hi"), _speed(args.tol, "tol")
    jobs = _jobs(args.jobs) if args.jobs is not None else (os.cpu_count() or 1)
    overrides = {k: _value(v) for k, v in args.sets}
    res = critical_speed(args.diagram, lo, hi, tol, overrides, param=args.param, signal=args.signal,
                         stop=_seconds(args.stop, "stop"), jobs=jobs, progress=not args.quiet,
                         hopf=not args.no_hopf, auto_length=not args.fixed_length,
                         mechanism=not args.no_mechanism, sliding=not args.no_sliding, search=args.search)
    if args.json:
        out = {"diagram": os.path.abspath(args.diagram), "param": args.param, "signal": args.signal,
               "tol_mm_s": tol * 1e3, "jobs": jobs}
        out.update(res.as_json())
        print(json.dumps(out))
        return 0
    print_summary(res)
    return 0


def print_summary(res) -> None:
    """The critical-speed result as text."""
    a, b = res.bracket
    x = res.extra
    mech = x.get("mechanism")
    f = x.get("frequency_hz")
    print(f"critical creeping speed {res.critical_speed * 1e3:.3f} mm/s "
          f"(creeps at {a * 1e3:.3f}, smooth at {b * 1e3:.3f} mm/s"
          + (f"; {mech} at {f:.2f} Hz" if mech else "") + f"; {len(res.runs)} runs, {res.wall_s:.1f} s wall"
          + (f", engine {x['engine']}" if x.get("engine") else "") + ")")
    if x.get("search"):
        print(f"  search: {x['search']['note']}")
    length = x.get("length")
    if length:
        d = length.get("doubled")
        print(f"  run length {length['stop_s']:g} s" + (
            f"; at {d['stop_s']:g} s the bracket {'MOVES to %.3f-%.3f mm/s' % tuple(d['bracket_mm_s']) if d['moved'] else 'stays'}"
            if d else ""))
    band = x.get("flutter_band")
    if band:
        print(f"  flutter band {band['from_mm_s']:.3f}-{band['to_mm_s']:.3f} mm/s at {band['frequency_hz']:.1f} Hz "
              f"(below it: {band['below']})")
    sub = x.get("subcritical")
    if sub:
        print(f"  from sliding: {sub['note']}" + (f" (boundary {sub['from_sliding_mm_s']:.3f} mm/s)"
                                                  if "from_sliding_mm_s" in sub else ""))
    for r in sorted(res.runs, key=lambda r: r["speed"]):
        extra = (f"  {r['reason']}, {r['stop']:g} s run, dominant {r['f_dominant']:.2f} Hz"
                 f"{', ' + r['mechanism'] if r.get('mechanism') else ''}{', table stops' if r.get('stops') else ''}"
                 if r.get("status") == "ok" else f"  {r.get('reason')}")
        print(f"  {r['speed'] * 1e3:8.3f} mm/s  envelope {r['ripple']:8.4f}  "
              f"{'creeping' if r['creeping'] else 'smooth'}{extra}")
    if res.hopf is not None:
        print(f"  linear cross-check: {res.hopf['note']}")
    if not res.monotone:
        print("  note: a smooth speed lies below a creeping one; the bracket is at the largest creeping speed")


def cmd_reproduce(args) -> int:
    from ..outputs import check_folder
    from .reproduce import reproduce

    check_folder(args.out, "--out")
    jobs = _jobs(args.jobs) if args.jobs is not None else (os.cpu_count() or 1)
    only = [s.strip() for s in args.only.split(",") if s.strip()] if args.only else None
    report = reproduce(args.out, jobs=jobs, only=only, bisection=not args.no_bisection,
                       scenario_dir=args.scenarios, progress=not args.quiet, readme=args.readme)
    pngs = [f for f in report["figures"] if f.endswith(".png")]
    print(f"wrote {len(pngs)} figures with their CSV, report.md and report.json in {args.out} "
          f"({report['wall_s']:.1f} s wall on {jobs} job(s))")
    return 0
